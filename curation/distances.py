"""Distances between action sets and between partial rankings, as scalars and as lookup tables.

A set of actions is also written as a 6-bit mask (bit ``action.id`` set when the action is in the set), so the
64 possible sets index the ``*_MATRIX`` tables that the vectorised agreement code uses. The tables are built
from the scalar functions below, so both forms agree by construction.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from fractions import Fraction

import numpy as np
import numpy.typing as npt

from schemas import ACTIONS, Action

ACTION_COUNT = len(ACTIONS)
MASK_VALUES = 1 << ACTION_COUNT
"""Number of distinct action sets (including the empty one): the value domain of set-valued α."""

ACTION_PAIRS: tuple[tuple[int, int], ...] = tuple(
    (i, j) for i in range(ACTION_COUNT) for j in range(i + 1, ACTION_COUNT)
)
"""The 15 unordered pairs of action ids over which the Kendall distance counts disagreements."""

UNLISTED = ACTION_COUNT
"""Position given to actions a partial ranking leaves out: all of them tie, after every listed action."""

_TWO_THIRDS = Fraction(2, 3)
_ONE_THIRD = Fraction(1, 3)


def _as_set(actions: Iterable[Action | str]) -> frozenset[Action]:
    return frozenset(Action(a) for a in actions)


def action_mask(actions: Iterable[Action | str]) -> int:
    """The 6-bit mask of an action set (order and duplicates ignored)."""
    mask = 0
    for action in _as_set(actions):
        mask |= 1 << action.id
    return mask


def mask_actions(mask: int) -> frozenset[Action]:
    """The action set a 6-bit mask stands for."""
    if not 0 <= mask < MASK_VALUES:
        raise ValueError(f"an action mask is in 0..{MASK_VALUES - 1}, got {mask}")
    return frozenset(a for a in ACTIONS if mask >> a.id & 1)


def _jaccard_fraction(a: frozenset[Action], b: frozenset[Action]) -> Fraction:
    union = len(a | b)
    return Fraction(len(a & b), union) if union else Fraction(1)


def jaccard(a: Iterable[Action | str], b: Iterable[Action | str]) -> float:
    """|A ∩ B| / |A ∪ B|; two empty sets count as identical (1.0)."""
    return float(_jaccard_fraction(_as_set(a), _as_set(b)))


def jaccard_distance(a: Iterable[Action | str], b: Iterable[Action | str]) -> float:
    """1 − Jaccard."""
    return float(1 - _jaccard_fraction(_as_set(a), _as_set(b)))


def masi_distance(a: Iterable[Action | str], b: Iterable[Action | str]) -> float:
    """MASI distance (Passonneau 2006): 1 − J·M with monotonicity M = 1 for equal sets, 2/3 when one set
    contains the other, 1/3 for a partial overlap and 0 for disjoint sets. Computed in exact thirds."""
    set_a, set_b = _as_set(a), _as_set(b)
    if set_a == set_b:
        monotonicity = Fraction(1)
    elif set_a <= set_b or set_b <= set_a:
        monotonicity = _TWO_THIRDS
    elif set_a & set_b:
        monotonicity = _ONE_THIRD
    else:
        monotonicity = Fraction(0)
    return float(1 - _jaccard_fraction(set_a, set_b) * monotonicity)


def exact_set_distance(a: Iterable[Action | str], b: Iterable[Action | str]) -> float:
    """Nominal distance on sets: 0 when equal, else 1."""
    return 0.0 if _as_set(a) == _as_set(b) else 1.0


def ranking_positions(ranking: Sequence[Action | str]) -> tuple[int, ...]:
    """Position of each action (by id) in a partial ranking; unlisted actions share position ``UNLISTED``."""
    positions = [UNLISTED] * ACTION_COUNT
    for position, action in enumerate(ranking):
        action_id = Action(action).id
        if positions[action_id] != UNLISTED:
            raise ValueError(f"{Action(action).value!r} is ranked twice")
        positions[action_id] = position
    return tuple(positions)


def _check_penalty(p: float) -> None:
    if not 0.0 <= p <= 1.0:
        raise ValueError(f"the tie penalty p must be in [0, 1], got {p}")


def kendall_distance(a: Sequence[Action | str], b: Sequence[Action | str], p: float = 0.5) -> float:
    """Normalised Kendall distance K^(p) between two partial rankings (Fagin et al. 2006).

    Each ranking is a bucket order over all six actions: listed actions in order, unlisted ones tied last.
    Over the 15 action pairs a pair costs 0 when both rankings order it the same way or both tie it, 1 when
    they order it oppositely, and ``p`` when exactly one ranking ties it. The sum is divided by 15, so the
    result is in [0, 1]; it is 0 exactly when both rankings are the same bucket order.
    """
    _check_penalty(p)
    pos_a, pos_b = ranking_positions(a), ranking_positions(b)
    opposite = 0
    tied_in_one = 0
    for i, j in ACTION_PAIRS:
        order_a = (pos_a[i] > pos_a[j]) - (pos_a[i] < pos_a[j])
        order_b = (pos_b[i] > pos_b[j]) - (pos_b[i] < pos_b[j])
        if (order_a == 0) != (order_b == 0):
            tied_in_one += 1
        elif order_a * order_b < 0:
            opposite += 1
    # One division at the end: thresholds such as 0.2 compare exactly at the boundary.
    return (opposite + p * tied_in_one) / len(ACTION_PAIRS)


def kendall_distances(
    positions_a: npt.NDArray[np.integer], positions_b: npt.NDArray[np.integer], p: float = 0.5
) -> npt.NDArray[np.float64]:
    """Row-wise ``kendall_distance`` for position arrays of shape (n, 6) as made by ``ranking_positions``."""
    _check_penalty(p)
    first = np.array([i for i, _ in ACTION_PAIRS])
    second = np.array([j for _, j in ACTION_PAIRS])
    order_a = np.sign(positions_a[:, first].astype(np.int8) - positions_a[:, second].astype(np.int8))
    order_b = np.sign(positions_b[:, first].astype(np.int8) - positions_b[:, second].astype(np.int8))
    tied_in_one = ((order_a == 0) != (order_b == 0)).sum(axis=1)
    opposite = (order_a * order_b < 0).sum(axis=1)
    return (opposite + p * tied_in_one) / len(ACTION_PAIRS)


def set_distance_matrix(distance: str) -> npt.NDArray[np.float64]:
    """The 64×64 table of a set distance (``"masi"``, ``"jaccard"`` or ``"exact"``) indexed by masks."""
    functions = {"masi": masi_distance, "jaccard": jaccard_distance, "exact": exact_set_distance}
    if distance not in functions:
        raise ValueError(f"unknown set distance {distance!r}; choose from {', '.join(functions)}")
    function = functions[distance]
    sets = [mask_actions(m) for m in range(MASK_VALUES)]
    table = np.array([[function(x, y) for y in sets] for x in sets], dtype=np.float64)
    table.setflags(write=False)
    return table


def _jaccard_table() -> npt.NDArray[np.float64]:
    sets = [mask_actions(m) for m in range(MASK_VALUES)]
    table = np.array([[jaccard(x, y) for y in sets] for x in sets], dtype=np.float64)
    table.setflags(write=False)
    return table


MASI_MATRIX = set_distance_matrix("masi")
JACCARD_DISTANCE_MATRIX = set_distance_matrix("jaccard")
EXACT_SET_MATRIX = set_distance_matrix("exact")
JACCARD_MATRIX = _jaccard_table()
"""Jaccard similarity of every pair of masks (read-only)."""
