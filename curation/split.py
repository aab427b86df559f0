"""Train/test split (SPEC §6): exact counts, seeded, optional stratification and sequence grouping, stored
and stable — re-running only assigns items that have no split yet."""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from datetime import UTC, datetime

import numpy as np
from sklearn.model_selection import GroupKFold, StratifiedGroupKFold, train_test_split

from curation.errors import CurationError
from curation.project import Project
from curation.storage import curation as curation_rows

TRAIN, TEST = "train", "test"


class SplitError(CurationError):
    """The split cannot be made as asked (e.g. too few items, a stratum too small)."""


def parse_test_size(value: str | float | int) -> float | int:
    """``79`` → 79 items; ``0.1`` → a fraction. Rejects anything else with a one-line error."""
    text = str(value).strip()
    try:
        number = float(text)
    except ValueError as e:
        raise SplitError(f"--test-size must be a count (e.g. 79) or a fraction (e.g. 0.1), not {text!r}") from e
    if number.is_integer() and ("." not in text or number >= 1):
        if number < 1:
            raise SplitError("--test-size must be at least 1 item")
        return int(number)
    if not 0 < number < 1:
        raise SplitError("a fractional --test-size must be between 0 and 1")
    return number


def count_test_items(total: int, test_size: float | int) -> int:
    """Number of test items: an absolute count, or the fraction rounded to nearest (789 × 0.1 → 79)."""
    if isinstance(test_size, int):
        return test_size
    return math.floor(total * test_size + 0.5)


def choose_test(
    ids: Sequence[str],
    n_test: int,
    seed: int,
    *,
    strata: Sequence[str] | None = None,
    groups: Sequence[str] | None = None,
) -> set[str]:
    """Pick ``n_test`` of ``ids`` for the test split with scikit-learn's splitters.

    Without groups the count is exact. With groups whole groups move together, so the test size is the
    closest a grouped fold gets to ``n_test``.
    """
    n = len(ids)
    if n_test <= 0:
        return set()
    if n_test >= n:
        return set(ids)
    if groups is None:
        try:
            _, test = train_test_split(
                list(ids), test_size=n_test, random_state=seed, shuffle=True, stratify=strata
            )
        except ValueError as e:
            raise SplitError(f"cannot stratify: {e}") from e
        return set(test)
    k = max(2, min(round(n / n_test), len(set(groups))))
    index = np.arange(n)
    if strata is not None:
        splitter = StratifiedGroupKFold(n_splits=k, shuffle=True, random_state=seed)
        folds = [test for _, test in splitter.split(index, strata, groups)]
    else:
        folds = [
            test for _, test in GroupKFold(n_splits=k, shuffle=True, random_state=seed).split(index, groups=groups)
        ]
    best = min(folds, key=lambda fold: (abs(len(fold) - n_test), tuple(fold[:1])))
    return {ids[i] for i in best}


def make_split(
    project: Project,
    *,
    test_size: float | int = 0.1,
    seed: int = 0,
    stratify: str | None = None,
    group_by: str | None = None,
    reshuffle: bool = False,
) -> dict[str, int]:
    """Assign resolved items to train/test and store it. Returns ``{"train": n, "test": n}``."""
    from curation.resolution import resolved_records

    if stratify not in (None, "difficulty"):
        raise SplitError(f"--stratify supports 'difficulty', not {stratify!r}")
    if group_by not in (None, "sequence_id"):
        raise SplitError(f"--group-by supports 'sequence_id', not {group_by!r}")
    records = resolved_records(project)
    if not records:
        raise SplitError("no resolved items to split: run `maction consensus` (and adjudicate) first")
    if stratify and any(r.difficulty is None for r in records):
        raise SplitError("--stratify difficulty needs difficulty tags: run `maction difficulty` first")
    with project.db.write() as conn:
        if reshuffle:
            curation_rows.clear_splits(conn)
        existing = {} if reshuffle else curation_rows.list_splits(conn)
        resolved_ids = {r.item.id for r in records}
        existing = {i: s for i, s in existing.items() if i in resolved_ids}
        target = count_test_items(len(records), test_size)
        if target >= len(records):
            raise SplitError(f"test size {target} leaves no training items ({len(records)} resolved)")
        new = [r for r in records if r.item.id not in existing]
        assignment: dict[str, str] = {}
        if group_by:
            # a new frame of a sequence that already has a split joins it: no near-duplicate leakage
            seq_split = {r.item.sequence_id: existing[r.item.id] for r in records if r.item.id in existing}
            for r in new:
                if r.item.sequence_id is not None and r.item.sequence_id in seq_split:
                    assignment[r.item.id] = seq_split[r.item.sequence_id]
            new = [r for r in new if r.item.id not in assignment]
        have_test = sum(1 for s in [*existing.values(), *assignment.values()] if s == TEST)
        need = max(0, min(len(new), target - have_test))
        ids = [r.item.id for r in new]
        strata = [r.difficulty.value for r in new] if stratify else None  # type: ignore[union-attr]
        groups = [r.item.sequence_id or f"item:{r.item.id}" for r in new] if group_by else None
        test_ids = choose_test(ids, need, seed, strata=strata, groups=groups) if new else set()
        assignment.update({i: TEST if i in test_ids else TRAIN for i in ids})
        curation_rows.put_splits(conn, assignment, seed, datetime.now(UTC))
        final = curation_rows.list_splits(conn)
    counts = Counter(final[i] for i in resolved_ids if i in final)
    return {TRAIN: counts.get(TRAIN, 0), TEST: counts.get(TEST, 0)}
