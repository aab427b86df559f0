"""Consensus suggestion (SPEC §4): Borda order against a brute-force Kemeny oracle, every tier rule and its
boundary, attribute merging and where texts come from."""

from __future__ import annotations

from datetime import UTC, datetime
from itertools import combinations, permutations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from curation.consensus import (
    AnnotationView,
    ConsensusThresholds,
    ConsensusTier,
    borda_order,
    borda_points,
    build_consensus,
    choose_source,
    merge_attributes,
    suggest_consensus,
)
from curation.errors import ValidationFailed
from schemas import ACTIONS, Action, Annotation, ProjectConfig, Ranking, SceneAttributes, TrafficSide
from schemas.annotation import CrowdDensity, Environment, StaticObstacles

F, FL, FR, TL, TR, S = ACTIONS

rankings = st.tuples(st.permutations(ACTIONS), st.integers(1, 6)).map(lambda t: tuple(t[0][: t[1]]))


def tau_distance(order: tuple[Action, ...], reference: tuple[Action, ...]) -> int:
    """Discordant pairs between two complete orders of the same actions."""
    position = {a: i for i, a in enumerate(reference)}
    return sum(position[x] > position[y] for x, y in combinations(order, 2))


def kemeny_optimum(a: tuple[Action, ...], b: tuple[Action, ...]) -> int:
    """Oracle: the least total Kendall τ distance to A|C and B|C over every ordering of C = A ∩ B."""
    common = set(a) & set(b)
    a_c = tuple(x for x in a if x in common)
    b_c = tuple(x for x in b if x in common)
    return min(tau_distance(order, a_c) + tau_distance(order, b_c) for order in permutations(common))


# ------------------------------------------------------------------------------------------------ order


@given(rankings, rankings, st.sampled_from(list(TrafficSide)))
def test_borda_order_is_kemeny_optimal(a, b, side):
    order = borda_order(a, b, side)
    common = set(a) & set(b)
    assert set(order) == common and len(order) == len(common)
    if common:
        a_c = tuple(x for x in a if x in common)
        b_c = tuple(x for x in b if x in common)
        assert tau_distance(order, a_c) + tau_distance(order, b_c) == kemeny_optimum(a, b)


def test_borda_points_hand_case():
    # A = F, FL, TL → 2, 1, 0; B = FL, TL, F → FL 2, TL 1, F 0. Sums: F 2, FL 3, TL 1.
    assert borda_points((F, FL, TL), (FL, TL, F)) == {F: 2, FL: 3, TL: 1}
    assert borda_order((F, FL, TL), (FL, TL, F)) == (FL, F, TL)


def test_borda_points_come_from_the_rankings_restricted_to_the_common_set():
    # Restricted to C = {F, FL}: A|C = (FL, F), B|C = (F, FL) → 1 point each, a tie that the efficiency
    # tier settles for F. Positions in the unrestricted A (FL first of five) would wrongly favour FL.
    assert borda_points((FL, TL, TR, S, F), (F, FL)) == {F: 1, FL: 1}
    assert borda_order((FL, TL, TR, S, F), (F, FL)) == (F, FL)


def test_borda_ties_go_to_the_efficiency_tier_first():
    assert borda_order((TL, F), (F, TL)) == (F, TL)
    assert borda_order((S, FR), (FR, S)) == (FR, S)
    # even when the tie order puts Stop first: the tier decides before the tie order
    assert borda_order((S, F), (F, S), (Action.STOP,)) == (F, S)


def test_borda_ties_within_a_tier_follow_the_traffic_side():
    assert borda_order((FL, FR), (FR, FL), TrafficSide.KEEP_RIGHT) == (FR, FL)
    assert borda_order((FL, FR), (FR, FL), TrafficSide.KEEP_LEFT) == (FL, FR)
    assert borda_order((TL, TR), (TR, TL), "keep_left") == (TL, TR)
    # an explicit tie order wins over the default side
    assert borda_order((FL, FR), (FR, FL), (Action.MOVE_FORWARD_LEFT,)) == (FL, FR)
    assert suggest_consensus((FL, FR), (FR, FL), tie_order=TrafficSide.KEEP_LEFT).actions == (FL, FR)


def test_rankings_with_a_repeated_action_are_rejected():
    with pytest.raises(ValidationFailed):
        suggest_consensus((F, F), (F,))


# ------------------------------------------------------------------------------------------------ tiers


def test_identical_rankings_are_auto():
    suggestion = suggest_consensus((F, FR, S), (F, FR, S))
    assert suggestion.tier is ConsensusTier.AUTO
    assert suggestion.reasons == []
    assert suggestion.actions == (F, FR, S)
    assert (suggestion.jaccard, suggestion.kendall) == (1.0, 0.0)


def test_no_common_action_is_adjudicated():
    suggestion = suggest_consensus((F, FL), (S,))
    assert suggestion.tier is ConsensusTier.ADJUDICATE
    assert suggestion.actions == ()
    assert "no common action" in suggestion.reasons


def test_top1_of_a_missing_from_b_is_adjudicated():
    # J = 1/2 (not below the threshold), so the top-1 rule alone decides.
    suggestion = suggest_consensus((S, F), (F,))
    assert suggestion.tier is ConsensusTier.ADJUDICATE
    assert suggestion.reasons == ["top-1 of A (Stop) not in B"]
    assert suggestion.actions == (F,)


def test_top1_of_b_missing_from_a_is_adjudicated():
    suggestion = suggest_consensus((F,), (TR, F))
    assert suggestion.tier is ConsensusTier.ADJUDICATE
    assert suggestion.reasons == ["top-1 of B (Turn right) not in A"]


def test_jaccard_below_the_threshold_is_adjudicated():
    # same top-1, each top-1 in the other set, but J = 1/5
    suggestion = suggest_consensus((F, FL, TL), (F, FR, TR))
    assert suggestion.tier is ConsensusTier.ADJUDICATE
    assert suggestion.reasons == ["jaccard 0.20 < 0.50"]
    assert suggestion.actions == (F,)


def test_jaccard_exactly_at_the_threshold_is_not_adjudicated():
    # J = 2/4 = 0.5 exactly; |A Δ B| = 2 makes it review. K: TL and TR are tied in A and not in B: pairs
    # (TL,TR), (TL,S), (TR,S), (FR,TL), (FR,TR) cost ½ each → 2.5/15 ≈ 0.17, below 0.2.
    suggestion = suggest_consensus((F, FL), (F, FL, TL, TR))
    assert suggestion.jaccard == 0.5
    assert suggestion.kendall == pytest.approx(2.5 / 15)
    assert suggestion.tier is ConsensusTier.REVIEW
    assert suggestion.reasons == ["2 actions in only one set"]


def test_different_top1_is_review():
    # same set (J = 1), one swapped pair (K = 1/15), nothing in only one set
    suggestion = suggest_consensus((F, FL), (FL, F))
    assert suggestion.tier is ConsensusTier.REVIEW
    assert suggestion.reasons == ["top-1 differ (Move forward / Move forward-left)"]
    assert suggestion.actions == (F, FL)


def test_kendall_above_the_threshold_is_review():
    # same set and top-1; the last five reversed → 10 discordant pairs / 15
    suggestion = suggest_consensus((F, FL, FR, TL, TR, S), (F, S, TR, TL, FR, FL))
    assert suggestion.kendall == pytest.approx(10 / 15)
    assert suggestion.tier is ConsensusTier.REVIEW
    assert suggestion.reasons == ["kendall 0.67 > 0.20"]


def test_kendall_exactly_at_the_threshold_is_auto():
    # FR moved from third to last: discordant with TL, TR and S → 3/15 = 0.2, which is not above 0.2
    suggestion = suggest_consensus((F, FL, FR, TL, TR, S), (F, FL, TL, TR, S, FR))
    assert suggestion.kendall == 0.2
    assert suggestion.tier is ConsensusTier.AUTO


def test_symmetric_difference_at_the_threshold_is_review_and_below_is_auto():
    one_more = suggest_consensus((F, FL), (F, FL, S))  # |A Δ B| = 1, J = 2/3, K = 1.5/15
    assert one_more.tier is ConsensusTier.AUTO
    two_more = suggest_consensus((F, FL), (F, FL, TL, TR))
    assert two_more.tier is ConsensusTier.REVIEW and "2 actions in only one set" in two_more.reasons


def test_thresholds_are_configurable():
    strict = ConsensusThresholds(min_jaccard=0.7, max_kendall=0.05, max_symmetric_difference=1)
    suggestion = suggest_consensus((F, FL), (F, FL, S), thresholds=strict)
    assert suggestion.tier is ConsensusTier.ADJUDICATE and suggestion.reasons == ["jaccard 0.67 < 0.70"]
    reviewed = suggest_consensus(
        (F, FL, S), (F, FL, TL, S), thresholds=ConsensusThresholds(max_symmetric_difference=1)
    )
    assert reviewed.tier is ConsensusTier.REVIEW and reviewed.reasons == ["1 action in only one set"]
    assert ConsensusThresholds.from_config(ProjectConfig().consensus) == ConsensusThresholds()
    with pytest.raises(ValueError):
        ConsensusThresholds(min_jaccard=1.5)


def test_review_lists_every_rule_that_fired():
    # B = (FL, TL, FR, F, TR, S) against A = (F, FL, FR, TL): opposite on F-FL, F-FR, F-TL and FR-TL (4), and
    # TR-S is tied in A only (½) → K = 4.5/15 = 0.3. J = 4/6, tops in each other's sets, Δ = {TR, S}.
    suggestion = suggest_consensus((F, FL, FR, TL), (FL, TL, FR, F, TR, S))
    assert suggestion.kendall == pytest.approx(0.3)
    assert suggestion.tier is ConsensusTier.REVIEW
    assert suggestion.reasons == [
        "top-1 differ (Move forward / Move forward-left)",
        "kendall 0.30 > 0.20",
        "2 actions in only one set",
    ]


@given(rankings, rankings)
def test_tier_rules_hold_for_any_pair(a, b):
    suggestion = suggest_consensus(a, b)
    set_a, set_b = set(a), set(b)
    must_adjudicate = not (set_a & set_b) or a[0] not in set_b or b[0] not in set_a or suggestion.jaccard < 0.5
    must_review = a[0] != b[0] or suggestion.kendall > 0.2 or len(set_a ^ set_b) >= 2
    if must_adjudicate:
        assert suggestion.tier is ConsensusTier.ADJUDICATE
    elif must_review:
        assert suggestion.tier is ConsensusTier.REVIEW
    else:
        assert suggestion.tier is ConsensusTier.AUTO and suggestion.reasons == []
    assert bool(suggestion.reasons) == (suggestion.tier is not ConsensusTier.AUTO)
    # symmetric in everything but the slot labels
    assert suggest_consensus(b, a).tier is suggestion.tier
    assert suggest_consensus(b, a).actions == suggestion.actions


# ----------------------------------------------------------------------------------- attributes, sources


def test_merge_takes_the_more_complex_ordinal_value():
    first = SceneAttributes(
        crowd_density=CrowdDensity.SPARSE,
        static_obstacles=StaticObstacles.SOME,
        route_options=1,
        influential_pedestrians=4,
    )
    second = SceneAttributes(
        crowd_density=CrowdDensity.DENSE,
        static_obstacles=StaticObstacles.NONE,
        route_options=3,
        influential_pedestrians=2,
    )
    merged, reasons = merge_attributes(first, second)
    assert merged.crowd_density is CrowdDensity.DENSE
    assert merged.static_obstacles is StaticObstacles.SOME
    assert merged.route_options == 3
    assert merged.influential_pedestrians == 4
    assert reasons == []
    assert merge_attributes(second, first)[0] == merged  # the order does not matter for ordinal values


def test_merge_keeps_a_value_only_one_annotator_gave():
    merged, reasons = merge_attributes(
        SceneAttributes(crowd_density=CrowdDensity.MODERATE), SceneAttributes(environment=Environment.INDOOR)
    )
    assert merged == SceneAttributes(crowd_density=CrowdDensity.MODERATE, environment=Environment.INDOOR)
    assert reasons == []


def test_merge_reports_a_different_environment():
    merged, reasons = merge_attributes(
        SceneAttributes(environment=Environment.INDOOR), SceneAttributes(environment=Environment.OUTDOOR)
    )
    assert reasons == ["environment differs"]
    assert merged.environment is Environment.INDOOR  # the first (preferred) annotation's


def view(annotator: str, ranking: tuple[Action, ...], when: float, **attributes) -> AnnotationView:
    return AnnotationView(
        annotator=annotator,
        ranking=ranking,
        scene_description=f"scene by {annotator}",
        motion_prediction=f"motion by {annotator}",
        attributes=SceneAttributes(**attributes),
        submitted_at=when,
    )


def test_a_different_environment_makes_an_auto_item_review():
    result = build_consensus(
        view("ann", (F, S), 1.0, environment=Environment.INDOOR),
        view("bob", (F, S), 2.0, environment=Environment.OUTDOOR),
    )
    assert suggest_consensus((F, S), (F, S)).tier is ConsensusTier.AUTO
    assert result.tier is ConsensusTier.REVIEW
    assert result.reasons == ["environment differs"]


def test_a_different_environment_keeps_adjudicate_and_adds_its_reason():
    result = build_consensus(
        view("ann", (S,), 1.0, environment=Environment.INDOOR),
        view("bob", (F,), 2.0, environment=Environment.OUTDOOR),
    )
    assert result.tier is ConsensusTier.ADJUDICATE
    assert result.reasons[-1] == "environment differs"
    assert result.ranking == () and result.provenance["ranking"] is None


def test_texts_come_from_the_annotation_closer_to_the_consensus():
    # consensus (F, FL) equals B's ranking; A also lists Stop → B is closer although A was first
    a = view("ann", (F, FL, S), 1.0, environment=Environment.OUTDOOR)
    b = view("bob", (F, FL), 2.0, environment=Environment.OUTDOOR, crowd_density=CrowdDensity.DENSE)
    result = build_consensus(a, b)
    assert result.tier is ConsensusTier.AUTO
    assert result.ranking == (F, FL)
    assert (result.scene_description, result.motion_prediction) == ("scene by bob", "motion by bob")
    assert result.provenance["scene_description"] == result.provenance["motion_prediction"] == "bob"
    assert result.provenance["ranking"] == "bob"
    assert result.provenance["crowd_density"] == "bob"
    assert result.provenance["route_options"] is None
    assert choose_source(result.ranking, a, b) is b


def test_text_ties_go_to_the_first_submitted():
    earlier = view("ann", (F, S), 1.0)
    later = view("bob", (F, S), 2.0)
    assert choose_source((F, S), later, earlier) is earlier
    result = build_consensus(later, earlier)
    assert result.scene_description == "scene by ann"
    # different but equidistant: (F, FL) and (F, FR) are both 4·½/15 from (F,) → the earlier (y) wins
    assert choose_source((F,), view("x", (F, FL), 5.0), view("y", (F, FR), 3.0)).annotator == "y"


def test_slot_a_is_the_first_submitted_whatever_the_argument_order():
    early = view("ann", (S, F), datetime(2024, 1, 1, tzinfo=UTC))
    late = view("bob", (F,), datetime(2024, 1, 2, tzinfo=UTC))
    assert build_consensus(late, early).reasons == ["top-1 of A (Stop) not in B"]


def test_the_ranking_provenance_names_the_consensus_when_it_is_new():
    result = build_consensus(view("ann", (F, FL, TL), 1.0), view("bob", (FL, TL, F), 2.0))
    assert result.ranking == (FL, F, TL)
    assert result.provenance["ranking"] == "consensus"
    data = result.to_json()
    assert data["tier"] == "review" and data["consensus"] == ["Move forward-left", "Move forward", "Turn left"]


def test_annotation_view_from_a_stored_annotation():
    annotation = Annotation(
        id=3,
        item_id="abc",
        annotator="ann",
        status="submitted",
        scene_description="a corridor",
        motion_prediction="nobody moves",
        ranking=Ranking.of(["Move forward", "Stop"]),
        attributes=SceneAttributes(environment=Environment.INDOOR),
        submitted_at=datetime(2024, 5, 1, tzinfo=UTC),
    )
    annotation_view = AnnotationView.from_annotation(annotation)
    assert annotation_view.ranking == (F, S)
    assert annotation_view.attributes.environment is Environment.INDOOR
    assert annotation_view.submitted_at == datetime(2024, 5, 1, tzinfo=UTC)
