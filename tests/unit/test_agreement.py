"""Agreement metrics: hand-computed cases, cross-checks against nltk, krippendorff and scikit-learn, properties."""

from __future__ import annotations

import json
import math
import warnings
from datetime import UTC, datetime
from itertools import permutations

import krippendorff
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from nltk.metrics.agreement import AnnotationTask
from nltk.metrics.distance import masi_distance as nltk_masi_distance
from scipy.stats import kendalltau
from sklearn.metrics import cohen_kappa_score

from curation.agreement import Rating, compute_agreement, jaccard, kendall_distance, masi_distance
from curation.alpha import UnitPatterns, bootstrap_alpha_interval, krippendorff_alpha
from curation.distances import (
    EXACT_SET_MATRIX,
    JACCARD_DISTANCE_MATRIX,
    MASI_MATRIX,
    MASK_VALUES,
    action_mask,
    exact_set_distance,
    jaccard_distance,
    kendall_distances,
    mask_actions,
    ranking_positions,
)
from curation.errors import ValidationFailed
from schemas import ACTIONS, Action, Annotation, Ranking

F, FL, FR, TL, TR, S = ACTIONS

SET_DISTANCES = {"masi": masi_distance, "jaccard": jaccard_distance, "exact": exact_set_distance}
DISTANCE_MATRICES = {"masi": MASI_MATRIX, "jaccard": JACCARD_DISTANCE_MATRIX, "exact": EXACT_SET_MATRIX}
REPORT_ALPHA = {"masi": "alpha_masi", "jaccard": "alpha_jaccard", "exact": "alpha_exact"}

# ---------------------------------------------------------------------------------------------- helpers


def paired(*pairs: tuple[tuple[Action, ...], tuple[Action, ...]]) -> list[Rating]:
    """Items ``i0, i1, …`` each rated first by ``x`` then by ``y``."""
    ratings = []
    for index, (first, second) in enumerate(pairs):
        ratings.append(Rating(f"i{index}", "x", first, 1.0))
        ratings.append(Rating(f"i{index}", "y", second, 2.0))
    return ratings


def nltk_alpha(ratings: list[Rating], distance: str) -> float:
    """α from nltk's AnnotationTask, with our exact set distance passed in as its distance function."""
    data = [(r.annotator, r.item, frozenset(a.value for a in r.ranking)) for r in ratings]
    return float(AnnotationTask(data=data, distance=SET_DISTANCES[distance]).alpha())


def krippendorff_package_alpha(ratings: list[Rating], distance: str) -> float:
    """α from the ``krippendorff`` package: coders × items with NaN for missing, values = masks 0..63."""
    coders = sorted({r.annotator for r in ratings})
    items = sorted({r.item for r in ratings})
    data = np.full((len(coders), len(items)), np.nan)
    for r in ratings:
        data[coders.index(r.annotator), items.index(r.item)] = action_mask(r.ranking)
    table = DISTANCE_MATRICES[distance]

    def metric(v1, v2, i1, i2, n_v, dtype=np.float64):  # the package's DistanceMetric protocol
        return table[i1, i2].astype(dtype)

    with np.errstate(invalid="ignore"):  # the package returns NaN (0/0) when α is undefined
        return float(
            krippendorff.alpha(
                reliability_data=data, value_domain=np.arange(MASK_VALUES), level_of_measurement=metric
            )
        )


def sklearn_kappa(a: list[int] | np.ndarray, b: list[int] | np.ndarray) -> float:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return float(cohen_kappa_score(a, b))


def same_or_both_none(ours: float | None, theirs: float, tolerance: float = 1e-9) -> bool:
    if ours is None:
        return math.isnan(theirs)
    return math.isclose(ours, theirs, abs_tol=tolerance)


rankings = st.tuples(st.permutations(ACTIONS), st.integers(1, 6)).map(lambda t: tuple(t[0][: t[1]]))
coder_pool = [f"ann{i}" for i in range(5)]


@st.composite
def rating_sets(draw, min_items: int = 0, max_items: int = 12, max_coders: int = 4) -> list[Rating]:
    """Items rated by 1–4 coders drawn from a small pool (coders rotate, some items have missing data)."""
    ratings = []
    for index in range(draw(st.integers(min_items, max_items))):
        coders = draw(st.lists(st.sampled_from(coder_pool), min_size=1, max_size=max_coders, unique=True))
        for order, coder in enumerate(coders):
            ratings.append(Rating(f"item{index}", coder, draw(rankings), float(order)))
    return ratings


# ------------------------------------------------------------------------------------------ set distances


def test_masi_distance_uses_exact_thirds_for_each_monotonicity_case():
    # equal: J = 1, M = 1 → 0
    assert masi_distance({F, S}, {S, F}) == 0.0
    # subset: {F} ⊂ {F, FL}: J = 1/2, M = 2/3 → 1 − 1/3 = 2/3
    assert masi_distance({F}, {F, FL}) == 2 / 3
    # Passonneau's example shape {1,2} ⊂ {1,2,3,4}: J = 1/2, M = 2/3 → 2/3
    assert masi_distance({F, FL}, {F, FL, FR, TL}) == 2 / 3
    # overlap: {F, FL} vs {FL, S}: J = 1/3, M = 1/3 → 1 − 1/9 = 8/9
    assert masi_distance({F, FL}, {FL, S}) == 8 / 9
    # disjoint: M = 0 → 1
    assert masi_distance({F}, {S}) == 1.0
    # subset with J = 5/6: {F..TR} ⊂ all six → 1 − (5/6)(2/3) = 1 − 5/9 = 4/9
    assert masi_distance(ACTIONS[:5], ACTIONS) == 4 / 9


def test_jaccard_hand_cases_and_empty_sets():
    assert jaccard({F, FL}, {FL, S}) == 1 / 3  # 1 shared of 3
    assert jaccard({F}, {F, FL, FR, S}) == 1 / 4
    assert jaccard((), ()) == 1.0  # two empty sets are identical
    assert jaccard_distance({F}, {S}) == 1.0
    assert exact_set_distance((F, S), (S, F)) == 0.0  # order does not matter for sets


def test_masi_matches_nltk_masi_distance_on_every_pair_of_sets():
    # nltk 3.9+ uses exact thirds (2/3, 1/3); older releases used 0.67/0.33, which moves a distance by at most
    # J·0.0034 < 0.004 — hence the tolerance. The exact thirds themselves are checked by hand above.
    sets = [mask_actions(m) for m in range(1, MASK_VALUES)]
    worst = max(abs(masi_distance(x, y) - nltk_masi_distance(set(x), set(y))) for x in sets for y in sets)
    assert worst < 0.004


def test_distance_tables_agree_with_scalar_functions():
    for name, table in DISTANCE_MATRICES.items():
        for m in range(MASK_VALUES):
            for n in range(0, MASK_VALUES, 7):
                assert table[m, n] == SET_DISTANCES[name](mask_actions(m), mask_actions(n))
    assert not MASI_MATRIX.flags.writeable


def test_mask_round_trip():
    for m in range(MASK_VALUES):
        assert action_mask(mask_actions(m)) == m
    assert action_mask([S]) == 1 << 5
    with pytest.raises(ValueError):
        mask_actions(64)


# ------------------------------------------------------------------------------------------- Kendall K^(p)


def test_kendall_hand_cases():
    # one swapped pair (F, FL); every other pair agrees or is tied in both → 1/15
    assert kendall_distance((F, FL), (FL, F)) == 1 / 15
    # (F) vs (F, S): S is tied with FL, FR, TL, TR in the first and above them in the second → 4 · ½ / 15
    assert kendall_distance((F,), (F, S)) == 2 / 15
    # (F) vs (S): (F, S) opposite → 1; F vs 4 others tied in the second → 4 · ½; S vs 4 others → 4 · ½;
    # total 5 / 15
    assert kendall_distance((F,), (S,)) == 5 / 15
    # a full reversal disagrees on all 15 pairs
    assert kendall_distance(ACTIONS, ACTIONS[::-1]) == 1.0
    # p = 1 counts each half-tied pair fully: (F) vs (F, S) → 4/15
    assert kendall_distance((F,), (F, S), p=1.0) == 4 / 15
    # five listed actions and all six with the sixth last are the same bucket order
    assert kendall_distance(ACTIONS[:5], ACTIONS) == 0.0
    with pytest.raises(ValueError):
        kendall_distance((F,), (S,), p=1.5)


def test_kendall_on_full_rankings_equals_scipy_kendall_tau():
    # For complete rankings without ties K = discordant / 15 = (1 − τ) / 2.
    rng = np.random.default_rng(3)
    for _ in range(50):
        a, b = tuple(rng.permutation(ACTIONS)), tuple(rng.permutation(ACTIONS))
        tau = kendalltau(ranking_positions(a), ranking_positions(b)).statistic
        assert math.isclose(kendall_distance(a, b), (1 - tau) / 2, abs_tol=1e-12)


def bucket_order(ranking: tuple[Action, ...]) -> tuple[frozenset[Action], ...]:
    unlisted = frozenset(ACTIONS) - set(ranking)
    return tuple(frozenset([a]) for a in ranking) + ((unlisted,) if unlisted else ())


@given(rankings, rankings, rankings)
def test_kendall_is_a_metric_on_bucket_orders(a, b, c):
    d = kendall_distance(a, b)
    assert 0.0 <= d <= 1.0
    assert d == kendall_distance(b, a)
    assert (d == 0.0) == (bucket_order(a) == bucket_order(b))
    # Fagin et al.: K^(p) is a metric for p in [½, 1]
    assert kendall_distance(a, c) <= d + kendall_distance(b, c) + 1e-12


@given(st.lists(st.tuples(rankings, rankings), min_size=1, max_size=20), st.sampled_from([0.0, 0.5, 1.0]))
def test_vectorised_kendall_matches_scalar(pairs, p):
    positions_a = np.array([ranking_positions(a) for a, _ in pairs], dtype=np.int8)
    positions_b = np.array([ranking_positions(b) for _, b in pairs], dtype=np.int8)
    expected = [kendall_distance(a, b, p) for a, b in pairs]
    assert kendall_distances(positions_a, positions_b, p).tolist() == pytest.approx(expected, abs=1e-15)


# ------------------------------------------------------------------------------------- Krippendorff's α


def test_alpha_hand_case_with_disjoint_values():
    # i0 {F}/{F}, i1 {F}/{S}, i2 {S}/{S}: n = 6, n_F = n_S = 3. Σ o·δ = o_FS + o_SF = 2 (δ = 1 for every
    # distance: the sets are disjoint); Σ n_c n_k δ = 3·3·2 = 18; α = 1 − (6 − 1)·2/18 = 4/9.
    ratings = paired(((F,), (F,)), ((F,), (S,)), ((S,), (S,)))
    report = compute_agreement(ratings, bootstrap=0)
    for key in ("alpha_masi", "alpha_jaccard", "alpha_exact"):
        assert getattr(report, key) == pytest.approx(4 / 9, abs=1e-15)


def test_alpha_hand_case_with_a_subset():
    # i0 {F, FL}/{F}, i1 {S}/{S}: n = 4; values {F,FL}: 1, {F}: 1, {S}: 2.
    # MASI: δ({F,FL},{F}) = 1 − ½·⅔ = ⅔, δ(·,{S}) = 1. Σ o·δ = 2·⅔ = 4/3.
    #   Σ n_c n_k δ = 2·(1·1·⅔ + 1·2·1 + 1·2·1) = 28/3.  α = 1 − 3·(4/3)/(28/3) = 1 − 12/28 = 4/7.
    # Jaccard: δ = ½ → Σ o·δ = 1, Σ n n δ = 2·(½ + 2 + 2) = 9, α = 1 − 3/9 = 2/3.
    # exact: δ = 1 → Σ o·δ = 2, Σ n n δ = 2·(1 + 2 + 2) = 10, α = 1 − 6/10 = 2/5.
    report = compute_agreement(paired(((F, FL), (F,)), ((S,), (S,))), bootstrap=0)
    assert report.alpha_masi == pytest.approx(4 / 7, abs=1e-15)
    assert report.alpha_jaccard == pytest.approx(2 / 3, abs=1e-15)
    assert report.alpha_exact == pytest.approx(2 / 5, abs=1e-15)


def test_alpha_with_missing_data_and_rotating_coders():
    # i0 rated by x {F}, y {F}, z {S}; i1 by y {S}, z {S}; i2 by x {F}, z {F}; i3 by x only (dropped).
    # i0 (m = 3): o_FF += 2·1/2 = 1, o_FS = o_SF += 2·1/2 = 1; i1: o_SS += 2; i2: o_FF += 2.
    # n = 7 with n_F = 4, n_S = 3. Σ o·δ = 2; Σ n_c n_k δ = 2·4·3 = 24; α = 1 − 6·2/24 = 0.5.
    ratings = [
        Rating("i0", "x", (F,), 1),
        Rating("i0", "y", (F,), 2),
        Rating("i0", "z", (S,), 3),
        Rating("i1", "y", (S,), 1),
        Rating("i1", "z", (S,), 2),
        Rating("i2", "x", (F,), 1),
        Rating("i2", "z", (F,), 2),
        Rating("i3", "x", (TL,), 1),
    ]
    report = compute_agreement(ratings, bootstrap=0)
    assert report.items == 3
    assert report.alpha_exact == pytest.approx(0.5, abs=1e-15)
    assert report.alpha_masi == pytest.approx(0.5, abs=1e-15)
    for distance in DISTANCE_MATRICES:
        assert nltk_alpha(ratings, distance) == pytest.approx(0.5, abs=1e-12)
        assert krippendorff_package_alpha(ratings, distance) == pytest.approx(0.5, abs=1e-12)


def test_alpha_with_a_three_coder_item_matches_both_libraries_on_set_distances():
    ratings = [
        Rating("a", "x", (F, FL, S), 1),
        Rating("a", "y", (F, FL), 2),
        Rating("a", "z", (FL, F, TL), 3),
        Rating("b", "y", (TR, S), 1),
        Rating("b", "z", (S,), 2),
        Rating("c", "z", (F, FR), 1),
        Rating("c", "x", (FR, F), 2),
        Rating("d", "x", (TL, S), 1),
        Rating("d", "y", (F,), 2),
    ]
    report = compute_agreement(ratings, bootstrap=0)
    for distance, key in REPORT_ALPHA.items():
        ours = getattr(report, key)
        assert ours == pytest.approx(nltk_alpha(ratings, distance), abs=1e-12)
        assert ours == pytest.approx(krippendorff_package_alpha(ratings, distance), abs=1e-12)


@settings(max_examples=150, deadline=None)
@given(rating_sets(min_items=1))
def test_alpha_matches_nltk_and_krippendorff(ratings):
    report = compute_agreement(ratings, bootstrap=0)
    pairable = [r for r in ratings if sum(o.item == r.item for o in ratings) >= 2]
    assume(pairable)
    for distance, key in REPORT_ALPHA.items():
        ours = getattr(report, key)
        theirs = krippendorff_package_alpha(ratings, distance)
        assert same_or_both_none(ours, theirs)
        if ours is not None:
            # nltk returns 1 instead of "undefined" when only one value occurs, so compare defined cases only
            assert ours == pytest.approx(nltk_alpha(ratings, distance), abs=1e-9)


def test_alpha_with_nltk_masi_distance_itself():
    # nltk's own masi_distance inside nltk's own α: an end-to-end check independent of our distance table.
    ratings = paired(((F, FL), (F,)), ((S,), (S, TL)), ((FR, F), (F, FR)), ((TL,), (TR,)), ((F,), (F, S, FL)))
    data = [(r.annotator, r.item, frozenset(a.value for a in r.ranking)) for r in ratings]
    theirs = AnnotationTask(data=data, distance=nltk_masi_distance).alpha()
    assert compute_agreement(ratings, bootstrap=0).alpha_masi == pytest.approx(theirs, abs=1e-3)


@settings(max_examples=100, deadline=None)
@given(st.lists(rankings, min_size=1, max_size=15))
def test_identical_annotations_give_alpha_one_when_defined(sets):
    report = compute_agreement(paired(*[(r, r) for r in sets]), bootstrap=50)
    distinct = {frozenset(r) for r in sets}
    if len(distinct) >= 2:
        assert report.alpha_masi == pytest.approx(1.0)
        assert report.alpha_jaccard == pytest.approx(1.0)
        assert report.alpha_exact == pytest.approx(1.0)
        assert report.alpha_masi_ci is not None
    else:
        # every value equal: no variation, α is 0/0
        assert report.alpha_masi is None and report.alpha_exact is None
    assert report.exact_set == report.exact_ranking == report.top1_agreement == 1.0
    assert report.mean_jaccard == 1.0 and report.mean_kendall == 0.0


def test_krippendorff_alpha_helper_drops_units_with_one_value():
    assert krippendorff_alpha([[1], [2]], MASI_MATRIX) is None  # nothing pairable
    assert krippendorff_alpha([[1, 1]], MASI_MATRIX) is None  # one value only
    # one unit with two different values: n = 2, Σ o·δ = 2δ, Σ n n δ = 2δ → α = 1 − 1·2δ/2δ = 0
    assert krippendorff_alpha([[1, 2], [4]], MASI_MATRIX) == 0.0


# -------------------------------------------------------------------------------------------- bootstrap


def realistic_ratings(items: int, seed: int) -> list[Rating]:
    """Two annotators who mostly agree: B drops or adds an action now and then, or swaps the top two."""
    rng = np.random.default_rng(seed)
    ratings = []
    for index in range(items):
        size = int(rng.integers(1, 5))
        first = tuple(ACTIONS[i] for i in rng.permutation(6)[:size])
        second = list(first)
        roll = rng.random()
        if roll < 0.2 and len(second) > 1:
            second.pop()
        elif roll < 0.4:
            extra = [a for a in ACTIONS if a not in second]
            if extra:
                second.append(extra[int(rng.integers(len(extra)))])
        elif roll < 0.5 and len(second) > 1:
            second[0], second[1] = second[1], second[0]
        coders = (f"c{index % 4}", f"c{(index + 1) % 4}")
        ratings.append(Rating(f"i{index}", coders[0], first, 1.0))
        ratings.append(Rating(f"i{index}", coders[1], tuple(second), 2.0))
    return ratings


def test_bootstrap_is_seeded_and_brackets_the_estimate():
    ratings = realistic_ratings(300, seed=1)
    first = compute_agreement(ratings, bootstrap=1000, seed=7)
    again = compute_agreement(ratings, bootstrap=1000, seed=7)
    other = compute_agreement(ratings, bootstrap=1000, seed=8)
    assert first.alpha_masi_ci == again.alpha_masi_ci
    assert first.alpha_masi_ci != other.alpha_masi_ci
    low, high = first.alpha_masi_ci
    assert low < first.alpha_masi < high
    assert compute_agreement(ratings, bootstrap=0).alpha_masi_ci is None


def test_bootstrap_matches_a_naive_item_resampling_bootstrap():
    # Drawing pattern frequencies from a multinomial is the same distribution as resampling items; the two
    # percentile intervals must agree up to Monte-Carlo error.
    ratings = realistic_ratings(200, seed=2)
    units = {}
    for r in ratings:
        units.setdefault(r.item, []).append(action_mask(r.ranking))
    unit_list = list(units.values())
    rng = np.random.default_rng(0)
    naive = []
    for _ in range(3000):
        sample = [unit_list[i] for i in rng.integers(0, len(unit_list), len(unit_list))]
        value = krippendorff_alpha(sample, MASI_MATRIX)
        if value is not None:
            naive.append(value)
    naive_low, naive_high = np.percentile(naive, [2.5, 97.5])
    low, high = bootstrap_alpha_interval(UnitPatterns.from_units(unit_list), MASI_MATRIX, resamples=3000, seed=1)
    assert low == pytest.approx(naive_low, abs=0.02)
    assert high == pytest.approx(naive_high, abs=0.02)


def test_bootstrap_of_perfect_agreement_is_a_point_interval():
    report = compute_agreement(paired(((F,), (F,)), ((S,), (S,)), ((F, TL), (F, TL))), bootstrap=200)
    assert report.alpha_masi == 1.0
    assert report.alpha_masi_ci == (1.0, 1.0)


def test_bootstrap_rejects_a_bad_confidence():
    with pytest.raises(ValueError):
        compute_agreement(paired(((F,), (S,))), confidence=1.0)


# ------------------------------------------------------------------------------------ per action, ranking


def test_per_action_kappa_and_ac1_hand_case():
    # Stop: 10 items, A includes it in 9, B in 8, both in 8 → A only 1, neither 1; p_o = 9/10.
    # κ: p_e = .9·.8 + .1·.2 = .74 → κ = (.9 − .74)/(1 − .74) = .16/.26.
    # AC1: π = (.9 + .8)/2 = .85, p_e = 2·.85·.15 = .255 → AC1 = (.9 − .255)/(1 − .255) = .645/.745.
    pairs = [((F, S), (F, S))] * 8 + [((F, S), (F,))] + [((F,), (F,))]
    stop = compute_agreement(paired(*pairs), bootstrap=0).per_action[S]
    assert (stop.rate_a, stop.rate_b, stop.agreement) == pytest.approx((0.9, 0.8, 0.9))
    assert stop.kappa == pytest.approx(0.16 / 0.26, abs=1e-12)
    assert stop.ac1 == pytest.approx(0.645 / 0.745, abs=1e-12)


def test_per_action_kappa_is_none_when_constant_and_ac1_is_still_defined():
    report = compute_agreement(paired(((F, S), (F,)), ((F,), (F, TL))), bootstrap=0)
    always = report.per_action[F]  # both slots always include Move forward: p_e = 1
    assert always.kappa is None and always.agreement == 1.0 and always.ac1 == 1.0
    never = report.per_action[FR]  # neither slot ever includes it
    assert never.kappa is None and never.rate_a == never.rate_b == 0.0
    # A never, B always has p_e = 0, so κ is defined: (0 − 0)/(1 − 0) = 0
    opposite = compute_agreement(paired(((F,), (F, S)), ((F,), (F, S))), bootstrap=0).per_action[S]
    assert opposite.kappa == 0.0 and opposite.agreement == 0.0


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(rankings, rankings), min_size=1, max_size=25))
def test_kappas_match_scikit_learn(pairs):
    report = compute_agreement(paired(*pairs), bootstrap=0)
    for action in ACTIONS:
        in_a = [int(action in a) for a, _ in pairs]
        in_b = [int(action in b) for _, b in pairs]
        assert same_or_both_none(report.per_action[action].kappa, sklearn_kappa(in_a, in_b), 1e-12)
    top_a, top_b = [a[0].id for a, _ in pairs], [b[0].id for _, b in pairs]
    assert same_or_both_none(report.top1_kappa, sklearn_kappa(top_a, top_b), 1e-12)


def test_ranking_rates_hand_case():
    report = compute_agreement(
        paired(
            ((F, FL), (F, FL)),  # same ranking
            ((F, FL), (FL, F)),  # same set, other order, top-1 differs
            ((F, S), (F,)),  # different set, same top-1
            ((TL,), (S,)),  # nothing shared
        ),
        bootstrap=0,
    )
    assert report.items == 4
    assert report.exact_ranking == 1 / 4
    assert report.exact_set == 2 / 4
    assert report.top1_agreement == 2 / 4
    # Jaccard: 1, 1, 1/2, 0 → mean 5/8
    assert report.mean_jaccard == 5 / 8
    # Kendall: 0, 1/15, 2/15 (as the hand case above), (TL) vs (S) = 5/15 → mean (8/15)/4 = 2/15
    assert report.mean_kendall == pytest.approx(2 / 15, abs=1e-15)
    # top-1 κ: tops A = F, F, F, TL; B = F, FL, F, S → p_o = 2/4; rows F:3, TL:1; cols F:2, FL:1, S:1;
    # p_e = (3·2)/16 = 6/16 → κ = (8/16 − 6/16)/(1 − 6/16) = 2/10
    assert report.top1_kappa == pytest.approx(0.2, abs=1e-12)


def test_cooccurrence_and_set_sizes():
    report = compute_agreement(paired(((F, S), (F,)), ((TL,), (S, TL, F))), bootstrap=0)
    counts = np.array(report.cooccurrence)
    # item 0: A {F, S} × B {F} → (F,F), (S,F); item 1: A {TL} × B {S, TL, F} → (TL,S), (TL,TL), (TL,F)
    expected = np.zeros((6, 6), dtype=int)
    for i, j in [(F, F), (S, F), (TL, S), (TL, TL), (TL, F)]:
        expected[i.id, j.id] += 1
    assert (counts == expected).all()
    data = report.to_json()
    assert data["set_sizes"]["a"] == {"1": 1, "2": 1, "3": 0, "4": 0, "5": 0, "6": 0}
    assert data["set_sizes"]["b"] == {"1": 1, "2": 0, "3": 1, "4": 0, "5": 0, "6": 0}


# -------------------------------------------------------------------------------------- slots and pairs


def test_slots_are_the_first_two_by_submission_time_but_alpha_uses_every_rating():
    ratings = [
        Rating("i0", "late", (S,), 30.0),
        Rating("i0", "early", (F,), 10.0),
        Rating("i0", "middle", (F,), 20.0),
    ]
    report = compute_agreement(ratings, bootstrap=0)
    assert report.exact_set == 1.0  # slots A = early, B = middle; "late" is not a slot
    assert report.annotators == 3
    # α sees all three values: n = 3, F: 2, S: 1 → Σ o·δ = 2·(2·1·1)/2 = 2, Σ n n δ = 2·2·1 = 4,
    # α = 1 − 2·2/4 = 0
    assert report.alpha_exact == 0.0


def test_equal_submission_times_fall_back_to_the_annotator_id():
    forward_first = compute_agreement(
        [Rating("i0", "b", (F, S), 1.0), Rating("i0", "a", (F,), 1.0), Rating("i0", "c", (F,), 0.5)], bootstrap=0
    )
    # c (0.5) is slot A, then a before b at the same time → B = a
    assert forward_first.exact_set == 1.0


def test_pairs_cover_every_annotator_pair_with_shared_items():
    ratings = [
        Rating("i0", "x", (F,), 1),
        Rating("i0", "y", (F,), 2),
        Rating("i0", "z", (S,), 3),
        Rating("i1", "y", (F, FL), 1),
        Rating("i1", "z", (F,), 2),
    ]
    pairs = {p.annotators: p for p in compute_agreement(ratings, bootstrap=0).pairs}
    assert set(pairs) == {("x", "y"), ("x", "z"), ("y", "z")}
    assert pairs[("x", "y")].items == 1 and pairs[("x", "y")].exact_set == 1.0
    assert pairs[("x", "y")].alpha_masi is None  # one item, same value: no variation
    yz = pairs[("y", "z")]
    assert yz.items == 2 and yz.exact_set == 0.0
    assert yz.mean_jaccard == pytest.approx((0 + 1 / 2) / 2)
    # y/z α-MASI equals the α of just their ratings, computed independently by nltk
    only_yz = [r for r in ratings if r.annotator in ("y", "z")]
    assert yz.alpha_masi == pytest.approx(nltk_alpha(only_yz, "masi"), abs=1e-12)


def test_duplicate_ratings_by_one_annotator_are_rejected():
    with pytest.raises(ValidationFailed, match="more than one rating by x"):
        compute_agreement([Rating("i0", "x", (F,), 1), Rating("i0", "x", (S,), 2)])


def test_rating_from_a_stored_annotation():
    annotation = Annotation(
        id=1,
        item_id="abc",
        annotator="ann",
        status="submitted",
        ranking=Ranking.of(["Turn left", "Stop"]),
        submitted_at=datetime(2024, 5, 1, tzinfo=UTC),
    )
    assert Rating.from_annotation(annotation) == Rating("abc", "ann", (TL, S), datetime(2024, 5, 1, tzinfo=UTC))
    with pytest.raises(ValidationFailed):
        Rating.from_annotation(annotation.model_copy(update={"submitted_at": None}))


def test_rating_validates_and_normalises_its_ranking():
    assert Rating("i", "x", ("Stop", "Move forward"), 1).ranking == (S, F)
    with pytest.raises(ValidationFailed):
        Rating("i", "x", (), 1)
    with pytest.raises(ValidationFailed):
        Rating("i", "x", (F, F), 1)


# ------------------------------------------------------------------------------------ undefined and JSON

SPEC_KEYS = {
    "items",
    "alpha_masi",
    "alpha_masi_ci",
    "alpha_jaccard",
    "alpha_exact",
    "exact_set",
    "exact_ranking",
    "top1_agreement",
    "top1_kappa",
    "mean_jaccard",
    "mean_kendall",
    "per_action",
}


def test_no_items_gives_nulls_not_errors():
    data = compute_agreement([Rating("lonely", "x", (F,), 1)]).to_json()
    assert data["items"] == 0
    assert set(data) >= SPEC_KEYS
    assert all(data[key] is None for key in SPEC_KEYS - {"items", "per_action"})
    assert list(data["per_action"]) == [a.value for a in ACTIONS]
    assert all(v is None for stats in data["per_action"].values() for v in stats.values())
    json.dumps(data, allow_nan=False)


def test_one_item():
    differing = compute_agreement(paired(((F,), (S,))), bootstrap=100)
    assert differing.items == 1 and differing.alpha_masi == 0.0 and differing.exact_set == 0.0
    same = compute_agreement(paired(((F,), (F,))), bootstrap=100).to_json()
    assert same["alpha_masi"] is None and same["alpha_masi_ci"] is None and same["top1_kappa"] is None
    json.dumps(same, allow_nan=False)


@settings(max_examples=150, deadline=None)
@given(rating_sets())
def test_report_json_is_complete_in_range_and_nan_free(ratings):
    report = compute_agreement(ratings, bootstrap=20)
    data = json.loads(json.dumps(report.to_json(), allow_nan=False))
    assert set(data) >= SPEC_KEYS
    assert set(data["per_action"]) == {a.value for a in ACTIONS}
    for key in ("alpha_masi", "alpha_jaccard", "alpha_exact"):
        assert data[key] is None or data[key] <= 1.0 + 1e-12
    for key in ("exact_set", "exact_ranking", "top1_agreement", "mean_jaccard", "mean_kendall"):
        assert data[key] is None or 0.0 <= data[key] <= 1.0
    for stats in data["per_action"].values():
        for key in ("kappa", "ac1"):
            assert stats[key] is None or -1.0 - 1e-12 <= stats[key] <= 1.0 + 1e-12
    assert data["top1_kappa"] is None or -1.0 - 1e-12 <= data["top1_kappa"] <= 1.0 + 1e-12
    if data["alpha_masi_ci"] is not None:
        low, high = data["alpha_masi_ci"]
        assert low <= high <= 1.0 + 1e-12
    assert sum(data["set_sizes"]["a"].values()) == data["items"]


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(rankings, rankings), min_size=1, max_size=20))
def test_swapping_slots_a_and_b_only_swaps_the_slot_specific_numbers(pairs):
    forward = compute_agreement(paired(*pairs), bootstrap=30, seed=5)
    swapped = compute_agreement(paired(*[(b, a) for a, b in pairs]), bootstrap=30, seed=5)
    for key in ("alpha_masi", "alpha_jaccard", "alpha_exact", "top1_kappa"):
        x, y = getattr(forward, key), getattr(swapped, key)
        assert (x is None and y is None) or x == pytest.approx(y, abs=1e-12)
    for key in ("exact_set", "exact_ranking", "top1_agreement", "mean_jaccard", "mean_kendall"):
        assert getattr(forward, key) == pytest.approx(getattr(swapped, key), abs=1e-12)
    for action in ACTIONS:
        f, s = forward.per_action[action], swapped.per_action[action]
        assert (f.rate_a, f.rate_b) == (s.rate_b, s.rate_a)
        assert f.agreement == s.agreement and f.ac1 == pytest.approx(s.ac1, abs=1e-12)
        assert (f.kappa is None and s.kappa is None) or f.kappa == pytest.approx(s.kappa, abs=1e-12)
    assert np.array_equal(np.array(forward.cooccurrence), np.array(swapped.cooccurrence).T)


def test_all_rankings_are_encoded_consistently():
    # every one of the 1,956 rankings of 1–6 actions round-trips through positions
    count = 0
    for size in range(1, 7):
        for ranking in permutations(ACTIONS, size):
            positions = ranking_positions(ranking)
            listed = sorted((p, a) for a, p in zip(ACTIONS, positions, strict=True) if p < 6)
            assert tuple(a for _, a in listed) == ranking
            count += 1
    assert count == 1956
