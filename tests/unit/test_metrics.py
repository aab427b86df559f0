"""The paper's five metrics: hand-computed cases for every metric and edge, properties, and the dataset report."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from curation.metrics import (
    DuplicatePredictionId,
    EvaluationError,
    GoldSample,
    InvalidPredictionRecord,
    SampleScores,
    UnknownPredictionId,
    evaluate,
    load_predictions_jsonl,
    parse_prediction,
    score_sample,
)
from schemas import ACTIONS, Action, format_ranking

F = Action.MOVE_FORWARD
FL = Action.MOVE_FORWARD_LEFT
FR = Action.MOVE_FORWARD_RIGHT
TL = Action.TURN_LEFT
TR = Action.TURN_RIGHT
S = Action.STOP


def scores(pred_at_1: float, pred_at_n: float, apg: float, maa: float, er: float) -> SampleScores:
    return SampleScores(pred_at_1=pred_at_1, pred_at_n=pred_at_n, apg=apg, maa=maa, er=er)


def assert_scores(actual: SampleScores, expected: SampleScores) -> None:
    for name in ("pred_at_1", "pred_at_n", "apg", "maa", "er"):
        assert getattr(actual, name) == pytest.approx(getattr(expected, name)), name


# ------------------------------------------------------------------------------------ score_sample by hand


def test_exact_match() -> None:
    # â = [F, FL], a = {F, FL}: Pred@1 = 1; Pred@n = (1 + 1)/2 = 1; APG = 1; MAA = (6 + 5)/2 = 5.5; ER = 0/2 = 0
    assert_scores(score_sample([F, FL], {F, FL}), scores(1, 1, 1, 5.5, 0))


def test_prediction_fully_in_gold_but_shorter() -> None:
    # â = [F], a = {F, FL, FR}: every predicted action is right, but MAA divides by |a| = 3: 6/3 = 2
    assert_scores(score_sample([F], {F, FL, FR}), scores(1, 1, 1, 2, 0))


def test_mixed_prediction() -> None:
    # â = [F, S, FL], a = {F, FL, FR}
    # Pred@1 = 1 (F ∈ a); Pred@n = (1 − 1 + 1)/3 = 1/3; APG = 0 (S ∉ a)
    # MAA = (6·1 + 5·0 + 4·1)/3 = 10/3 (|â| = 3 ≤ |a| = 3); ER = 1/3
    assert_scores(score_sample([F, S, FL], {F, FL, FR}), scores(1, 1 / 3, 0, 10 / 3, 1 / 3))


def test_wrong_top_action() -> None:
    # â = [S, F], a = {F, FR}: Pred@1 = 0; Pred@n = (−1 + 1)/2 = 0; APG = 0; MAA = (0 + 5)/2 = 2.5; ER = 1/2
    assert_scores(score_sample([S, F], {F, FR}), scores(0, 0, 0, 2.5, 0.5))


def test_all_wrong() -> None:
    # â = [S], a = {F}: Pred@1 = 0; Pred@n = (0 − 1)/1 = −1; APG = 0; MAA = 0/1 = 0; ER = 1/1 = 1
    assert_scores(score_sample([S], {F}), scores(0, -1, 0, 0, 1))


def test_maa_is_order_sensitive() -> None:
    # a = {F, FR}, |a| = 2. [F correct, TL wrong]: MAA = (6·1 + 5·0)/2 = 3
    #                      [TL wrong, F correct]: MAA = (6·0 + 5·1)/2 = 2.5
    # Pred@n = (1 − 1)/2 = 0 and ER = 1/2 for both: only MAA and Pred@1 see the order.
    first = score_sample([F, TL], {F, FR})
    second = score_sample([TL, F], {F, FR})
    assert_scores(first, scores(1, 0, 0, 3, 0.5))
    assert_scores(second, scores(0, 0, 0, 2.5, 0.5))


def test_maa_is_zero_when_more_predicted_than_gold() -> None:
    # â = [F, FL, S], a = {F, FL}: |â| = 3 > |a| = 2, so MAA = 0 although (6 + 5)/2 = 5.5 would be earned.
    # Pred@1 = 1; Pred@n = (1 + 1 − 1)/3 = 1/3; APG = 0; ER = 1/3
    assert_scores(score_sample([F, FL, S], {F, FL}), scores(1, 1 / 3, 0, 0, 1 / 3))


def test_maa_with_equal_lengths_is_not_zeroed() -> None:
    # â = [F, S], a = {F, FL}: |â| = |a| = 2 is allowed; MAA = (6 + 0)/2 = 3
    assert score_sample([F, S], {F, FL}).maa == pytest.approx(3)


def test_all_six_actions() -> None:
    # â = all six in id order, a = all six: MAA = (6+5+4+3+2+1)/6 = 21/6 = 3.5, the rest perfect
    assert_scores(score_sample(ACTIONS, set(ACTIONS)), scores(1, 1, 1, 3.5, 0))


def test_single_correct_action_reaches_the_maa_maximum() -> None:
    # â = [TR], a = {TR}: MAA = 6/1 = 6, the largest value MAA can take
    assert score_sample([TR], {TR}).maa == 6


def test_empty_prediction() -> None:
    # SPEC: Pred@1 0, Pred@n −1, APG 0 (an empty list is not "all in gold"), MAA 0, ER 1
    assert_scores(score_sample([], {F}), scores(0, -1, 0, 0, 1))


def test_duplicates_are_dropped_keeping_the_first() -> None:
    # â = [F, F, S] → [F, S]; a = {F, S}
    # Pred@n = (1 + 1)/2 = 1; MAA = (6 + 5)/2 = 5.5. Without dropping, |â| = 3 > 2 would zero MAA and the
    # repeated F would be weighted twice.
    assert_scores(score_sample([F, F, S], {F, S}), scores(1, 1, 1, 5.5, 0))
    # [S, F, S] → [S, F]: the first S keeps rank 1; a = {F}: Pred@1 = 0; Pred@n = (−1 + 1)/2 = 0;
    # MAA = 0 because |â| = 2 > |a| = 1; ER = 1/2
    assert_scores(score_sample([S, F, S], {F}), scores(0, 0, 0, 0, 0.5))


def test_more_than_six_predicted_entries() -> None:
    # 8 entries, 6 distinct: [F, FL, FR, TL, TR, S, F, S] → the six actions once each; a = all six
    # MAA = 21/6 = 3.5 — the two extra entries earn no weight (there is no w₇) and do not break |â| ≤ |a|
    predicted = [F, FL, FR, TL, TR, S, F, S]
    assert_scores(score_sample(predicted, set(ACTIONS)), scores(1, 1, 1, 3.5, 0))
    # same 8 entries against a = {F, FL}: |â| = 6 > 2 → MAA 0; Pred@n = (2 − 4)/6 = −1/3; ER = 4/6
    assert_scores(score_sample(predicted, {F, FL}), scores(1, -1 / 3, 0, 0, 4 / 6))


def test_gold_order_and_duplicates_do_not_matter() -> None:
    # the gold is a set: [FL, F, F] is {F, FL}
    assert score_sample([F, FL], [FL, F, F]) == score_sample([F, FL], {F, FL})


def test_action_names_are_accepted() -> None:
    assert score_sample(["Move forward", "Stop"], ["Stop"]) == score_sample([F, S], {S})


def test_empty_gold_is_rejected() -> None:
    with pytest.raises(ValueError, match="gold"):
        score_sample([F], set())


# ------------------------------------------------------------------------------------------- properties

actions = st.sampled_from(ACTIONS)
gold_sets = st.frozensets(actions, min_size=1)
predictions = st.lists(actions, max_size=10)


@given(predictions, gold_sets)
def test_pred_at_n_is_one_minus_twice_er(predicted: list[Action], gold: frozenset[Action]) -> None:
    s = score_sample(predicted, gold)
    assert s.pred_at_n == pytest.approx(1 - 2 * s.er)


@given(predictions, gold_sets)
def test_ranges(predicted: list[Action], gold: frozenset[Action]) -> None:
    s = score_sample(predicted, gold)
    assert -1 <= s.pred_at_n <= 1
    assert 0 <= s.er <= 1
    assert s.pred_at_1 in (0, 1)
    assert s.apg in (0, 1)
    # MAA counts at most |a| weights (|â| > |a| gives 0), so MAA ≤ (6 + … + (7 − |a|))/|a| = (13 − |a|)/2 ≤ 6
    assert 0 <= s.maa <= (13 - len(gold)) / 2 + 1e-12


@given(predictions, gold_sets)
def test_apg_one_means_no_errors(predicted: list[Action], gold: frozenset[Action]) -> None:
    s = score_sample(predicted, gold)
    if s.apg == 1:
        assert s.er == 0
        assert s.pred_at_1 == 1
    if predicted and s.er == 0:
        assert s.apg == 1


@given(st.permutations(ACTIONS), st.integers(min_value=1, max_value=6))
def test_gold_against_itself(order: list[Action], size: int) -> None:
    gold = order[:size]
    s = score_sample(gold, set(gold))
    assert (s.pred_at_1, s.apg, s.er, s.pred_at_n) == (1, 1, 0, 1)
    assert s.maa == pytest.approx((13 - size) / 2)  # the MAA bound is reached exactly by the gold itself


@given(predictions, gold_sets)
def test_repeating_the_prediction_changes_nothing(predicted: list[Action], gold: frozenset[Action]) -> None:
    assert score_sample(predicted + predicted, gold) == score_sample(predicted, gold)


# -------------------------------------------------------------------------------------- parse_prediction


def test_parse_raw_model_text() -> None:
    parsed = parse_prediction({"id": "x", "prediction": "1.Move forward 2.Move forward-left 3.Stop"})
    assert parsed.actions == (F, FL, S)
    assert parsed.issues == ()
    assert not parsed.unparsed


def test_parse_action_list() -> None:
    parsed = parse_prediction({"id": "x", "actions": ["Turn right", "Stop", "Turn right"]})
    assert parsed.actions == (TR, S)
    assert any("duplicate" in issue for issue in parsed.issues)


def test_unknown_phrases_are_reported_and_not_scored() -> None:
    parsed = parse_prediction({"id": "x", "prediction": "1. forward left, 2. jump, 3) stop"})
    assert parsed.actions == (FL, S)
    assert any("jump" in issue for issue in parsed.issues)
    assert not parsed.unparsed


@pytest.mark.parametrize("text", ["I cannot decide from this image.", "", None])
def test_nothing_recognised_is_unparsed(text: str | None) -> None:
    parsed = parse_prediction({"id": "x", "prediction": text})
    assert parsed.actions == ()
    assert parsed.unparsed
    assert parsed.issues


def test_raw_text_wins_over_actions() -> None:
    parsed = parse_prediction({"id": "x", "prediction": "1.Stop", "actions": ["Move forward"]})
    assert parsed.actions == (S,)


@pytest.mark.parametrize(
    "record",
    [{"id": "x"}, {"id": "x", "prediction": 3}, {"id": "x", "actions": "Stop"}, {"id": "x", "actions": [1]}],
)
def test_malformed_prediction_records(record: dict[str, object]) -> None:
    with pytest.raises(InvalidPredictionRecord):
        parse_prediction(record)


# ---------------------------------------------------------------------------------------------- evaluate


def gold_of(*samples: GoldSample) -> dict[str, GoldSample]:
    return {s.id: s for s in samples}


GOLD = gold_of(
    GoldSample("g1", (F, FL), "easy"),
    GoldSample("g2", (FR,), "medium"),
    GoldSample("g3", (F, TR, S), "difficult"),
    GoldSample("g4", (TL,), "medium"),
)
PREDICTIONS = [
    {"id": "g1", "prediction": "1.Move forward 2.Move forward-left"},  # (1, 1, 1, 5.5, 0)
    {"id": "g2", "prediction": "1.Stop"},  # (0, −1, 0, 0, 1)
    # g3 has no prediction: missing, scored as empty (0, −1, 0, 0, 1)
    {"id": "g4", "prediction": "no idea"},  # unparsed, scored as empty (0, −1, 0, 0, 1)
]


def test_evaluate_overall_means() -> None:
    overall = evaluate(PREDICTIONS, GOLD).to_json()["overall"]
    # means over n = 4: Pred@1 = 1/4; Pred@n = (1 − 1 − 1 − 1)/4 = −0.5; APG = 1/4; MAA = 5.5/4; ER = 3/4
    assert overall == pytest.approx(
        {
            "n": 4,
            "pred@1": 0.25,
            "pred@n": -0.5,
            "apg": 0.25,
            "maa": 1.375,
            "er": 0.75,
            "unparsed": 1,
            "missing": 1,
        }
    )


def test_evaluate_by_difficulty() -> None:
    report = evaluate(PREDICTIONS, GOLD, by="difficulty").to_json()
    groups = report["by_difficulty"]
    assert list(groups) == ["easy", "medium", "difficult"]
    assert groups["easy"] == {
        "n": 1, "pred@1": 1.0, "pred@n": 1.0, "apg": 1.0, "maa": 5.5, "er": 0.0, "unparsed": 0, "missing": 0,
    }  # fmt: skip
    # medium: g2 wrong and g4 unparsed, both (0, −1, 0, 0, 1)
    assert groups["medium"] == {
        "n": 2, "pred@1": 0.0, "pred@n": -1.0, "apg": 0.0, "maa": 0.0, "er": 1.0, "unparsed": 1, "missing": 0,
    }  # fmt: skip
    assert groups["difficult"]["n"] == 1
    assert groups["difficult"]["missing"] == 1
    assert groups["difficult"]["er"] == 1.0


def test_by_difficulty_only_when_asked() -> None:
    assert "by_difficulty" not in evaluate(PREDICTIONS, GOLD).to_json()


def test_absent_levels_have_null_metrics_never_nan() -> None:
    gold = gold_of(GoldSample("e1", (F,), "easy"))
    report = evaluate([{"id": "e1", "actions": ["Move forward"]}], gold, by="difficulty").to_json()
    for level in ("medium", "difficult"):
        group = report["by_difficulty"][level]
        assert group["n"] == 0
        assert all(group[key] is None for key in ("pred@1", "pred@n", "apg", "maa", "er"))
    json.dumps(report, allow_nan=False)


def test_empty_gold_gives_null_metrics() -> None:
    report = evaluate([], {}).to_json()
    assert report["overall"]["n"] == 0
    assert report["overall"]["pred@1"] is None
    json.dumps(report, allow_nan=False)


def test_unknown_prediction_id_is_an_error() -> None:
    with pytest.raises(UnknownPredictionId, match="'nope'") as info:
        evaluate([*PREDICTIONS, {"id": "nope", "prediction": "1.Stop"}], GOLD)
    assert isinstance(info.value, ValueError)
    assert "\n" not in str(info.value)


def test_duplicate_prediction_id_is_an_error() -> None:
    with pytest.raises(DuplicatePredictionId, match="'g1'"):
        evaluate([*PREDICTIONS, {"id": "g1", "prediction": "1.Stop"}], GOLD)


def test_all_missing() -> None:
    overall = evaluate([], GOLD).to_json()["overall"]
    assert overall["missing"] == 4
    assert overall["unparsed"] == 0
    assert (overall["pred@1"], overall["pred@n"], overall["er"]) == (0, -1, 1)


def test_grouping_by_difficulty_needs_tags() -> None:
    gold = gold_of(GoldSample("u", (F,)))
    with pytest.raises(EvaluationError, match="difficulty"):
        evaluate([], gold, by="difficulty")


def test_unknown_grouping() -> None:
    with pytest.raises(ValueError, match="grouping"):
        evaluate([], GOLD, by="environment")


def test_gold_sample_validation() -> None:
    with pytest.raises(EvaluationError, match="no actions"):
        GoldSample("g", ())
    with pytest.raises(EvaluationError, match="difficulty"):
        GoldSample("g", (F,), "hard")
    with pytest.raises(EvaluationError, match="differs"):
        evaluate([], {"a": GoldSample("b", (F,))})


def test_samples_keep_per_item_outcomes() -> None:
    report = evaluate(PREDICTIONS, GOLD)
    by_id = {s.id: s for s in report.samples}
    assert by_id["g3"].missing and not by_id["g3"].unparsed
    assert by_id["g4"].unparsed and not by_id["g4"].missing
    assert by_id["g1"].scores.maa == 5.5


sample_lists = st.lists(st.tuples(gold_sets, predictions, st.sampled_from(["easy", "medium", "difficult"])))


@given(sample_lists)
def test_gold_evaluated_against_itself(samples: list[tuple[frozenset[Action], list[Action], str]]) -> None:
    gold = {
        f"s{i}": GoldSample(f"s{i}", tuple(a for a in ACTIONS if a in g), level)
        for i, (g, _, level) in enumerate(samples)
    }
    records = [{"id": s.id, "prediction": format_ranking(s.actions)} for s in gold.values()]
    report = evaluate(records, gold, by="difficulty").to_json()
    json.dumps(report, allow_nan=False)
    if samples:
        o = report["overall"]
        assert (o["pred@1"], o["apg"], o["er"], o["pred@n"]) == (1, 1, 0, 1)
        assert (o["unparsed"], o["missing"]) == (0, 0)


@given(sample_lists)
def test_report_is_valid_json_and_means_are_means(
    samples: list[tuple[frozenset[Action], list[Action], str]],
) -> None:
    gold = {f"s{i}": GoldSample(f"s{i}", tuple(g), level) for i, (g, _, level) in enumerate(samples)}
    records = [{"id": f"s{i}", "actions": [a.value for a in p]} for i, (_, p, _) in enumerate(samples) if i % 3]
    report = evaluate(records, gold, by="difficulty")
    data = report.to_json()
    json.dumps(data, allow_nan=False)
    assert data["overall"]["n"] == len(samples)
    assert sum(group["n"] for group in data["by_difficulty"].values()) == len(samples)
    if samples:
        expected_er = math.fsum(score_sample(p if i % 3 else [], g).er for i, (g, p, _) in enumerate(samples))
        assert data["overall"]["er"] == pytest.approx(expected_er / len(samples))
        assert data["overall"]["pred@n"] == pytest.approx(1 - 2 * data["overall"]["er"])


# ------------------------------------------------------------------------------------------------- table


def test_table_layout() -> None:
    table = evaluate(PREDICTIONS, GOLD, by="difficulty").to_table()
    lines = table.splitlines()
    for header in ("Pred@1 ↑", "Pred@n ↑", "APG ↑", "MAA ↑", "ER ↓"):
        assert header in lines[0]
    assert lines[0].index("Pred@1") < lines[0].index("Pred@n") < lines[0].index("APG") < lines[0].index("MAA")
    overall = next(line for line in lines if line.startswith("Overall"))
    assert overall.split()[1:6] == ["0.250", "-0.500", "0.250", "1.375", "0.750"]
    assert any(line.startswith("Easy") and "5.500" in line for line in lines)
    assert any(line.startswith("Medium") for line in lines)
    assert any(line.startswith("Difficult") for line in lines)
    assert lines[-1] == "n = 4, unparsed = 1, missing = 1"


def test_table_shows_empty_groups_without_numbers() -> None:
    gold = gold_of(GoldSample("e1", (F,), "easy"))
    table = evaluate([], gold, by="difficulty").to_table()
    medium = next(line for line in table.splitlines() if line.startswith("Medium"))
    assert medium.split()[1:] == ["-", "-", "-", "-", "-", "0"]
    assert "nan" not in table.lower()


# ---------------------------------------------------------------------------------------- predictions file


def test_load_predictions(tmp_path) -> None:
    path = tmp_path / "p.jsonl"
    path.write_text(
        '{"id": "g1", "prediction": "1.Move forward"}\n\n{"id": "g2", "actions": ["Stop"]}\n', encoding="utf-8"
    )
    records = load_predictions_jsonl(path)
    assert [r["id"] for r in records] == ["g1", "g2"]


def test_load_predictions_crlf_separators_inside_strings_and_integer_ids(tmp_path) -> None:
    # a raw U+2028 is legal inside a JSON string and must not split the record; Windows line ends are fine
    path = tmp_path / "p.jsonl"
    path.write_bytes(
        '{"id": 7, "prediction": "1.Stop\u2028 2.Turn left"}\r\n{"id": "g2", "actions": []}\r\n'.encode()
    )
    records = load_predictions_jsonl(path)
    assert len(records) == 2
    gold = gold_of(GoldSample("7", (S, TL)), GoldSample("g2", (F,)))
    report = evaluate(records, gold)
    assert [s.scores.apg for s in report.samples] == [1.0, 0.0]
    assert report.overall.unparsed == 1


@pytest.mark.parametrize(
    ("lines", "line_number", "words"),
    [
        (['{"id": "a", "prediction": "Stop"}', "{not json"], 2, "invalid JSON"),
        (['{"prediction": "Stop"}'], 1, "id"),
        (['{"id": "a", "prediction": "Stop"}', "", '{"id": "b"}'], 3, '"prediction"'),
        (['["a", "Stop"]'], 1, "JSON object"),
        (['{"id": "a", "actions": ["Stop"]}', '{"id": "a", "actions": ["Stop"]}'], 2, "first on line 1"),
    ],
)
def test_load_predictions_errors_name_the_line(tmp_path, lines: list[str], line_number: int, words: str) -> None:
    path = tmp_path / "p.jsonl"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(EvaluationError) as info:
        load_predictions_jsonl(path)
    message = str(info.value)
    assert f"line {line_number}:" in message or f"line {line_number} " in message
    assert words in message
    assert "\n" not in message


def test_load_predictions_missing_file(tmp_path) -> None:
    with pytest.raises(EvaluationError, match="cannot read"):
        load_predictions_jsonl(tmp_path / "absent.jsonl")
