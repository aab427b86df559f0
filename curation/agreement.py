"""Inter-annotator agreement on ranked action subsets (SPEC §3), as pure functions over submitted ratings.

Items with at least two ratings count. Set-valued Krippendorff's α uses every rating of an item with the real
annotator ids as coders (missing data allowed); the pairwise statistics use slots A and B, the first two
ratings of an item by submission time. Every undefined value is ``None`` (JSON ``null``), never NaN.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass, field
from datetime import datetime
from itertools import combinations
from typing import Any

import numpy as np
import numpy.typing as npt

from curation.alpha import UnitPatterns, bootstrap_alpha_interval, pattern_alpha, two_coder_alpha_by_group
from curation.distances import (
    ACTION_COUNT,
    EXACT_SET_MATRIX,
    JACCARD_DISTANCE_MATRIX,
    JACCARD_MATRIX,
    MASI_MATRIX,
    action_mask,
    jaccard,
    kendall_distance,
    kendall_distances,
    masi_distance,
    ranking_positions,
)
from curation.errors import ValidationFailed
from schemas import ACTIONS, Action, Annotation

__all__ = [
    "ActionAgreement",
    "AgreementReport",
    "PairAgreement",
    "Rating",
    "compute_agreement",
    "jaccard",
    "kendall_distance",
    "masi_distance",
]


@dataclass(frozen=True)
class Rating:
    """One submitted annotation, reduced to what agreement needs. ``ranking`` holds 1–6 distinct actions."""

    item: str
    annotator: str
    ranking: tuple[Action, ...]
    submitted_at: float | datetime

    def __post_init__(self) -> None:
        ranking = tuple(Action(a) for a in self.ranking)
        if not ranking:
            raise ValidationFailed(f"the rating of item {self.item!r} by {self.annotator!r} has an empty ranking")
        if len(set(ranking)) != len(ranking):
            raise ValidationFailed(f"the rating of item {self.item!r} by {self.annotator!r} repeats an action")
        object.__setattr__(self, "ranking", ranking)

    @classmethod
    def from_annotation(cls, annotation: Annotation) -> Rating:
        """The rating of a submitted annotation (it must have a ranking and a submission time)."""
        if annotation.ranking is None or annotation.submitted_at is None:
            raise ValidationFailed(f"annotation {annotation.id} is not a submitted annotation with a ranking")
        return cls(annotation.item_id, annotation.annotator, annotation.ranking.actions, annotation.submitted_at)


@dataclass(frozen=True)
class ActionAgreement:
    """Agreement of slots A and B on including one action (a binary code per item)."""

    rate_a: float | None
    rate_b: float | None
    agreement: float | None
    kappa: float | None
    ac1: float | None

    def to_json(self) -> dict[str, float | None]:
        return {
            "rate_a": self.rate_a,
            "rate_b": self.rate_b,
            "agreement": self.agreement,
            "kappa": self.kappa,
            "ac1": self.ac1,
        }


@dataclass(frozen=True)
class PairAgreement:
    """Agreement of two annotators over the items both of them rated (any slot)."""

    annotators: tuple[str, str]
    items: int
    exact_set: float
    mean_jaccard: float
    alpha_masi: float | None

    def to_json(self) -> dict[str, Any]:
        return {
            "annotators": list(self.annotators),
            "items": self.items,
            "exact_set": self.exact_set,
            "mean_jaccard": self.mean_jaccard,
            "alpha_masi": self.alpha_masi,
        }


@dataclass(frozen=True)
class AgreementReport:
    """Everything ``maction agreement`` reports. ``per_action`` is keyed in the canonical action order."""

    items: int
    annotators: int
    alpha_masi: float | None
    alpha_masi_ci: tuple[float, float] | None
    alpha_jaccard: float | None
    alpha_exact: float | None
    exact_set: float | None
    exact_ranking: float | None
    top1_agreement: float | None
    top1_kappa: float | None
    mean_jaccard: float | None
    mean_kendall: float | None
    per_action: dict[Action, ActionAgreement]
    pairs: tuple[PairAgreement, ...] = ()
    cooccurrence: tuple[tuple[int, ...], ...] = field(
        default=tuple(tuple(0 for _ in range(ACTION_COUNT)) for _ in range(ACTION_COUNT))
    )
    set_sizes_a: tuple[int, ...] = (0,) * ACTION_COUNT
    set_sizes_b: tuple[int, ...] = (0,) * ACTION_COUNT
    bootstrap_resamples: int = 0
    bootstrap_seed: int = 0
    confidence: float = 0.95

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict (no NaN anywhere; undefined values are ``None``).

        ``cooccurrence[i][j]`` counts items where slot A includes action ``i`` and slot B includes action
        ``j`` (ids in canonical order); ``set_sizes`` maps ``"1"``…``"6"`` to item counts per slot; ``pairs``
        lists every annotator pair with a shared item (sorted by names) with its own ``alpha_masi``.
        """
        return {
            "items": self.items,
            "annotators": self.annotators,
            "alpha_masi": self.alpha_masi,
            "alpha_masi_ci": list(self.alpha_masi_ci) if self.alpha_masi_ci is not None else None,
            "alpha_jaccard": self.alpha_jaccard,
            "alpha_exact": self.alpha_exact,
            "exact_set": self.exact_set,
            "exact_ranking": self.exact_ranking,
            "top1_agreement": self.top1_agreement,
            "top1_kappa": self.top1_kappa,
            "mean_jaccard": self.mean_jaccard,
            "mean_kendall": self.mean_kendall,
            "per_action": {action.value: self.per_action[action].to_json() for action in ACTIONS},
            "pairs": [pair.to_json() for pair in self.pairs],
            "cooccurrence": [list(row) for row in self.cooccurrence],
            "set_sizes": {
                "a": {str(size): count for size, count in enumerate(self.set_sizes_a, start=1)},
                "b": {str(size): count for size, count in enumerate(self.set_sizes_b, start=1)},
            },
            "bootstrap": {
                "resamples": self.bootstrap_resamples,
                "seed": self.bootstrap_seed,
                "confidence": self.confidence,
            },
        }


# ------------------------------------------------------------------------------------------ coefficients


def _ratio(numerator: float, denominator: float) -> float | None:
    return None if denominator == 0 else float(numerator / denominator)


def _mean(values: npt.NDArray[Any]) -> float | None:
    return float(values.mean()) if values.size else None


def cohen_kappa_from_confusion(confusion: npt.NDArray[np.integer]) -> float | None:
    """Cohen's κ of a square confusion matrix of counts; ``None`` when the expected agreement is 1."""
    total = int(confusion.sum())
    # Integer arithmetic: κ = (n·agree − Σ r_c k_c) / (n² − Σ r_c k_c), undefined when Σ r_c k_c = n².
    chance = int(confusion.sum(axis=1).astype(np.int64) @ confusion.sum(axis=0).astype(np.int64))
    agreeing = int(np.trace(confusion))
    return _ratio(total * agreeing - chance, total * total - chance)


def gwet_ac1_binary(count_a: int, count_b: int, agreeing: int, total: int) -> float | None:
    """Gwet's AC1 for two raters and a binary code: (p_o − p_e) / (1 − p_e) with p_e = 2π(1 − π)."""
    if total == 0:
        return None
    observed = agreeing / total
    prevalence = (count_a + count_b) / (2 * total)
    chance = 2 * prevalence * (1 - prevalence)
    return float((observed - chance) / (1 - chance))  # chance ≤ ½, never a zero denominator


def _action_agreement(included_a: npt.NDArray[np.bool_], included_b: npt.NDArray[np.bool_]) -> ActionAgreement:
    total = int(included_a.size)
    if total == 0:
        return ActionAgreement(None, None, None, None, None)
    count_a, count_b = int(included_a.sum()), int(included_b.sum())
    agreeing = int((included_a == included_b).sum())
    confusion = np.array(
        [
            [int((~included_a & ~included_b).sum()), int((~included_a & included_b).sum())],
            [int((included_a & ~included_b).sum()), int((included_a & included_b).sum())],
        ]
    )
    return ActionAgreement(
        rate_a=count_a / total,
        rate_b=count_b / total,
        agreement=agreeing / total,
        kappa=cohen_kappa_from_confusion(confusion),
        ac1=gwet_ac1_binary(count_a, count_b, agreeing, total),
    )


# --------------------------------------------------------------------------------------------- grouping


@dataclass(frozen=True)
class _RankingCodes:
    """The distinct rankings seen, each as mask, positions and top action, indexed by a small code."""

    masks: npt.NDArray[np.int64]
    positions: npt.NDArray[np.int8]
    tops: npt.NDArray[np.int64]


def _group_by_item(ratings: Iterable[Rating]) -> dict[str, list[Rating]]:
    by_item: dict[str, list[Rating]] = defaultdict(list)
    for rating in ratings:
        by_item[rating.item].append(rating)
    for item, item_ratings in by_item.items():
        annotators = [r.annotator for r in item_ratings]
        if len(set(annotators)) != len(annotators):
            repeated = sorted({a for a in annotators if annotators.count(a) > 1})
            raise ValidationFailed(f"item {item!r} has more than one rating by {', '.join(repeated)}")
    return by_item


def _encode(rankings: list[tuple[Action, ...]]) -> _RankingCodes:
    return _RankingCodes(
        masks=np.array([action_mask(r) for r in rankings], dtype=np.int64),
        positions=np.array([ranking_positions(r) for r in rankings], dtype=np.int8).reshape(-1, ACTION_COUNT),
        tops=np.array([r[0].id for r in rankings], dtype=np.int64),
    )


def _pair_agreements(
    pair_index: dict[tuple[str, str], int], pair_of_unit: list[int], masks_x: list[int], masks_y: list[int]
) -> tuple[PairAgreement, ...]:
    if not pair_of_unit:
        return ()
    groups = np.array(pair_of_unit, dtype=np.int64)
    values_x, values_y = np.array(masks_x, dtype=np.int64), np.array(masks_y, dtype=np.int64)
    count = len(pair_index)
    shared = np.bincount(groups, minlength=count)
    exact = np.bincount(groups, weights=(values_x == values_y).astype(np.float64), minlength=count)
    jaccard_sum = np.bincount(groups, weights=JACCARD_MATRIX[values_x, values_y], minlength=count)
    alpha = two_coder_alpha_by_group(groups, values_x, values_y, count, MASI_MATRIX)
    return tuple(
        PairAgreement(
            annotators=pair,
            items=int(shared[index]),
            exact_set=float(exact[index] / shared[index]),
            mean_jaccard=float(jaccard_sum[index] / shared[index]),
            alpha_masi=None if np.isnan(alpha[index]) else float(alpha[index]),
        )
        for pair, index in sorted(pair_index.items())
    )


# ------------------------------------------------------------------------------------------------- main


def compute_agreement(
    ratings: Iterable[Rating], *, bootstrap: int = 1000, seed: int = 0, confidence: float = 0.95
) -> AgreementReport:
    """Agreement over every item with at least two ratings (SPEC §3).

    Slots A and B are the first two ratings of an item by submission time (equal times: by annotator id).
    α-MASI gets a percentile bootstrap interval over items with ``bootstrap`` seeded resamples
    (``bootstrap=0`` skips it). Raises ``ValidationFailed`` when an annotator rated the same item twice.
    """
    by_item = _group_by_item(ratings)
    code_of: dict[tuple[Action, ...], int] = {}
    slot_a: list[int] = []
    slot_b: list[int] = []
    units: list[list[int]] = []
    annotators: set[str] = set()
    pair_index: dict[tuple[str, str], int] = {}
    pair_of_unit: list[int] = []
    pair_codes_x: list[int] = []
    pair_codes_y: list[int] = []

    for item in sorted(by_item):
        item_ratings = by_item[item]
        if len(item_ratings) < 2:
            continue
        item_ratings.sort(key=lambda r: (r.submitted_at, r.annotator))
        codes = [code_of.setdefault(r.ranking, len(code_of)) for r in item_ratings]
        slot_a.append(codes[0])
        slot_b.append(codes[1])
        units.append(codes)
        annotators.update(r.annotator for r in item_ratings)
        by_annotator = sorted(zip((r.annotator for r in item_ratings), codes, strict=True))
        for (first, code_x), (second, code_y) in combinations(by_annotator, 2):
            pair_of_unit.append(pair_index.setdefault((first, second), len(pair_index)))
            pair_codes_x.append(code_x)
            pair_codes_y.append(code_y)

    encoded = _encode(list(code_of))
    masks = encoded.masks
    mask_of = masks.tolist()
    patterns = UnitPatterns.from_units([[mask_of[c] for c in codes] for codes in units])
    code_a, code_b = np.array(slot_a, dtype=np.int64), np.array(slot_b, dtype=np.int64)
    mask_a, mask_b = masks[code_a], masks[code_b]
    total = int(code_a.size)

    bits = 1 << np.arange(ACTION_COUNT)
    included_a = (mask_a[:, np.newaxis] & bits) != 0
    included_b = (mask_b[:, np.newaxis] & bits) != 0
    top_a, top_b = encoded.tops[code_a], encoded.tops[code_b]
    top_confusion = np.bincount(top_a * ACTION_COUNT + top_b, minlength=ACTION_COUNT**2).reshape(
        ACTION_COUNT, ACTION_COUNT
    )
    kendall = kendall_distances(encoded.positions[code_a], encoded.positions[code_b])

    return AgreementReport(
        items=total,
        annotators=len(annotators),
        alpha_masi=pattern_alpha(patterns, MASI_MATRIX),
        alpha_masi_ci=bootstrap_alpha_interval(
            patterns, MASI_MATRIX, resamples=bootstrap, seed=seed, confidence=confidence
        ),
        alpha_jaccard=pattern_alpha(patterns, JACCARD_DISTANCE_MATRIX),
        alpha_exact=pattern_alpha(patterns, EXACT_SET_MATRIX),
        exact_set=_mean(mask_a == mask_b),
        exact_ranking=_mean(code_a == code_b),
        top1_agreement=_mean(top_a == top_b),
        top1_kappa=cohen_kappa_from_confusion(top_confusion) if total else None,
        mean_jaccard=_mean(JACCARD_MATRIX[mask_a, mask_b]),
        mean_kendall=_mean(kendall),
        per_action={
            action: _action_agreement(included_a[:, action.id], included_b[:, action.id]) for action in ACTIONS
        },
        pairs=_pair_agreements(
            pair_index, pair_of_unit, [mask_of[c] for c in pair_codes_x], [mask_of[c] for c in pair_codes_y]
        ),
        cooccurrence=tuple(
            tuple(int(c) for c in row) for row in included_a.astype(np.int64).T @ included_b.astype(np.int64)
        ),
        set_sizes_a=_set_size_histogram(included_a),
        set_sizes_b=_set_size_histogram(included_b),
        bootstrap_resamples=bootstrap,
        bootstrap_seed=seed,
        confidence=confidence,
    )


def _set_size_histogram(included: npt.NDArray[np.bool_]) -> tuple[int, ...]:
    """Items per set size 1…6."""
    sizes = included.sum(axis=1)
    return tuple(int(c) for c in np.bincount(sizes, minlength=ACTION_COUNT + 1)[1:])
