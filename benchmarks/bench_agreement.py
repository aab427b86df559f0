"""Benchmark ``compute_agreement`` against a naive pure-Python α-MASI measured in the same run.

Builds N synthetic items (two annotators each, coders rotating over a pool, a third rating on some items),
times ``compute_agreement`` with its bootstrap, then times a straightforward per-item Python loop computing
α-MASI (and its item-resampling bootstrap) on a subset, and extrapolates that baseline per item to N items and
the same number of resamples. Prints both times and the speed-up.

    python benchmarks/bench_agreement.py [--items N] [--resamples R] [--subset S]
"""

from __future__ import annotations

import argparse
import random
import sys
import time
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

from curation.agreement import Rating, compute_agreement
from schemas import ACTIONS, Action

ANNOTATORS = 20
THIRD_RATING_SHARE = 0.1


def synthetic_ratings(items: int, seed: int) -> list[Rating]:
    """Two mostly agreeing annotators per item: the second drops or adds an action or swaps the top two."""
    rng = np.random.default_rng(seed)
    orders = rng.random((items, len(ACTIONS))).argsort(axis=1)
    sizes = rng.choice(np.arange(1, 7), p=[0.15, 0.3, 0.3, 0.15, 0.07, 0.03], size=items)

    def perturbed(base_sizes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        roll = rng.random(items)
        new_sizes = np.clip(base_sizes + np.where(roll < 0.15, -1, 0) + np.where(roll > 0.8, 1, 0), 1, 6)
        new_orders = orders.copy()
        swap = (rng.random(items) < 0.1) & (new_sizes > 1)
        new_orders[swap, 0], new_orders[swap, 1] = orders[swap, 1], orders[swap, 0]
        return new_orders, new_sizes

    second_orders, second_sizes = perturbed(sizes)
    third_orders, third_sizes = perturbed(sizes)
    has_third = rng.random(items) < THIRD_RATING_SHARE
    offsets = rng.integers(1, ANNOTATORS, size=(items, 2))

    def ranking(order: np.ndarray, size: int) -> tuple[Action, ...]:
        return tuple(ACTIONS[j] for j in order[:size])

    ratings = []
    for i in range(items):
        first = i % ANNOTATORS
        second = (first + int(offsets[i, 0])) % ANNOTATORS
        item = f"item{i:06d}"
        ratings.append(Rating(item, f"annotator{first:02d}", ranking(orders[i], int(sizes[i])), 1.0))
        ratings.append(
            Rating(item, f"annotator{second:02d}", ranking(second_orders[i], int(second_sizes[i])), 2.0)
        )
        if has_third[i]:
            third = (first + int(offsets[i, 1])) % ANNOTATORS
            if third != second:
                ratings.append(
                    Rating(item, f"annotator{third:02d}", ranking(third_orders[i], int(third_sizes[i])), 3.0)
                )
    return ratings


# ----------------------------------------------------------------------------------- the naive baseline


def float_masi(x: frozenset[Action], y: frozenset[Action]) -> float:
    """MASI in plain floats, as a straightforward implementation (e.g. nltk's) writes it."""
    shared, union = len(x & y), len(x | y)
    if x == y:
        monotonicity = 1.0
    elif shared == min(len(x), len(y)):
        monotonicity = 2 / 3
    elif shared:
        monotonicity = 1 / 3
    else:
        monotonicity = 0.0
    return 1.0 - shared / union * monotonicity


def naive_item_loop(units: Sequence[Sequence[frozenset[Action]]]) -> tuple[float, dict[frozenset[Action], float]]:
    """Per item, every ordered pair of values: observed disagreement and pairable value counts."""
    observed = 0.0
    marginals: dict[frozenset[Action], float] = defaultdict(float)
    for values in units:
        m = len(values)
        if m < 2:
            continue
        for i, x in enumerate(values):
            marginals[x] += 1.0
            for j, y in enumerate(values):
                if i != j:
                    observed += float_masi(x, y) / (m - 1)
    return observed, marginals


def naive_finish(observed: float, marginals: dict[frozenset[Action], float]) -> float:
    """Expected disagreement over every pair of values seen, then α."""
    n = sum(marginals.values())
    expected = sum(nx * ny * float_masi(x, y) for x, nx in marginals.items() for y, ny in marginals.items())
    return 1.0 - (n - 1.0) * observed / expected


def units_of(ratings: Sequence[Rating]) -> list[list[frozenset[Action]]]:
    by_item: dict[str, list[frozenset[Action]]] = defaultdict(list)
    for rating in ratings:
        by_item[rating.item].append(frozenset(rating.ranking))
    return [values for values in by_item.values() if len(values) >= 2]


def time_naive(units: list[list[frozenset[Action]]], resamples: int, seed: int) -> tuple[float, float, float]:
    """α of the units, and the mean seconds per naive α of a resample: (α, item-loop part, finishing part)."""
    alpha = naive_finish(*naive_item_loop(units))
    rng = random.Random(seed)
    loop_seconds = finish_seconds = 0.0
    for _ in range(resamples):
        start = time.perf_counter()
        sample = rng.choices(units, k=len(units))
        sums = naive_item_loop(sample)
        middle = time.perf_counter()
        naive_finish(*sums)
        finish_seconds += time.perf_counter() - middle
        loop_seconds += middle - start
    return alpha, loop_seconds / resamples, finish_seconds / resamples


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--items", type=int, default=100_000, help="synthetic items (default 100,000)")
    parser.add_argument("--resamples", type=int, default=1000, help="bootstrap resamples (default 1,000)")
    parser.add_argument(
        "--subset", type=int, default=2000, help="items the naive baseline runs on (default 2,000)"
    )
    parser.add_argument("--naive-resamples", type=int, default=10, help="naive resamples timed (default 10)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    ratings = synthetic_ratings(args.items, args.seed)
    start = time.perf_counter()
    report = compute_agreement(ratings, bootstrap=args.resamples, seed=args.seed)
    fast_seconds = time.perf_counter() - start
    print(f"items: {report.items:,}  ratings: {len(ratings):,}  annotators: {report.annotators}")
    print(f"alpha_masi: {report.alpha_masi:.4f}  95% CI: {report.alpha_masi_ci}")
    print(f"compute_agreement (all metrics, {args.resamples:,} resamples): {fast_seconds:.2f} s")

    subset_items = {f"item{i:06d}" for i in range(min(args.subset, args.items))}
    subset = [r for r in ratings if r.item in subset_items]
    units = units_of(subset)
    naive_alpha, loop_seconds, finish_seconds = time_naive(units, args.naive_resamples, args.seed)
    check = compute_agreement(subset, bootstrap=0).alpha_masi
    if check is None or abs(check - naive_alpha) > 1e-9:
        raise SystemExit(f"the naive α ({naive_alpha}) and compute_agreement ({check}) disagree")
    per_alpha = loop_seconds * report.items / len(units) + finish_seconds
    baseline_seconds = per_alpha * (1 + args.resamples)
    print(
        f"naive α-MASI on {len(units):,} items: {1000 * (loop_seconds + finish_seconds):.1f} ms per α "
        f"(item loop {1000 * loop_seconds:.1f} ms + finish {1000 * finish_seconds:.1f} ms), same value"
    )
    print(
        f"naive baseline extrapolated to {report.items:,} items × {1 + args.resamples:,} α "
        f"(point + resamples): {baseline_seconds:.1f} s"
    )
    print(f"speed-up: {baseline_seconds / fast_seconds:.0f}×")


if __name__ == "__main__":
    main()
