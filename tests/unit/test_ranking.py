"""The ranked-subset type, its text form, the forgiving parser and the protocol derivation."""

from __future__ import annotations

import itertools

import pytest
from hypothesis import given
from hypothesis import strategies as st

from schemas import (
    ACTIONS,
    Action,
    Judgement,
    Ranking,
    RankingError,
    TrafficSide,
    default_tie_order,
    derive_ranking,
    format_ranking,
    parse_ranking,
    protocol_deviations,
)

rankings = st.lists(st.sampled_from(ACTIONS), min_size=1, max_size=6, unique=True)
judgement_maps = st.fixed_dictionaries({a: st.sampled_from(list(Judgement)) for a in ACTIONS}).filter(
    lambda j: any(v is not Judgement.EXCLUDED for v in j.values())
)


def test_action_table_matches_spec():
    assert [(a.id, a.value, a.tier) for a in ACTIONS] == [
        (0, "Move forward", 0),
        (1, "Move forward-left", 1),
        (2, "Move forward-right", 1),
        (3, "Turn left", 2),
        (4, "Turn right", 2),
        (5, "Stop", 3),
    ]


def test_format_is_the_dataset_text():
    ranking = Ranking.of(["Move forward", "Move forward-left", "Stop"])
    assert ranking.format() == "1.Move forward 2.Move forward-left 3.Stop"


def test_ranking_rejects_empty_and_duplicates():
    with pytest.raises(ValueError):
        Ranking(())
    with pytest.raises(ValueError):
        Ranking.of(["Stop", "Stop"])


@given(rankings)
def test_parse_inverts_format(actions):
    result = parse_ranking(format_ranking(actions))
    assert result.actions == tuple(actions)
    assert result.issues == []


@given(rankings, st.sampled_from([", ", "; ", "\n", " "]), st.sampled_from(["{i}. ", "{i}) ", "{i} - ", ""]))
def test_parse_accepts_separators_and_numbering(actions, separator, numbering):
    text = separator.join(numbering.format(i=i) + a.value.upper() for i, a in enumerate(actions, 1))
    assert parse_ranking(text).actions == tuple(actions)


@pytest.mark.parametrize(
    "text",
    [
        "forward left",
        "forward-left",
        "move forward left",
        "Move Forward-Left",
        "1) Move forward-left.",
        "FORWARD LEFT!",
    ],
)
def test_parse_spellings_of_forward_left(text):
    result = parse_ranking(text)
    assert result.actions == (Action.MOVE_FORWARD_LEFT,)
    assert result.issues == []


def test_parse_reports_unknown_phrases_and_duplicates_keeping_first():
    result = parse_ranking("1.Stop 2.fly away 3.stop 4.Turn left")
    assert result.actions == (Action.STOP, Action.TURN_LEFT)
    assert "unknown phrase 'fly away'" in result.issues
    assert "duplicate 'Stop' ignored" in result.issues


@pytest.mark.parametrize("text", ["", "   ", "I cannot decide", None])
def test_parse_nothing_recognised_gives_empty_ranking_and_issue(text):
    result = parse_ranking(text)
    assert result.actions == ()
    assert "no action recognised" in result.issues or "empty ranking" in result.issues
    with pytest.raises(RankingError):
        _ = result.ranking


def test_parse_list_of_names():
    assert parse_ranking(["move forward", "Turn Right"]).actions == (Action.MOVE_FORWARD, Action.TURN_RIGHT)


def test_derive_orders_comfort_then_tier_then_traffic_side():
    j = {a: Judgement.COMFORTABLE for a in ACTIONS}
    j[Action.MOVE_FORWARD] = Judgement.UNCOMFORTABLE
    j[Action.STOP] = Judgement.EXCLUDED
    ranking = derive_ranking(j, traffic_side="keep_right")
    assert ranking.format() == ("1.Move forward-right 2.Move forward-left 3.Turn right 4.Turn left 5.Move forward")
    left = derive_ranking(j, traffic_side="keep_left")
    assert left.names[:2] == ["Move forward-left", "Move forward-right"]


def test_annotator_tie_order_breaks_remaining_ties():
    j = {a: Judgement.COMFORTABLE for a in ACTIONS}
    ranking = derive_ranking(j, tie_order=[Action.TURN_LEFT, Action.MOVE_FORWARD_LEFT])
    assert ranking.names == [
        "Move forward",
        "Move forward-left",
        "Move forward-right",
        "Turn left",
        "Turn right",
        "Stop",
    ]


def test_derive_rejects_all_excluded_and_missing_judgements():
    with pytest.raises(RankingError, match="every action is excluded"):
        derive_ranking({a: Judgement.EXCLUDED for a in ACTIONS})
    with pytest.raises(RankingError, match="no judgement for Stop"):
        derive_ranking({a: Judgement.COMFORTABLE for a in ACTIONS[:5]})


@given(judgement_maps, st.permutations(ACTIONS), st.sampled_from(list(TrafficSide)))
def test_derived_rankings_respect_the_protocol(j, tie_order, side):
    ranking = derive_ranking(j, tie_order=tie_order, traffic_side=side)
    assert set(ranking) == {a for a, v in j.items() if v is not Judgement.EXCLUDED}  # feasibility
    keys = [(0 if j[a] is Judgement.COMFORTABLE else 1, a.tier) for a in ranking]
    assert keys == sorted(keys)  # social norms, then efficiency
    assert protocol_deviations(ranking, j) == []


@given(judgement_maps)
def test_deviations_found_for_reversed_order(j):
    ranking = derive_ranking(j)
    reversed_ranking = Ranking(tuple(reversed(ranking.actions)))
    keys = [(0 if j[a] is Judgement.COMFORTABLE else 1, a.tier) for a in ranking]
    if len(set(keys)) > 1:
        assert protocol_deviations(reversed_ranking, j)


def test_deviations_name_excluded_and_missing_actions():
    j = {a: Judgement.EXCLUDED for a in ACTIONS}
    j[Action.MOVE_FORWARD] = Judgement.COMFORTABLE
    j[Action.TURN_LEFT] = Judgement.COMFORTABLE
    problems = protocol_deviations(Ranking.of(["Move forward", "Stop"]), j)
    assert "Stop is ranked but judged excluded" in problems
    assert "Turn left is feasible but not ranked" in problems


def test_default_tie_orders_are_permutations():
    for side in TrafficSide:
        order = default_tie_order(side)
        assert sorted(order, key=lambda a: a.id) == list(ACTIONS)
        tiers = [a.tier for a in order]
        assert tiers == sorted(tiers)


def test_every_pair_of_distinct_permutations_round_trips():
    for perm in itertools.permutations(ACTIONS[:4], 3):
        assert parse_ranking(format_ranking(perm)).actions == perm
