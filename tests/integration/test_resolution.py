"""Consensus runs, human decisions, bulk adjudication, difficulty tags and splits on a real project."""

from __future__ import annotations

import json
from collections import Counter

import pytest

from curation import assignment
from curation.difficulty import override_difficulty, tag_all
from curation.errors import PermissionDenied, ValidationFailed
from curation.resolution import (
    adjudicate_from_file,
    adjudication_case,
    adjudication_queue,
    record_decision,
    resolved_records,
    run_consensus,
)
from curation.split import SplitError, count_test_items, make_split, parse_test_size
from curation.users import add_user
from schemas import Submission
from schemas.annotation import SceneAttributes
from tests.builders import project_with_items

# Pairs of (ranking A, ranking B) giving each tier.
AUTO = (["Move forward", "Move forward-left"], ["Move forward", "Move forward-left"])
REVIEW = (["Move forward", "Move forward-left", "Stop"], ["Move forward-left", "Move forward", "Stop"])
ADJUDICATE = (["Stop"], ["Move forward", "Turn left"])


def _annotate(project, item_id, ranking_a, ranking_b, attrs_a=None, attrs_b=None):
    for name, ranking, attrs in (("annotator1", ranking_a, attrs_a), ("annotator2", ranking_b, attrs_b)):
        submission = Submission(
            scene_description=f"{name} sees a walkway",
            motion_prediction=f"{name} predicts calm",
            ranking=ranking,
            attributes=attrs
            or SceneAttributes(route_options=1, influential_pedestrians=0, static_obstacles="none"),
        )
        assignment.submit(project, name, item_id, submission)


@pytest.fixture
def project(tmp_path):
    p = project_with_items(tmp_path / "proj", n_items=12, annotators=2)
    add_user(p, "judge", ["adjudicator"], "pw")
    with p.db.read() as conn:
        from curation.storage import items as item_rows

        ids = [i.id for i in item_rows.list_items(conn)]
    plan = [AUTO] * 6 + [REVIEW] * 3 + [ADJUDICATE] * 2  # the last item gets one annotation only
    for item_id, (a, b) in zip(ids, plan, strict=False):
        _annotate(p, item_id, a, b)
    assignment.submit(
        p, "annotator1", ids[-1], Submission(scene_description="x", motion_prediction="y", ranking=["Stop"])
    )
    p.ids = ids
    yield p
    p.close()


def test_consensus_tiers_and_spec_keys(project):
    result = run_consensus(project)
    assert (result["auto"], result["review"], result["adjudicate"], result["resolved"]) == (6, 3, 2, 6)
    assert set(result["items"][0]) >= {"item", "tier", "consensus", "reasons"}
    by_item = {entry["item"]: entry for entry in result["items"]}
    assert by_item[project.ids[0]]["consensus"] == ["Move forward", "Move forward-left"]
    assert by_item[project.ids[9]]["consensus"] == []  # no common action
    assert "no common action" in " ".join(by_item[project.ids[9]]["reasons"])
    assert project.ids[11] not in by_item  # one annotation: not ready
    assert run_consensus(project)["items"] == result["items"]  # re-running gives the same answer


def test_queue_order_and_case_view(project):
    run_consensus(project)
    queue = adjudication_queue(project, "judge")
    assert [c["tier"] for c in queue] == ["adjudicate"] * 2 + ["review"] * 3
    case = adjudication_case(project, "judge", queue[0]["item"])
    assert case["a"].annotator == "annotator1" and case["b"].annotator == "annotator2"
    with pytest.raises(PermissionDenied):
        adjudication_queue(project, "annotator1")
    with pytest.raises(PermissionDenied):
        adjudication_case(project, "annotator1", queue[0]["item"])


def test_human_decision_survives_rerun_and_needs_reason_and_role(project):
    run_consensus(project)
    item = project.ids[9]
    with pytest.raises(ValidationFailed, match="reason"):
        record_decision(project, item, {"ranking": ["Stop"]}, kind="edit", by="judge")
    with pytest.raises(PermissionDenied):
        record_decision(project, item, {"ranking": ["Stop"], "reason": "x"}, kind="edit", by="annotator1")
    record_decision(
        project, item, {"ranking": ["Stop"], "reason": "person blocks the path"}, kind="edit", by="judge"
    )
    run_consensus(project)
    run_consensus(project, accept_review=True, by="lead")
    records = {r.item.id: r for r in resolved_records(project)}
    assert records[item].ranking.names == ["Stop"]
    assert records[item].decided_by == "judge"
    assert records[item].scene_description == "annotator1 sees a walkway"  # texts from the suggestion
    review_items = project.ids[6:9]
    assert all(
        records[i].decision.value == "bulk_review" and records[i].decided_by == "lead" for i in review_items
    )
    assert len(records) == 10  # 6 auto + 3 review + 1 decided; one adjudicate item still open


def test_bulk_adjudication_from_file(project, tmp_path):
    run_consensus(project)
    lines = [
        {"id": project.ids[0], "ranking": ["Stop"], "reason": "r"},  # auto: skipped (already resolved)
        {"id": project.ids[9], "ranking": "1.Turn left 2.Stop", "reason": "offline", "route_options": 2},
        {"file_name": "scene_00010.jpg", "ranking": ["Move forward"], "reason": ""},  # no reason
        {"id": project.ids[11], "ranking": ["Stop"], "reason": "r"},  # one annotation only
        {"id": "nope", "ranking": ["Stop"], "reason": "r"},
    ]
    path = tmp_path / "decisions.jsonl"
    path.write_text("\n".join(json.dumps(line) for line in lines) + "\n")
    report = adjudicate_from_file(project, path, by="lead")
    assert report.decided == 1
    assert [n for n, _ in report.skipped] == [1, 4]
    assert [n for n, _ in report.errors] == [3, 5]
    records = {r.item.id: r for r in resolved_records(project)}
    assert records[project.ids[9]].ranking.names == ["Turn left", "Stop"]
    assert records[project.ids[9]].attributes.route_options == 2
    assert records[project.ids[0]].ranking.names == ["Move forward", "Move forward-left"]
    override = adjudicate_from_file(project, path, by="lead", override=True)
    assert override.decided == 2  # lines 1 and 2 now apply


def test_difficulty_rules_and_overrides(project):
    run_consensus(project, accept_review=True)
    first = tag_all(project)
    assert first["easy"] + first["medium"] + first["difficult"] == len(resolved_records(project))
    assert all(entry["factors"] == [] for entry in first["items"])  # one route, nobody, no obstacles
    override_difficulty(project, project.ids[0], "difficult", by="lead", reason="glare")
    again = tag_all(project)
    tags = {entry["item"]: entry["level"] for entry in again["items"]}
    assert tags[project.ids[0]] == "difficult"
    assert again["difficult"] == 1


def test_split_exact_stable_incremental_and_reshuffle(tmp_path):
    project = project_with_items(tmp_path / "big", n_items=40, annotators=2)
    with project.db.read() as conn:
        from curation.storage import items as item_rows

        ids = [i.id for i in item_rows.list_items(conn)]
    for item_id in ids[:30]:
        _annotate(project, item_id, *AUTO)
    run_consensus(project)
    assert make_split(project, test_size=0.1, seed=1) == {"train": 27, "test": 3}
    first = {r.item.id: r.split for r in resolved_records(project)}
    assert make_split(project, test_size=0.1, seed=99) == {"train": 27, "test": 3}  # stored: nothing moves
    assert {r.item.id: r.split for r in resolved_records(project)} == first
    for item_id in ids[30:]:
        _annotate(project, item_id, *AUTO)
    run_consensus(project)
    assert make_split(project, test_size=0.1, seed=1) == {"train": 36, "test": 4}
    after = {r.item.id: r.split for r in resolved_records(project)}
    assert all(after[i] == s for i, s in first.items())  # old items kept their split
    reshuffled = make_split(project, test_size=0.1, seed=7, reshuffle=True)
    assert reshuffled == {"train": 36, "test": 4}
    assert {r.item.id: r.split for r in resolved_records(project)} != after
    project.close()


def test_split_groups_and_strata(tmp_path):
    project = project_with_items(tmp_path / "g", n_items=40, annotators=2)
    with project.db.read() as conn:
        from curation.storage import items as item_rows

        items = item_rows.list_items(conn)
    for k, item in enumerate(items):
        attrs = SceneAttributes(route_options=1 + k % 2, influential_pedestrians=0, static_obstacles="none")
        _annotate(project, item.id, *AUTO, attrs_a=attrs, attrs_b=attrs)
    run_consensus(project)
    with pytest.raises(SplitError, match="maction difficulty"):
        make_split(project, stratify="difficulty")
    tag_all(project)
    counts = make_split(project, test_size=10, seed=3, stratify="difficulty")
    assert counts == {"train": 30, "test": 10}
    records = resolved_records(project)
    test_levels = Counter(r.difficulty.value for r in records if r.split.value == "test")
    assert test_levels == {"easy": 5, "medium": 5}
    grouped = make_split(project, test_size=10, seed=3, group_by="sequence_id", reshuffle=True)
    records = resolved_records(project)
    by_sequence: dict[str, set[str]] = {}
    for r in records:
        by_sequence.setdefault(r.item.sequence_id, set()).add(r.split.value)
    assert all(len(splits) == 1 for splits in by_sequence.values())  # no sequence crosses the split
    assert grouped["test"] == 10  # sequences of 5 frames: 2 whole sequences
    project.close()


def test_test_size_parsing_and_rounding():
    assert count_test_items(789, 0.1) == 79 and count_test_items(789, 79) == 79
    assert parse_test_size("79") == 79 and parse_test_size("0.1") == 0.1
    for bad in ("abc", "0", "1.5", "-3"):
        with pytest.raises(SplitError):
            parse_test_size(bad)


def test_a_decision_made_meanwhile_is_not_silently_overwritten(project):
    run_consensus(project)
    item = project.ids[9]
    first = record_decision(
        project, item, {"ranking": ["Stop"], "reason": "r1"}, kind="edit", by="judge", expected_decisions=0
    )
    assert first["decided_at"] is not None
    with pytest.raises(ValidationFailed, match="meanwhile"):
        record_decision(
            project,
            item,
            {"ranking": ["Turn left"], "reason": "r2"},
            kind="edit",
            by="judge",
            expected_decisions=0,
        )
    assert {r.item.id: r for r in resolved_records(project)}[item].ranking.names == ["Stop"]


def test_queue_entries_name_the_file(project):
    run_consensus(project)
    queue = adjudication_queue(project, "judge")
    assert all(entry["file_name"].startswith("scene_") for entry in queue)


def test_agreement_plots_draw_for_an_empty_project(tmp_path):
    from curation.agreement_report import plot_cooccurrence, plot_per_action, plot_set_sizes, project_agreement

    empty = project_with_items(tmp_path / "empty", n_items=2, annotators=1)
    report = project_agreement(empty, bootstrap=0)
    for plot in (plot_per_action, plot_cooccurrence, plot_set_sizes):
        assert plot(report).axes
    empty.close()
