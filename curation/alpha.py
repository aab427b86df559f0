"""Krippendorff's α for set-valued codes, vectorised over the 64 possible action sets.

A unit (item) enters α only through its multiset of values, so units with the same multiset are pooled into
one *pattern* with a frequency. The coincidence sums then need one row per pattern, not per item, and a
bootstrap over items is a multinomial draw of pattern frequencies: resampling ``n`` items with replacement
and counting how often each pattern was drawn has exactly that distribution. This keeps 100,000 items with
1,000 resamples to a fraction of a second.

α = 1 − (n − 1) · Σ_u Σ_ck n_uc n_uk δ_ck / (m_u − 1)  /  Σ_ck n_c n_k δ_ck, with ``m_u`` the values in unit
``u`` (units with fewer than two values are dropped), ``n_c`` the pairable values equal to ``c`` and ``n`` all
pairable values. α is undefined (``None``) when no unit has two values or all pairable values are equal.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from curation.distances import MASK_VALUES

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class UnitPatterns:
    """Distinct value multisets of the pairable units, with how many units share each one.

    ``counts[p, c]`` is how many coders gave value ``c`` in pattern ``p``; ``frequency[p]`` how many units
    have pattern ``p``. Only units with at least two values are kept (Krippendorff drops the others).
    """

    counts: FloatArray
    frequency: FloatArray

    @classmethod
    def from_units(cls, units: Iterable[Sequence[int]]) -> UnitPatterns:
        """Pool units given as sequences of values (masks in ``0..63``), one value per coder."""
        pooled = Counter(tuple(sorted(values)) for values in units if len(values) >= 2)
        counts = np.zeros((len(pooled), MASK_VALUES), dtype=np.float64)
        frequency = np.zeros(len(pooled), dtype=np.float64)
        for row, (values, units_with_pattern) in enumerate(pooled.items()):
            if min(values) < 0 or max(values) >= MASK_VALUES:
                raise ValueError(f"unit values must be in 0..{MASK_VALUES - 1}, got {values}")
            np.add.at(counts[row], list(values), 1.0)
            frequency[row] = units_with_pattern
        return cls(counts, frequency)

    @property
    def units(self) -> int:
        return int(self.frequency.sum())

    def observed_disagreement(self, distance: FloatArray) -> FloatArray:
        """Per pattern: Σ_ck n_uc n_uk δ_ck / (m_u − 1), the unit's share of the numerator."""
        values_per_unit = self.counts.sum(axis=1)
        pair_sums = ((self.counts @ distance) * self.counts).sum(axis=1)
        return np.asarray(pair_sums / (values_per_unit - 1), dtype=np.float64)


def alpha_from_sums(
    disagreement: FloatArray, pairable: FloatArray, marginals: FloatArray, distance: FloatArray
) -> FloatArray:
    """α for many data sets at once (one per row); NaN where α is undefined.

    ``disagreement`` is Σ over units of the observed disagreement, ``pairable`` the number of pairable
    values ``n`` and ``marginals`` (rows × 64) the pairable value counts ``n_c``.
    """
    expected = ((marginals @ distance) * marginals).sum(axis=1)
    defined = (pairable >= 2) & (expected > 0)
    safe_expected = np.where(defined, expected, 1.0)
    alpha = 1.0 - (pairable - 1.0) * disagreement / safe_expected
    return np.where(defined, alpha, np.nan)


def _as_optional(value: float) -> float | None:
    return None if np.isnan(value) else float(value)


def pattern_alpha(patterns: UnitPatterns, distance: FloatArray) -> float | None:
    """Krippendorff's α of the pooled units under a 64×64 value distance; ``None`` when undefined."""
    if patterns.units == 0:
        return None
    weights = patterns.frequency[np.newaxis, :]
    alpha = alpha_from_sums(
        weights @ patterns.observed_disagreement(distance),
        weights @ patterns.counts.sum(axis=1),
        weights @ patterns.counts,
        distance,
    )
    return _as_optional(alpha[0])


def bootstrap_alpha_interval(
    patterns: UnitPatterns,
    distance: FloatArray,
    *,
    resamples: int = 1000,
    seed: int = 0,
    confidence: float = 0.95,
    chunk: int = 200,
) -> tuple[float, float] | None:
    """Percentile bootstrap interval of α, resampling units with replacement (seeded, reproducible).

    Resamples in which α is undefined (every value equal) are left out; ``None`` when no resample has a
    defined α or there is nothing to resample.
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    if resamples <= 0 or patterns.units == 0:
        return None
    rng = np.random.Generator(np.random.PCG64(seed))
    units = patterns.units
    probabilities = patterns.frequency / units
    disagreement = patterns.observed_disagreement(distance)
    values_per_unit = patterns.counts.sum(axis=1)
    alphas = []
    for start in range(0, resamples, chunk):
        size = min(chunk, resamples - start)
        weights = rng.multinomial(units, probabilities, size=size).astype(np.float64)
        alphas.append(
            alpha_from_sums(weights @ disagreement, weights @ values_per_unit, weights @ patterns.counts, distance)
        )
    sample = np.concatenate(alphas)
    sample = sample[~np.isnan(sample)]
    if sample.size == 0:
        return None
    tail = (1.0 - confidence) / 2.0 * 100.0
    low, high = np.percentile(sample, [tail, 100.0 - tail])
    return float(low), float(high)


def two_coder_alpha_by_group(
    groups: npt.NDArray[np.integer],
    values_a: npt.NDArray[np.integer],
    values_b: npt.NDArray[np.integer],
    group_count: int,
    distance: FloatArray,
) -> FloatArray:
    """α per group of two-value units (e.g. per annotator pair); NaN where undefined.

    Unit ``u`` belongs to ``groups[u]`` and holds the values ``values_a[u]`` and ``values_b[u]``.
    """
    # A two-value unit contributes 2·δ(a, b) / (2 − 1) to the numerator and 2 pairable values.
    disagreement = np.bincount(groups, weights=2.0 * distance[values_a, values_b], minlength=group_count)
    pairable = 2.0 * np.bincount(groups, minlength=group_count).astype(np.float64)
    marginals = (
        np.bincount(groups * MASK_VALUES + values_a, minlength=group_count * MASK_VALUES)
        + np.bincount(groups * MASK_VALUES + values_b, minlength=group_count * MASK_VALUES)
    ).reshape(group_count, MASK_VALUES)
    return alpha_from_sums(disagreement.astype(np.float64), pairable, marginals.astype(np.float64), distance)


def krippendorff_alpha(units: Iterable[Sequence[int]], distance: FloatArray) -> float | None:
    """α of units given as value sequences (one value per coder that coded the unit; missing coders omitted)."""
    return pattern_alpha(UnitPatterns.from_units(units), distance)
