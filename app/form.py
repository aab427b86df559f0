"""The annotation form as plain data, independent of Gradio.

``FormValues`` is what the browser shows: it is built blank (prefilled from the item's metadata), from a saved
draft or from the annotator's stored annotation, saved as a draft dict, and turned into the plain dict that
``assignment.build_submission`` validates. The live ranking preview is computed here with the protocol's own
``derive_ranking`` — the app never re-implements a rule of the protocol.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from schemas import (
    ACTIONS,
    Action,
    Judgement,
    RankingError,
    TrafficSide,
    derive_ranking,
    parse_ranking,
    protocol_deviations,
)
from schemas.annotation import (
    SCENE_ATTRIBUTE_NAMES,
    Annotation,
    CrowdDensity,
    Environment,
    SceneAttributes,
    StaticObstacles,
)

MAX_TEXT = 10_000
"""Longest free text accepted from the browser (characters)."""
DRAFT_FORMAT = 1

JUDGEMENT_CHOICES = [j.value for j in (Judgement.EXCLUDED, Judgement.UNCOMFORTABLE, Judgement.COMFORTABLE)]
ENVIRONMENT_CHOICES = [e.value for e in Environment]
CROWD_CHOICES = [c.value for c in CrowdDensity]
OBSTACLE_CHOICES = [o.value for o in StaticObstacles]
SIDES = ("right", "left")


class FormError(ValueError):
    """The browser sent something the form cannot hold (a one-line message for the annotator)."""


def _side_first(traffic_side: TrafficSide | str) -> str:
    return "right" if TrafficSide(traffic_side) is TrafficSide.KEEP_RIGHT else "left"


@dataclass
class FormValues:
    """Every input of the Annotate view, in the order of ``FIELD_NAMES``."""

    scene_description: str = ""
    motion_prediction: str = ""
    judgements: tuple[str | None, ...] = (None,) * len(ACTIONS)
    forward_first: str = "right"
    turn_first: str = "right"
    override: bool = False
    override_ranking: str = ""
    override_reason: str = ""
    environment: str | None = None
    crowd_density: str | None = None
    route_options: int | None = None
    influential_pedestrians: int | None = None
    static_obstacles: str | None = None
    unsure: bool = False
    comment: str = ""

    # ------------------------------------------------------------------------------------------ building
    @classmethod
    def blank(cls, prefill: SceneAttributes, traffic_side: TrafficSide | str) -> FormValues:
        side = _side_first(traffic_side)
        attributes = prefill.model_dump(mode="json")
        return cls(forward_first=side, turn_first=side, **attributes)

    @classmethod
    def from_annotation(cls, annotation: Annotation, traffic_side: TrafficSide | str) -> FormValues:
        side = _side_first(traffic_side)
        judged = annotation.judgements or {}
        values = cls(
            scene_description=annotation.scene_description,
            motion_prediction=annotation.motion_prediction,
            judgements=tuple(judged[a].value if a in judged else None for a in ACTIONS),
            forward_first=side,
            turn_first=side,
            unsure=annotation.unsure,
            comment=annotation.comment,
            override_reason=annotation.override_reason,
            **annotation.attributes.model_dump(mode="json"),
        )
        if annotation.tie_order:
            order = list(annotation.tie_order)
            pairs = ((Action.MOVE_FORWARD_RIGHT, Action.MOVE_FORWARD_LEFT), (Action.TURN_RIGHT, Action.TURN_LEFT))
            firsts = ["right" if order.index(r) < order.index(left) else "left" for r, left in pairs]
            values.forward_first, values.turn_first = firsts
        if annotation.ranking is not None:
            derived = values._derived(traffic_side)
            if derived is None or tuple(annotation.ranking) != derived:
                values.override = True
                values.override_ranking = annotation.ranking.format()
        return values

    @classmethod
    def from_draft(cls, draft: dict[str, Any], fallback: FormValues) -> FormValues:
        """A saved draft over ``fallback`` (anything missing or malformed in the draft keeps the fallback)."""
        merged = dict(zip(FIELD_NAMES, fallback.as_inputs(), strict=True))
        saved = draft.get("form") if isinstance(draft, dict) else None
        if isinstance(saved, dict):
            merged |= {k: v for k, v in saved.items() if k in _NAMES}
        try:
            return cls.from_inputs([merged[name] for name in FIELD_NAMES])
        except FormError:
            return fallback

    @classmethod
    def from_inputs(cls, values: Sequence[Any]) -> FormValues:
        """Values in ``FIELD_NAMES`` order as sent by a browser (or anyone): coerced, or a ``FormError``."""
        if len(values) != len(FIELD_NAMES):
            raise FormError(f"expected {len(FIELD_NAMES)} form values, got {len(values)}")
        raw = dict(zip(FIELD_NAMES, values, strict=True))
        judgements = tuple(form_choice(raw[f"judgement_{a.id}"], [j.value for j in Judgement]) for a in ACTIONS)
        return cls(
            scene_description=form_text(raw["scene_description"]),
            motion_prediction=form_text(raw["motion_prediction"]),
            judgements=judgements,
            forward_first=form_choice(raw["forward_first"], SIDES) or "right",
            turn_first=form_choice(raw["turn_first"], SIDES) or "right",
            override=bool(raw["override"]),
            override_ranking=form_text(raw["override_ranking"]),
            override_reason=form_text(raw["override_reason"]),
            environment=form_choice(raw["environment"], ENVIRONMENT_CHOICES),
            crowd_density=form_choice(raw["crowd_density"], CROWD_CHOICES),
            route_options=form_count(raw["route_options"], "route options"),
            influential_pedestrians=form_count(raw["influential_pedestrians"], "influential pedestrians"),
            static_obstacles=form_choice(raw["static_obstacles"], OBSTACLE_CHOICES),
            unsure=bool(raw["unsure"]),
            comment=form_text(raw["comment"]),
        )

    def as_inputs(self) -> list[Any]:
        """The values in ``FIELD_NAMES`` order, for the browser."""
        flat = asdict(self)
        judgements = flat.pop("judgements")
        flat |= {f"judgement_{a.id}": judgements[a.id] for a in ACTIONS}
        return [flat[name] for name in FIELD_NAMES]

    def to_draft(self, **extra: Any) -> dict[str, Any]:
        return {"format": DRAFT_FORMAT, "form": dict(zip(FIELD_NAMES, self.as_inputs(), strict=True)), **extra}

    # ------------------------------------------------------------------------------------------ protocol
    def tie_order(self) -> list[Action]:
        forward = [Action.MOVE_FORWARD_RIGHT, Action.MOVE_FORWARD_LEFT]
        turns = [Action.TURN_RIGHT, Action.TURN_LEFT]
        if self.forward_first == "left":
            forward.reverse()
        if self.turn_first == "left":
            turns.reverse()
        return [Action.MOVE_FORWARD, *forward, *turns, Action.STOP]

    def judgement_map(self) -> dict[Action, Judgement]:
        return {a: Judgement(j) for a, j in zip(ACTIONS, self.judgements, strict=True) if j is not None}

    def missing_judgements(self) -> list[Action]:
        return [a for a, j in zip(ACTIONS, self.judgements, strict=True) if j is None]

    def _derived(self, traffic_side: TrafficSide | str) -> tuple[Action, ...] | None:
        if self.missing_judgements():
            return None
        try:
            return tuple(derive_ranking(self.judgement_map(), self.tie_order(), traffic_side))
        except RankingError:
            return None

    def preview(self, traffic_side: TrafficSide | str) -> Preview:
        """The ranking as it stands: derived live, or the override, with what still keeps it from submitting."""
        missing = self.missing_judgements()
        if missing:
            return Preview(problem="judge " + ", ".join(a.value for a in missing))
        judgements = self.judgement_map()
        try:
            derived = tuple(derive_ranking(judgements, self.tie_order(), traffic_side))
        except RankingError as e:
            return Preview(problem=str(e))
        if not self.override or not self.override_ranking.strip():
            return Preview(ranking=derived, judgements=judgements)
        parsed = parse_ranking(self.override_ranking)
        if parsed.issues:
            return Preview(problem="override: " + "; ".join(parsed.issues), judgements=judgements)
        deviations = protocol_deviations(parsed.actions, judgements)
        return Preview(ranking=parsed.actions, judgements=judgements, overridden=True, deviations=deviations)

    def submission_data(self, traffic_side: TrafficSide | str, active_seconds: float | None) -> dict[str, Any]:
        """Plain data for ``assignment.build_submission`` (the library validates everything)."""
        data: dict[str, Any] = {
            "scene_description": self.scene_description,
            "motion_prediction": self.motion_prediction,
            "judgements": {a.value: j.value for a, j in self.judgement_map().items()},
            "tie_order": [a.value for a in self.tie_order()],
            "attributes": {
                name: getattr(self, name) for name in SCENE_ATTRIBUTE_NAMES if getattr(self, name) is not None
            },
            "unsure": self.unsure,
            "comment": self.comment,
            "override_reason": self.override_reason if self.override else "",
            "active_seconds": active_seconds,
        }
        preview = self.preview(traffic_side)
        if self.override and self.override_ranking.strip():
            if preview.problem:
                raise FormError(preview.problem)
            data["ranking"] = [a.value for a in preview.ranking or ()]
        return data


@dataclass
class Preview:
    """What the ranking panel shows."""

    ranking: tuple[Action, ...] | None = None
    problem: str = ""
    judgements: dict[Action, Judgement] = field(default_factory=dict)
    overridden: bool = False
    deviations: list[str] = field(default_factory=list)


FIELD_NAMES: tuple[str, ...] = (
    "scene_description",
    "motion_prediction",
    *(f"judgement_{a.id}" for a in ACTIONS),
    "forward_first",
    "turn_first",
    "override",
    "override_ranking",
    "override_reason",
    "environment",
    "crowd_density",
    "route_options",
    "influential_pedestrians",
    "static_obstacles",
    "unsure",
    "comment",
)
_NAMES = frozenset(FIELD_NAMES)
assert {f.name for f in fields(FormValues)} - {"judgements"} <= _NAMES


def form_text(value: Any) -> str:
    if value is None:
        return ""
    if not isinstance(value, str):
        raise FormError("a text field holds something that is not text")
    if len(value) > MAX_TEXT:
        raise FormError(f"a text field is longer than {MAX_TEXT} characters")
    return value


def form_choice(value: Any, choices: Sequence[str]) -> str | None:
    return value if isinstance(value, str) and value in choices else None


def form_count(value: Any, what: str) -> int | None:
    if value is None or value == "":
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise FormError(f"{what} must be a whole number")
    if value != int(value):
        raise FormError(f"{what} must be a whole number")
    return int(value)
