"""The app's handlers called directly, as Gradio calls them: the user comes only from the request.

Covers roles (fail closed), blindness between two annotators, drafts, submissions, going back, skipping, the
override, escaping of file-derived text, and the login throttle.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gradio as gr
import pytest

from app.activity import ActiveTime
from app.annotate import parse_item_key
from app.auth import LoginGate, LoginThrottle
from app.demo import prepare_demo
from app.server import MactionApp, create_app
from curation import assignment
from curation.ingest import ingest
from curation.project import Project
from curation.status import project_status
from curation.storage import items as item_rows
from curation.synth import synthesize
from curation.users import add_user, authenticate, get_user, remove_user
from schemas import ACTIONS
from schemas.annotation import Role
from tests.builders import PASSWORD, fake_item, submission

ALL_COMFORTABLE_BUT_STOP = ["comfortable"] * 5 + ["excluded"]


@pytest.fixture(scope="module")
def scenes(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("scenes") / "synth"
    synthesize(out, 4, seed=3)
    return out


@pytest.fixture
def project(tmp_path: Path, scenes: Path):
    p = Project.init(tmp_path / "proj")
    ingest(p, [scenes / "images"], metadata=scenes / "metadata.csv")
    add_user(p, "annotator1", ["annotator"], PASSWORD)
    add_user(p, "annotator2", ["annotator"], PASSWORD)
    add_user(p, "maintainer", ["maintainer"], PASSWORD)
    add_user(p, "adjudicator", ["adjudicator"], PASSWORD)
    yield p
    p.close()


@pytest.fixture
def app(project: Project) -> MactionApp:
    return create_app(project)


def request(name: str | None) -> gr.Request:
    return gr.Request(username=name)


def field(app: MactionApp, name: str) -> Any:
    return app.view.fields[name]


def form_values(app: MactionApp, outputs: dict[Any, Any]) -> list[Any]:
    return [outputs[c] for c in app.view.inputs]


def filled(app: MactionApp, outputs: dict[Any, Any], **changes: Any) -> list[Any]:
    """The form as the handler showed it, with ``changes`` (by field name) typed in."""
    values = dict(zip(_names(app), form_values(app, outputs), strict=True))
    values.update(changes)
    return [values[n] for n in _names(app)]


def _names(app: MactionApp) -> list[str]:
    by_component = {id(c): n for n, c in app.view.fields.items()}
    return [by_component[id(c)] for c in app.view.inputs]


def judged(values: list[str]) -> dict[str, str]:
    return {f"judgement_{i}": v for i, v in enumerate(values)}


def strings_in(value: Any) -> str:
    """Everything a handler returned, flattened to one string (for "never shows X" checks)."""
    values = list(value.values()) if isinstance(value, dict) else value
    return json.dumps(values, default=str)


def visible(update: Any) -> bool:
    return bool(update.get("visible")) if isinstance(update, dict) else bool(update)


def current_item(app: MactionApp, outputs: dict[Any, Any]) -> str:
    item_id, _revision = parse_item_key(outputs[app.view.item_key])
    assert item_id is not None
    return item_id


def submit_item(app: MactionApp, name: str, text: str) -> tuple[str, dict[Any, Any]]:
    shown = app.annotate.load(request(name))
    item_id = current_item(app, shown)
    values = filled(
        app,
        shown,
        scene_description=f"{text} scene",
        motion_prediction=f"{text} motion",
        comment=f"{text} comment",
        **judged(ALL_COMFORTABLE_BUT_STOP),
    )
    return item_id, app.annotate.submit(request(name), shown[app.view.item_key], *values)


# ------------------------------------------------------------------------------------------------ roles


def test_annotator_sees_only_the_annotate_view(app: MactionApp) -> None:
    out = app.on_load(request("annotator1"))
    assert visible(out[app.tabs["annotate"]]) and out[app.tab_bar]["selected"] == "annotate"
    assert not visible(out[app.tabs["adjudicate"]]) and not visible(out[app.tabs["dashboard"]])
    assert not visible(out[app.no_access])
    assert "annotator1" in out[app.badge]
    assert current_item(app, out)


@pytest.mark.parametrize("name", ["maintainer", "adjudicator"])
def test_other_roles_get_their_own_tab_and_no_annotate_item(app: MactionApp, project: Project, name: str) -> None:
    out = app.on_load(request(name))
    mine = "dashboard" if name == "maintainer" else "adjudicate"
    assert not visible(out[app.tabs["annotate"]])
    assert visible(out[app.tabs[mine]]) and out[app.tab_bar]["selected"] == mine
    assert not out.get(app.view.item_key)
    denied = app.annotate.load(request(name))
    assert not visible(denied[app.view.work_area]) and "annotator role" in denied[app.view.done_panel]["value"]


@pytest.mark.parametrize("name", [None, "", "nobody", "annotator1 "])
def test_unknown_or_missing_user_gets_nothing(app: MactionApp, project: Project, name: str | None) -> None:
    out = app.on_load(request(name))
    assert all(not visible(out[tab]) for tab in app.tabs.values())
    assert visible(out[app.no_access])
    assert not out.get(app.view.item_key) and app.view.image not in out
    with project.db.read() as conn:
        session = f"{item_rows.list_items(conn)[0].id}:0"
    saved = app.annotate.autosave(request(name), session, *[None] * len(app.view.inputs))
    assert "Not saved" in saved[app.view.save_state]
    assert "Not" in app.annotate.submit(request(name), session, *[None] * len(app.view.inputs))[app.view.message]


def test_a_removed_user_loses_access_at_once(app: MactionApp, project: Project) -> None:
    first = app.annotate.load(request("annotator1"))
    remove_user(project, "annotator1")
    values = filled(app, first, scene_description="typed after removal")
    saved = app.annotate.autosave(request("annotator1"), first[app.view.item_key], *values)
    assert "Not saved" in saved[app.view.save_state]
    assert app.annotate.load(request("annotator1"))[app.view.work_area] == gr.update(visible=False)


def test_maintainer_cannot_write_into_an_annotators_item(app: MactionApp) -> None:
    shown = app.annotate.load(request("annotator1"))
    values = filled(app, shown, scene_description="x", motion_prediction="y", **judged(ALL_COMFORTABLE_BUT_STOP))
    out = app.annotate.submit(request("maintainer"), shown[app.view.item_key], *values)
    assert "Not saved" in out[app.view.message]
    assert assignment.my_annotation(app.project, "annotator1", current_item(app, shown)) is None


# ------------------------------------------------------------------------------------------------ the form


def test_first_item_is_prefilled_from_metadata_with_a_display_copy(app: MactionApp, project: Project) -> None:
    out = app.annotate.load(request("annotator1"))
    item_id = current_item(app, out)
    with project.db.read() as conn:
        item = item_rows.get_item(conn, item_id)
    assert item is not None
    assert out[field(app, "environment")] == item.prefill().environment.value
    assert out[field(app, "route_options")] == item.prefill().route_options
    assert out[field(app, "scene_description")] == ""
    assert all(out[field(app, f"judgement_{a.id}")] is None for a in ACTIONS)
    image = Path(out[app.view.image])
    assert image.parent == project.display_dir and image.is_file() and image.suffix == ".jpg"
    assert "0</b> done" in out[app.view.progress]
    assert item.file_name in out[app.view.item]


def test_autosave_keeps_a_draft_that_a_reload_restores(app: MactionApp) -> None:
    shown = app.annotate.load(request("annotator1"))
    values = filled(
        app, shown, scene_description="half-typed UNIQUE-DRAFT", **judged(["comfortable"] + [None] * 5)
    )
    saved = app.annotate.autosave(request("annotator1"), shown[app.view.item_key], *values)
    assert "Draft saved" in saved[app.view.save_state]
    assert "judge Move forward-left" in saved[app.view.ranking]
    again = app.annotate.load(request("annotator1"))
    assert current_item(app, again) == current_item(app, shown)
    assert again[field(app, "scene_description")] == "half-typed UNIQUE-DRAFT"
    assert again[field(app, "judgement_0")] == "comfortable"
    assert "Draft restored" in again[app.view.save_state]


def test_the_ranking_is_derived_live_with_the_tie_break(app: MactionApp) -> None:
    shown = app.annotate.load(request("annotator1"))
    session = shown[app.view.item_key]
    values = filled(
        app, shown, **judged(["uncomfortable", "comfortable", "comfortable", "excluded", "excluded", "excluded"])
    )
    right_first = app.annotate.autosave(request("annotator1"), session, *values)[app.view.ranking]
    assert (
        right_first.index("Move forward-right")
        < right_first.index("Move forward-left")
        < right_first.index("Move forward<")
    )
    values = filled(
        app,
        shown,
        forward_first="left",
        **judged(["uncomfortable", "comfortable", "comfortable"] + ["excluded"] * 3),
    )
    left_first = app.annotate.autosave(request("annotator1"), session, *values)[app.view.ranking]
    assert left_first.index("Move forward-left") < left_first.index("Move forward-right")


def test_submit_stores_the_derived_ranking_and_shows_the_next_item(app: MactionApp) -> None:
    item_id, out = submit_item(app, "annotator1", "first")
    stored = assignment.my_annotation(app.project, "annotator1", item_id)
    assert stored is not None and stored.status.value == "submitted"
    assert stored.ranking is not None and stored.ranking.format() == (
        "1.Move forward 2.Move forward-right 3.Move forward-left 4.Turn right 5.Turn left"
    )
    assert stored.comment == "first comment"
    assert "Saved" in out[app.view.message]
    assert current_item(app, out) != item_id
    assert out[field(app, "scene_description")] == ""
    assert "1</b> done" in out[app.view.progress]


def test_an_incomplete_submission_is_refused_and_the_form_kept(app: MactionApp) -> None:
    shown = app.annotate.load(request("annotator1"))
    values = filled(
        app,
        shown,
        scene_description="kept text",
        motion_prediction="m",
        **judged(["comfortable"] * 4 + [None, None]),
    )
    out = app.annotate.submit(request("annotator1"), shown[app.view.item_key], *values)
    assert "Not submitted" in out[app.view.message] and "Turn right" in out[app.view.message]
    assert set(out) == {app.view.message}  # nothing else on the page changes: the typed form stays
    assert assignment.my_annotation(app.project, "annotator1", current_item(app, shown)) is None


def test_a_library_refusal_is_one_line_and_keeps_the_form(app: MactionApp, project: Project) -> None:
    shown = app.annotate.load(request("annotator1"))
    item_id = current_item(app, shown)
    values = filled(
        app, shown, scene_description="typed by one", motion_prediction="m", **judged(ALL_COMFORTABLE_BUT_STOP)
    )
    app.annotate.autosave(request("annotator1"), shown[app.view.item_key], *values)
    add_user(project, "annotator3", ["annotator"], PASSWORD)
    for other in ("annotator2", "annotator3"):  # the item fills up while annotator1 is still typing
        assignment.submit(project, other, item_id, submission(other))
    out = app.annotate.submit(request("annotator1"), shown[app.view.item_key], *values)
    assert set(out) == {app.view.message}
    assert "Not submitted" in out[app.view.message] and "already has 2" in out[app.view.message]
    assert "\n" not in out[app.view.message]


def test_an_override_needs_a_reason_and_is_recorded(app: MactionApp) -> None:
    shown = app.annotate.load(request("annotator1"))
    session = shown[app.view.item_key]
    base = {"scene_description": "s", "motion_prediction": "m", **judged(ALL_COMFORTABLE_BUT_STOP)}
    ranked = "1.Turn left 2.Move forward 3.Move forward-left 4.Move forward-right 5.Turn right"
    values = filled(app, shown, override=True, override_ranking=ranked, **base)
    preview = app.annotate.autosave(request("annotator1"), session, *values)[app.view.ranking]
    assert "Deviates from the protocol" in preview and "Ranking (override)" in preview
    refused = app.annotate.submit(request("annotator1"), session, *values)
    assert "override reason" in refused[app.view.message]
    values = filled(
        app, shown, override=True, override_ranking=ranked, override_reason="left is the quiet side", **base
    )
    app.annotate.submit(request("annotator1"), session, *values)
    stored = assignment.my_annotation(app.project, "annotator1", current_item(app, shown))
    assert stored is not None and stored.ranking is not None
    assert (
        stored.ranking.format()
        == "1.Turn left 2.Move forward 3.Move forward-left 4.Move forward-right 5.Turn right"
    )
    assert stored.override_reason == "left is the quiet side"


def test_back_reopens_my_previous_item_and_a_resubmission_keeps_history(app: MactionApp) -> None:
    item_id, after = submit_item(app, "annotator1", "original")
    back = app.annotate.back(request("annotator1"), after[app.view.item_key])
    assert current_item(app, back) == item_id
    assert back[field(app, "scene_description")] == "original scene"
    assert "editing revision 1" in back[app.view.item]
    assert visible(back[app.view.resume_button])
    values = filled(app, back, scene_description="edited scene")
    app.annotate.submit(request("annotator1"), back[app.view.item_key], *values)
    revisions = assignment.revisions_of(app.project, "annotator1", item_id)
    assert [r.scene_description for r in revisions] == ["original scene", "edited scene"]
    resumed = app.annotate.resume(request("annotator1"), back[app.view.item_key])
    assert current_item(app, resumed) == current_item(app, after)


def test_skip_needs_a_reason(app: MactionApp) -> None:
    shown = app.annotate.load(request("annotator1"))
    refused = app.annotate.skip(request("annotator1"), shown[app.view.item_key], "  ")
    assert "reason" in refused[app.view.message]
    out = app.annotate.skip(request("annotator1"), shown[app.view.item_key], "image too dark")
    stored = assignment.my_annotation(app.project, "annotator1", current_item(app, shown))
    assert stored is not None and stored.status.value == "skipped" and stored.skip_reason == "image too dark"
    assert current_item(app, out) != current_item(app, shown)


def test_garbage_inputs_are_refused_without_a_traceback(app: MactionApp) -> None:
    shown = app.annotate.load(request("annotator1"))
    values = filled(app, shown, scene_description={"not": "text"})
    assert (
        "Not saved"
        in app.annotate.autosave(request("annotator1"), shown[app.view.item_key], *values)[app.view.save_state]
    )
    values = filled(app, shown, route_options=1.5, scene_description="s")
    assert (
        "whole number"
        in app.annotate.submit(request("annotator1"), shown[app.view.item_key], *values)[app.view.message]
    )
    short = app.annotate.autosave(request("annotator1"), shown[app.view.item_key], "only one value")
    assert "Not saved" in short[app.view.save_state]


def test_file_names_are_rendered_as_text(tmp_path: Path) -> None:
    hostile = fake_item(900).model_copy(update={"file_name": "<img src=x onerror=alert(1)>.jpg"})
    with Project.init(tmp_path / "hostile") as project:
        with project.db.write() as conn:
            item_rows.insert_items(conn, [hostile])
        add_user(project, "annotator1", ["annotator"], PASSWORD)
        app = create_app(project)
        out = app.annotate.load(request("annotator1"))
    assert "<img src=x" not in out[app.view.item]
    assert "&lt;img src=x onerror=alert(1)&gt;.jpg" in out[app.view.item]
    assert out[app.view.image] is None and "image unavailable" in out[app.view.notice]


# ------------------------------------------------------------------------------------------------ blindness


def test_the_second_annotator_never_sees_the_first_ones_work(app: MactionApp, project: Project) -> None:
    item_id, _ = submit_item(app, "annotator1", "SECRET-OF-A1")
    shown = app.annotate.load(request("annotator2"))
    assert current_item(app, shown) == item_id  # items with one annotation come first
    assert shown[field(app, "scene_description")] == "" and shown[field(app, "comment")] == ""
    assert all(shown[field(app, f"judgement_{a.id}")] is None for a in ACTIONS)
    assert "SECRET-OF-A1" not in strings_in(shown)
    back = app.annotate.back(request("annotator2"), shown[app.view.item_key])
    assert "SECRET-OF-A1" not in strings_in(back) and "No earlier item" in back[app.view.message]


def test_a_session_naming_someone_elses_item_changes_and_shows_nothing(app: MactionApp, project: Project) -> None:
    submit_item(app, "annotator1", "first")
    a1 = app.annotate.load(request("annotator1"))
    values = filled(app, a1, scene_description="DRAFT-OF-A1", **judged(["comfortable"] * 6))
    app.annotate.autosave(request("annotator1"), a1[app.view.item_key], *values)
    theirs = a1[app.view.item_key]
    their_item = current_item(app, a1)
    before = assignment.my_annotation(project, "annotator1", their_item)
    # annotator2 is given the first item (to finish its pair); a client claiming annotator1's draft item is
    # refused everywhere
    a2 = app.annotate.load(request("annotator2"))
    assert current_item(app, a2) != their_item
    forged = filled(
        app, a2, scene_description="WRITTEN-BY-A2", motion_prediction="m", **judged(ALL_COMFORTABLE_BUT_STOP)
    )
    outputs = [
        app.annotate.autosave(request("annotator2"), theirs, *forged),
        app.annotate.submit(request("annotator2"), theirs, *forged),
        app.annotate.skip(request("annotator2"), theirs, "forged skip"),
        app.annotate.back(request("annotator2"), theirs),
        app.annotate.resume(request("annotator2"), theirs),
        app.annotate.release(request("annotator2"), theirs),
    ]
    assert all("DRAFT-OF-A1" not in strings_in(out) for out in outputs)
    assert "Not saved" in outputs[0][app.view.save_state] and "Not saved" in outputs[1][app.view.message]
    assert "Not skipped" in outputs[2][app.view.message]
    assert assignment.my_annotation(project, "annotator2", their_item) is None
    assert assignment.my_annotation(project, "annotator1", their_item) == before
    restored = app.annotate.load(request("annotator1"))
    assert restored[field(app, "scene_description")] == "DRAFT-OF-A1"


# ------------------------------------------------------------------------------------------------ login


def test_login_throttle_pauses_a_name_even_for_the_right_password(project: Project) -> None:
    now = [1000.0]
    gate = LoginGate(project, LoginThrottle(max_failures=3, pause_seconds=60, clock=lambda: now[0]))
    assert gate.check("annotator1", PASSWORD)
    for _ in range(3):
        assert not gate.check("annotator1", "wrong")
    assert not gate.check("annotator1", PASSWORD)  # paused
    assert gate.check("annotator2", PASSWORD)  # per name
    now[0] += 61
    assert gate.check("annotator1", PASSWORD)


def test_the_throttle_remembers_a_bounded_number_of_names() -> None:
    throttle = LoginThrottle(max_failures=1, pause_seconds=60, capacity=3)
    for name in ["a", "b", "c", "d"]:
        throttle.record(name, success=False)
    assert throttle.paused("d") and throttle.paused("b")
    assert not throttle.paused("a")  # forgotten: the oldest name went first


def test_login_refuses_unknown_users_and_odd_input(project: Project) -> None:
    gate = LoginGate(project)
    assert not gate.check("nobody", PASSWORD)
    assert not gate.check("", "")
    assert not gate.check("annotator1", "x" * 5000)
    add_user(project, "imported", ["annotator"])  # no password: cannot log in
    assert not gate.check("imported", "")


def test_active_time_counts_edits_but_not_breaks() -> None:
    now = [0.0]
    clock = ActiveTime(idle=60, clock=lambda: now[0])
    clock.start("a", "item", already=5)
    now[0] = 10
    assert clock.touch("a", "item") == 15  # 5 restored + 10 s of work
    now[0] = 500  # a break: not counted
    assert clock.touch("a", "item") == 15
    now[0] = 530
    assert clock.finish("a", "item") == 45
    assert clock.touch("a", "item") == 0  # finished items start afresh


# ------------------------------------------------------------------------------------------------ demo


def test_the_demo_project_is_reused_with_fresh_passwords(tmp_path: Path) -> None:
    first = prepare_demo(tmp_path / "demo", n=3, seed=2)
    assert set(first) == {"annotator1", "annotator2", "adjudicator", "maintainer"}
    second = prepare_demo(tmp_path / "demo", n=3, seed=2)
    assert all(second[name] != first[name] for name in first)
    with Project.open(tmp_path / "demo") as project:
        assert project_status(project)["items"] == 3  # reused, not ingested again
        assert authenticate(project, "annotator1", second["annotator1"]) is not None
        assert authenticate(project, "annotator1", first["annotator1"]) is None
        assert get_user(project, "adjudicator").roles == {Role.ADJUDICATOR}
        app = create_app(project)
        shown = app.annotate.load(request("annotator1"))
        assert Path(shown[app.view.image]).is_file()
