"""Consensus of two annotations of one item (SPEC §4): a suggested ranking, a tier and the reasons for it.

Safety first: the consensus set is A ∩ B, so an action either annotator judged infeasible is out. Its order is
the Borda count of A and B restricted to that set; for two rankers every Borda order is Kemeny-optimal,
because an action both rank higher always gets strictly more points. The tier says who must look at the
item: ``auto`` (accepted without a person), ``review`` or ``adjudicate``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

from curation.distances import jaccard, kendall_distance
from curation.errors import ValidationFailed
from schemas import (
    SCENE_ATTRIBUTE_NAMES,
    Action,
    Annotation,
    ConsensusTier,
    CrowdDensity,
    SceneAttributes,
    StaticObstacles,
    TrafficSide,
    full_tie_order,
)
from schemas.config import ConsensusSection

__all__ = [
    "AnnotationView",
    "ConsensusResult",
    "ConsensusSuggestion",
    "ConsensusThresholds",
    "ConsensusTier",
    "borda_order",
    "borda_points",
    "build_consensus",
    "choose_source",
    "merge_attributes",
    "suggest_consensus",
]

RankingLike = Sequence[Action | str]
TieOrder = Sequence[Action | str] | TrafficSide | str


@dataclass(frozen=True)
class ConsensusThresholds:
    """When two annotations disagree enough to need a person (the ``[consensus]`` settings)."""

    min_jaccard: float = 0.5
    max_kendall: float = 0.2
    max_symmetric_difference: int = 2

    def __post_init__(self) -> None:
        if not 0.0 <= self.min_jaccard <= 1.0:
            raise ValueError(f"min_jaccard must be in [0, 1], got {self.min_jaccard}")
        if not 0.0 <= self.max_kendall <= 1.0:
            raise ValueError(f"max_kendall must be in [0, 1], got {self.max_kendall}")
        if self.max_symmetric_difference < 1:
            raise ValueError(f"max_symmetric_difference must be at least 1, got {self.max_symmetric_difference}")

    @classmethod
    def from_config(cls, section: ConsensusSection) -> ConsensusThresholds:
        return cls(section.min_jaccard, section.max_kendall, section.max_symmetric_difference)


@dataclass(frozen=True)
class ConsensusSuggestion:
    """The suggested ranking of two rankings, its tier, one reason per rule that set the tier, and the
    Jaccard index and K^(½) distance of the two rankings."""

    actions: tuple[Action, ...]
    tier: ConsensusTier
    reasons: list[str]
    jaccard: float
    kendall: float


def _actions(ranking: RankingLike) -> tuple[Action, ...]:
    actions = tuple(Action(a) for a in ranking)
    if len(set(actions)) != len(actions):
        raise ValidationFailed(f"a ranking cannot list an action twice: {', '.join(a.value for a in actions)}")
    return actions


def resolve_tie_order(tie_order: TieOrder) -> tuple[Action, ...]:
    """All six actions in tie-break order, from a traffic side or a (possibly partial) action order."""
    if isinstance(tie_order, TrafficSide | str):
        return full_tie_order(None, tie_order)
    return full_tie_order(tie_order)


def borda_points(a: RankingLike, b: RankingLike) -> dict[Action, int]:
    """Borda points of the actions in both rankings: within each ranking restricted to A ∩ B, the action at
    position ``r`` (0 = best) of ``k`` gets ``k − 1 − r`` points; the two rankings' points are summed."""
    ranking_a, ranking_b = _actions(a), _actions(b)
    common = set(ranking_a) & set(ranking_b)
    points = dict.fromkeys(common, 0)
    for ranking in (ranking_a, ranking_b):
        restricted = [x for x in ranking if x in common]
        for position, action in enumerate(restricted):
            points[action] += len(restricted) - 1 - position
    return points


def borda_order(
    a: RankingLike, b: RankingLike, tie_order: TieOrder = TrafficSide.KEEP_RIGHT
) -> tuple[Action, ...]:
    """A ∩ B by Borda points (more first), ties by efficiency tier, then by the tie order."""
    points = borda_points(a, b)
    position = {action: i for i, action in enumerate(resolve_tie_order(tie_order))}
    return tuple(sorted(points, key=lambda x: (-points[x], x.tier, position[x])))


def _plural(count: int, word: str) -> str:
    return f"{count} {word}" if count == 1 else f"{count} {word}s"


def suggest_consensus(
    a: RankingLike,
    b: RankingLike,
    *,
    tie_order: TieOrder = TrafficSide.KEEP_RIGHT,
    thresholds: ConsensusThresholds = ConsensusThresholds(),
) -> ConsensusSuggestion:
    """The consensus of ranking ``a`` (slot A, first submitted) and ``b`` with its tier (SPEC §4).

    ``adjudicate`` when A ∩ B is empty, either top-1 action is missing from the other set, or Jaccard is
    below ``min_jaccard``; else ``review`` when the top-1 actions differ, K^(½) exceeds ``max_kendall`` or at
    least ``max_symmetric_difference`` actions are in only one set; else ``auto``. The reasons name the rules
    of the chosen tier only.
    """
    ranking_a, ranking_b = _actions(a), _actions(b)
    set_a, set_b = set(ranking_a), set(ranking_b)
    similarity = jaccard(set_a, set_b)
    distance = kendall_distance(ranking_a, ranking_b)
    actions = borda_order(ranking_a, ranking_b, tie_order)

    adjudicate: list[str] = []
    if not actions:
        adjudicate.append("no common action")
    for label, ranking, other_label, other in (("A", ranking_a, "B", set_b), ("B", ranking_b, "A", set_a)):
        if ranking and ranking[0] not in other:
            adjudicate.append(f"top-1 of {label} ({ranking[0].value}) not in {other_label}")
    if similarity < thresholds.min_jaccard:
        adjudicate.append(f"jaccard {similarity:.2f} < {thresholds.min_jaccard:.2f}")
    if adjudicate:
        return ConsensusSuggestion(actions, ConsensusTier.ADJUDICATE, adjudicate, similarity, distance)

    review: list[str] = []
    if ranking_a[0] != ranking_b[0]:
        review.append(f"top-1 differ ({ranking_a[0].value} / {ranking_b[0].value})")
    if distance > thresholds.max_kendall:
        review.append(f"kendall {distance:.2f} > {thresholds.max_kendall:.2f}")
    only_one = len(set_a ^ set_b)
    if only_one >= thresholds.max_symmetric_difference:
        review.append(f"{_plural(only_one, 'action')} in only one set")
    tier = ConsensusTier.REVIEW if review else ConsensusTier.AUTO
    return ConsensusSuggestion(actions, tier, review, similarity, distance)


# --------------------------------------------------------------------------------- texts and attributes


@dataclass(frozen=True)
class AnnotationView:
    """One submitted annotation, as consensus needs it."""

    annotator: str
    ranking: tuple[Action, ...]
    scene_description: str = ""
    motion_prediction: str = ""
    attributes: SceneAttributes = field(default_factory=SceneAttributes)
    submitted_at: float | datetime | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "ranking", _actions(self.ranking))

    @classmethod
    def from_annotation(cls, annotation: Annotation) -> AnnotationView:
        if annotation.ranking is None:
            raise ValidationFailed(f"annotation {annotation.id} has no ranking")
        return cls(
            annotator=annotation.annotator,
            ranking=annotation.ranking.actions,
            scene_description=annotation.scene_description,
            motion_prediction=annotation.motion_prediction,
            attributes=annotation.attributes,
            submitted_at=annotation.submitted_at,
        )


def first_submitted(x: AnnotationView, y: AnnotationView) -> tuple[AnnotationView, AnnotationView]:
    """The two annotations in submission order; unknown or equal times keep the given order."""
    if x.submitted_at is None or y.submitted_at is None:
        return x, y
    later_first: bool = y.submitted_at < x.submitted_at  # type: ignore[operator]  # sortable of one kind
    return (y, x) if later_first else (x, y)


def choose_source(consensus: RankingLike, first: AnnotationView, second: AnnotationView) -> AnnotationView:
    """The annotation whose texts (and environment) the consensus takes: the one closer to the consensus
    ranking by K^(½); on a tie the first submitted."""
    earlier, later = first_submitted(first, second)
    target = _actions(consensus)
    if kendall_distance(later.ranking, target) < kendall_distance(earlier.ranking, target):
        return later
    return earlier


_ORDINAL_LEVELS: dict[str, list[Any]] = {
    "crowd_density": list(CrowdDensity),
    "static_obstacles": list(StaticObstacles),
}
_COUNT_ATTRIBUTES = ("route_options", "influential_pedestrians")


def _more_complex(name: str, x: Any, y: Any) -> bool:
    """Whether value ``y`` of attribute ``name`` describes a more complex scene than ``x``."""
    if name in _ORDINAL_LEVELS:
        levels = _ORDINAL_LEVELS[name]
        return bool(levels.index(y) > levels.index(x))
    return bool(y > x)


def _merge(
    preferred: AnnotationView, other: AnnotationView
) -> tuple[SceneAttributes, list[str], dict[str, str | None]]:
    merged: dict[str, Any] = {}
    reasons: list[str] = []
    provenance: dict[str, str | None] = {}
    for name in SCENE_ATTRIBUTE_NAMES:
        mine, theirs = getattr(preferred.attributes, name), getattr(other.attributes, name)
        if mine is None and theirs is None:
            merged[name], provenance[name] = None, None
        elif mine is None or (
            theirs is not None and name != "environment" and mine != theirs and _more_complex(name, mine, theirs)
        ):
            merged[name], provenance[name] = theirs, other.annotator
        else:
            merged[name], provenance[name] = mine, preferred.annotator
        if name == "environment" and mine is not None and theirs is not None and mine != theirs:
            reasons.append("environment differs")
    return SceneAttributes(**merged), reasons, provenance


def merge_attributes(attr_a: SceneAttributes, attr_b: SceneAttributes) -> tuple[SceneAttributes, list[str]]:
    """Combine two annotators' scene attributes.

    Ordinal attributes (crowd density, static obstacles, route options, influential pedestrians) that differ
    take the more complex value; a value only one annotator gave is kept. The environment has no order: the
    first argument's is kept, and when both are known and differ the reason ``"environment differs"`` is
    returned (it makes the item at least ``review``).
    """
    first, second = AnnotationView("a", (), attributes=attr_a), AnnotationView("b", (), attributes=attr_b)
    merged, reasons, _ = _merge(first, second)
    return merged, reasons


@dataclass(frozen=True)
class ConsensusResult:
    """The suggestion for one item with everything it needs: ranking, texts, attributes and where each
    field came from (``provenance`` maps a field name to an annotator; the ranking maps to an annotator
    when it equals that annotation's ranking, else to ``"consensus"``, and to ``None`` when empty)."""

    tier: ConsensusTier
    reasons: list[str]
    ranking: tuple[Action, ...]
    scene_description: str
    motion_prediction: str
    attributes: SceneAttributes
    provenance: dict[str, str | None]
    jaccard: float
    kendall: float

    def to_json(self) -> dict[str, Any]:
        return {
            "tier": self.tier.value,
            "consensus": [a.value for a in self.ranking],
            "reasons": list(self.reasons),
            "scene_description": self.scene_description,
            "motion_prediction": self.motion_prediction,
            "attributes": self.attributes.model_dump(mode="json"),
            "provenance": dict(self.provenance),
            "jaccard": self.jaccard,
            "kendall": self.kendall,
        }


def build_consensus(
    first: AnnotationView,
    second: AnnotationView,
    *,
    tie_order: TieOrder = TrafficSide.KEEP_RIGHT,
    thresholds: ConsensusThresholds = ConsensusThresholds(),
) -> ConsensusResult:
    """The full consensus of two annotations of one item (SPEC §4).

    Slot A is the first submitted. Texts and the environment come from ``choose_source`` (for every tier,
    so the adjudicator's form is pre-filled the same way); ordinal attributes take the more complex value;
    a differing environment raises ``auto`` to ``review``.
    """
    a, b = first_submitted(first, second)
    suggestion = suggest_consensus(a.ranking, b.ranking, tie_order=tie_order, thresholds=thresholds)
    source = choose_source(suggestion.actions, a, b)
    other = b if source is a else a
    attributes, attribute_reasons, provenance = _merge(source, other)
    tier = suggestion.tier
    if attribute_reasons and tier is ConsensusTier.AUTO:
        tier = ConsensusTier.REVIEW
    if not suggestion.actions:
        ranking_source = None
    elif suggestion.actions == a.ranking:
        ranking_source = a.annotator
    elif suggestion.actions == b.ranking:
        ranking_source = b.annotator
    else:
        ranking_source = "consensus"
    return ConsensusResult(
        tier=tier,
        reasons=suggestion.reasons + attribute_reasons,
        ranking=suggestion.actions,
        scene_description=source.scene_description,
        motion_prediction=source.motion_prediction,
        attributes=attributes,
        provenance={
            "ranking": ranking_source,
            "scene_description": source.annotator,
            "motion_prediction": source.annotator,
            **provenance,
        },
        jaccard=suggestion.jaccard,
        kendall=suggestion.kendall,
    )
