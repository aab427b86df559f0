"""The Adjudicate and Dashboard handlers called directly, as Gradio calls them: the user comes only from the
request.

Covers the queue order, the four kinds of decision with their reason and decider, refusals that keep the form,
stale forms, escaping, roles (annotators, maintainers without the adjudicator role and unknown users get no
annotation text and record nothing), the dashboard's numbers and plots, and the Annotate view's read-only
ownership check.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import gradio as gr
import pytest
from matplotlib.figure import Figure

from app.adjudicate import CaseKey
from app.adjudicate_view import DECISION_FIELDS
from app.server import MactionApp, create_app
from curation import assignment
from curation.ingest import ingest
from curation.project import Project
from curation.resolution import adjudication_case, adjudication_queue, resolved_records, run_consensus
from curation.storage import items as item_rows
from curation.synth import synthesize
from curation.users import add_user
from schemas import Submission
from schemas.annotation import SceneAttributes
from tests.builders import PASSWORD

# (ranking of annotator1, ranking of annotator2) per item, in ingest order; the last item gets one annotation.
AUTO = (["Move forward", "Move forward-left"], ["Move forward", "Move forward-left"])
REVIEW = (["Move forward", "Move forward-left", "Stop"], ["Move forward-left", "Move forward", "Stop"])
ADJUDICATE = (["Stop"], ["Move forward", "Turn left"])
PLAN = [AUTO, REVIEW, ADJUDICATE, REVIEW, ADJUDICATE]
HOSTILE = "<img src=x onerror=alert(1)>"


def secret(name: str, index: int) -> str:
    return f"SECRET-{name}-{index}"


@pytest.fixture(scope="module")
def scenes(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("scenes") / "synth"
    synthesize(out, 6, seed=4)
    return out


@pytest.fixture(scope="module")
def template(tmp_path_factory: pytest.TempPathFactory, scenes: Path) -> Path:
    """A project with two annotations of five items (consensus run) and one of the sixth, built once."""
    root = tmp_path_factory.mktemp("template") / "proj"
    with Project.init(root) as p:
        ingest(p, [scenes / "images"], metadata=scenes / "metadata.csv")
        for name, roles in [
            ("annotator1", ["annotator"]),
            ("annotator2", ["annotator"]),
            ("adjudicator", ["adjudicator"]),
            ("judge2", ["adjudicator"]),
            ("maintainer", ["maintainer"]),
            ("lead", ["maintainer", "adjudicator"]),
        ]:
            add_user(p, name, roles, PASSWORD)
        ids = item_ids(p)
        for index, (item_id, rankings) in enumerate(zip(ids, PLAN, strict=False)):
            for name, ranking in zip(("annotator1", "annotator2"), rankings, strict=True):
                assignment.submit(p, name, item_id, annotation(name, index, ranking))
        assignment.submit(p, "annotator1", ids[5], annotation("annotator1", 5, ["Stop"]))
        run_consensus(p)
    return root


@pytest.fixture
def project(tmp_path: Path, template: Path):
    """A fresh copy of the template for each test (decisions change it)."""
    shutil.copytree(template, tmp_path / "proj")
    p = Project.open(tmp_path / "proj")
    p.ids = item_ids(p)  # type: ignore[attr-defined]
    yield p
    p.close()


def item_ids(project: Project) -> list[str]:
    with project.db.read() as conn:
        return [item.id for item in item_rows.list_items(conn)]


def annotation(name: str, index: int, ranking: list[str]) -> Submission:
    crowd = "sparse" if name == "annotator1" else "moderate"
    return Submission(
        scene_description=f"{secret(name, index)} scene\nsecond line",
        motion_prediction=f"{secret(name, index)} motion",
        ranking=ranking,
        comment=f"{secret(name, index)} comment {HOSTILE}",
        unsure=name == "annotator2",
        attributes=SceneAttributes(
            environment="outdoor", crowd_density=crowd, route_options=2, influential_pedestrians=1
        ),
        active_seconds=20.0 if name == "annotator1" else 40.0,
    )


@pytest.fixture
def app(project: Project) -> MactionApp:
    return create_app(project)


def request(name: str | None) -> gr.Request:
    return gr.Request(username=name)


def strings_in(value: Any) -> str:
    values = list(value.values()) if isinstance(value, dict) else value
    return json.dumps(values, default=str)


def visible(update: Any) -> bool:
    return bool(update.get("visible")) if isinstance(update, dict) else bool(update)


def shown_item(app: MactionApp, outputs: dict[Any, Any]) -> str:
    key = CaseKey.parse(outputs[app.adjudicate_view.item_key])
    assert key is not None
    return key.item_id


def form(app: MactionApp, outputs: dict[Any, Any], **changes: Any) -> list[Any]:
    """The decision form as a handler showed it, with ``changes`` typed in (by field name)."""
    values = {name: outputs[app.adjudicate_view.fields[name]] for name in DECISION_FIELDS} | changes
    return [values[name] for name in DECISION_FIELDS]


def decisions(project: Project, item_id: str) -> list[dict[str, Any]]:
    return list(adjudication_case(project, "adjudicator", item_id)["decisions"])


def no_decisions(project: Project) -> bool:
    return all(not decisions(project, item_id) for item_id in project.ids[:5])  # type: ignore[attr-defined]


# ------------------------------------------------------------------------------------------------ the queue


def test_the_adjudicator_sees_the_queue_adjudicate_first(app: MactionApp, project: Project) -> None:
    v = app.adjudicate_view
    ids = project.ids  # type: ignore[attr-defined]
    out = app.on_load(request("adjudicator"))
    assert out[app.tab_bar]["selected"] == "adjudicate" and visible(out[app.tabs["adjudicate"]])
    assert not visible(out[app.tabs["annotate"]]) and not visible(out[app.tabs["dashboard"]])
    assert shown_item(app, out) == ids[2]
    assert [value for _label, value in out[v.queue]["choices"]] == [ids[2], ids[4], ids[1], ids[3]]
    assert "<b>1</b> of <b>4</b> waiting" in out[v.position] and "2 adjudicate · 2 review" in out[v.position]
    assert "adjudicate" in out[v.item] and "scene_00003" in out[v.item]
    assert Path(out[v.image]).parent == project.display_dir
    # both annotations, side by side, with who made them
    assert "annotator1" in out[v.card_a] and secret("annotator1", 2) in out[v.card_a]
    assert "annotator2" in out[v.card_b] and secret("annotator2", 2) in out[v.card_b]
    assert "unsure" in out[v.card_b] and "unsure" not in out[v.card_a]
    assert "mx-diff" in out[v.card_a]  # crowd density differs
    assert "no common action" in out[v.suggestion]  # the tier's reasons
    # the suggestion pre-fills the form; with no common action there is nothing to accept
    assert out[v.fields["ranking"]] == ""
    assert out[v.fields["scene_description"]].startswith(secret("annotator1", 2))
    assert out[v.fields["crowd_density"]] == "moderate"  # the more complex value
    assert out[v.accept_suggestion_button]["interactive"] is False
    after = app.adjudicate.next(request("adjudicator"), out[v.item_key])
    assert shown_item(app, after) == ids[4] and "<b>2</b> of <b>4</b>" in after[v.position]
    review = app.adjudicate.next(request("adjudicator"), after[v.item_key])
    assert shown_item(app, review) == ids[1]
    assert review[v.fields["ranking"]] == "1.Move forward 2.Move forward-left 3.Stop"
    assert review[v.accept_suggestion_button]["interactive"] is True
    back = app.adjudicate.previous(request("adjudicator"), review[v.item_key])
    assert shown_item(app, back) == ids[4]
    first = app.adjudicate.previous(request("adjudicator"), out[v.item_key])
    assert set(first) == {v.message} and "first item" in first[v.message]
    jumped = app.adjudicate.jump(request("adjudicator"), ids[3])
    assert shown_item(app, jumped) == ids[3]


def test_texts_are_plain_text(app: MactionApp) -> None:
    out = app.adjudicate.load(request("adjudicator"))
    for card in (out[app.adjudicate_view.card_a], out[app.adjudicate_view.card_b]):
        assert HOSTILE not in card and "&lt;img src=x onerror=alert(1)&gt;" in card
        assert "scene\nsecond line" in card  # line breaks kept (shown with white-space: pre-wrap)


def test_the_live_preview_reads_ranked_text(app: MactionApp) -> None:
    out = app.adjudicate.load(request("adjudicator"))
    key = out[app.adjudicate_view.item_key]
    good = app.adjudicate.preview(request("adjudicator"), key, "turn left, stop")[app.adjudicate_view.preview]
    assert good.index("Turn left") < good.index("Stop") and "mx-error" not in good
    bad = app.adjudicate.preview(request("adjudicator"), key, "1) fly away 2) stop stop")
    assert "unknown phrase" in bad[app.adjudicate_view.preview] and "duplicate" in bad[app.adjudicate_view.preview]
    assert app.adjudicate.preview(request("annotator1"), key, "stop") == {app.adjudicate_view.preview: ""}


# ------------------------------------------------------------------------------------------------ decisions


@pytest.mark.parametrize(
    ("handler", "kind", "expected"),
    [
        ("accept_a", "accept_a", ["Move forward", "Move forward-left", "Stop"]),
        ("accept_b", "accept_b", ["Move forward-left", "Move forward", "Stop"]),
        ("accept_suggestion", "accept_suggestion", ["Move forward", "Move forward-left", "Stop"]),
    ],
)
def test_accepting_stores_the_chosen_labels_with_reason_and_decider(
    app: MactionApp, project: Project, handler: str, kind: str, expected: list[str]
) -> None:
    v = app.adjudicate_view
    ids = project.ids  # type: ignore[attr-defined]
    shown = app.adjudicate.jump(request("judge2"), ids[1])  # a review item
    # edits in the form do not change what "accept" stores; nothing typed can name the decider
    values = form(app, shown, ranking="1.Turn left", scene_description="typed", reason="decided_by: maintainer")
    out = getattr(app.adjudicate, handler)(request("judge2"), shown[v.item_key], *values)
    assert "Saved:" in out[v.message] and "scene_00002" in out[v.message]
    assert shown_item(app, out) == ids[3]  # the next waiting item
    assert "<b>3</b> of <b>3</b> waiting" in out[v.position]
    [decision] = decisions(project, ids[1])
    assert decision["kind"] == kind and decision["ranking"] == expected
    assert decision["reason"] == "decided_by: maintainer" and decision["decided_by"] == "judge2"
    source = {"accept_a": "annotator1", "accept_b": "annotator2", "accept_suggestion": "annotator1"}[kind]
    assert decision["scene_description"] == f"{secret(source, 1)} scene\nsecond line"
    record = {r.item.id: r for r in resolved_records(project)}[ids[1]]
    assert record.decided_by == "judge2" and record.ranking.names == expected


def test_an_edit_stores_the_form(app: MactionApp, project: Project) -> None:
    v = app.adjudicate_view
    ids = project.ids  # type: ignore[attr-defined]
    shown = app.adjudicate.load(request("adjudicator"))
    values = form(
        app,
        shown,
        ranking="turn left, stop",
        scene_description="A person blocks the walkway ahead.",
        static_obstacles="some",
        route_options=3,
        reason="both forward actions collide with the person",
    )
    out = app.adjudicate.save_edit(request("adjudicator"), shown[v.item_key], *values)
    assert "Saved: saved an edit for scene_00003" in out[v.message]
    assert shown_item(app, out) == ids[4]
    [decision] = decisions(project, ids[2])
    assert decision["kind"] == "edit" and decision["ranking"] == ["Turn left", "Stop"]
    assert decision["scene_description"] == "A person blocks the walkway ahead."
    assert decision["motion_prediction"].startswith(secret("annotator1", 2))  # kept from the suggestion
    assert decision["attributes"]["static_obstacles"] == "some" and decision["attributes"]["route_options"] == 3
    assert decision["decided_by"] == "adjudicator"
    run_consensus(project)  # re-running consensus never overwrites the decision
    assert decisions(project, ids[2]) == [decision]
    assert [entry["item"] for entry in adjudication_queue(project, "adjudicator")] == [ids[4], ids[1], ids[3]]


@pytest.mark.parametrize(
    ("handler", "changes", "message"),
    [
        ("save_edit", {"reason": "  "}, "needs a reason"),
        ("accept_a", {"reason": ""}, "needs a reason"),
        ("save_edit", {"ranking": "fly away", "reason": "r"}, "unknown phrase"),
        ("save_edit", {"route_options": 0, "reason": "r"}, "route_options"),
        ("save_edit", {"route_options": 1.5, "reason": "r"}, "whole number"),
        ("save_edit", {"scene_description": {"not": "text"}, "reason": "r"}, "not text"),
        ("accept_suggestion", {"reason": "r"}, "no action both annotators kept"),
    ],
)
def test_a_refused_decision_stores_nothing_and_keeps_the_form(
    app: MactionApp, project: Project, handler: str, changes: dict[str, Any], message: str
) -> None:
    shown = app.adjudicate.load(request("adjudicator"))  # an adjudicate item: its suggestion is empty
    values = form(app, shown, **({"ranking": "1.Stop"} | changes))
    out = getattr(app.adjudicate, handler)(request("adjudicator"), shown[app.adjudicate_view.item_key], *values)
    assert set(out) == {app.adjudicate_view.message}  # nothing else changes: what was typed stays
    assert "Not saved" in out[app.adjudicate_view.message] and message in out[app.adjudicate_view.message]
    assert no_decisions(project)


def test_a_form_shown_before_a_decision_is_refused(app: MactionApp, project: Project) -> None:
    v = app.adjudicate_view
    shown = app.adjudicate.load(request("adjudicator"))
    colleague = app.adjudicate.load(request("judge2"))
    assert colleague[v.item_key] == shown[v.item_key]
    app.adjudicate.save_edit(
        request("judge2"), colleague[v.item_key], *form(app, colleague, ranking="Stop", reason="x")
    )
    late = app.adjudicate.accept_a(request("adjudicator"), shown[v.item_key], *form(app, shown, reason="mine"))
    assert set(late) == {v.message} and "changed since it was shown" in late[v.message]
    [decision] = decisions(project, project.ids[2])  # type: ignore[attr-defined]
    assert decision["decided_by"] == "judge2"
    again = app.adjudicate.save_edit(request("judge2"), colleague[v.item_key], *form(app, colleague, reason="x"))
    assert "changed since it was shown" in again[v.message]  # a double click records one decision
    assert len(decisions(project, project.ids[2])) == 1  # type: ignore[attr-defined]


def test_the_last_decision_shows_the_empty_queue(app: MactionApp, project: Project) -> None:
    v = app.adjudicate_view
    out = app.adjudicate.load(request("adjudicator"))
    for _ in range(4):
        assert visible(out[v.work_area])
        values = form(app, out, ranking="Stop", reason="r")
        out = app.adjudicate.save_edit(request("adjudicator"), out[v.item_key], *values)
        assert "Saved:" in out[v.message]
    assert not visible(out[v.work_area]) and "Nothing is waiting" in out[v.done_panel]["value"]
    assert out[v.item_key] == "" and "<b>0</b> waiting" in out[v.position]


# ------------------------------------------------------------------------------------------------ roles


def every_handler_output(app: MactionApp, project: Project, name: str | None) -> list[Any]:
    """What each Adjudicate and Dashboard handler returns to ``name`` when handed a real case of the queue."""
    ids = project.ids  # type: ignore[attr-defined]
    key = str(CaseKey.of(adjudication_case(project, "adjudicator", ids[2])))
    values = ["1.Stop", "forged scene", "forged motion", "indoor", "dense", "cluttered", 2, 3, "forged reason"]
    handlers, dashboard = app.adjudicate, app.dashboard
    return [
        handlers.load(request(name)),
        handlers.jump(request(name), ids[2]),
        handlers.next(request(name), key),
        handlers.previous(request(name), key),
        handlers.preview(request(name), key, "1.Stop"),
        handlers.accept_a(request(name), key, *values),
        handlers.accept_b(request(name), key, *values),
        handlers.accept_suggestion(request(name), ids[1] + ":0:1:1", *values),
        handlers.save_edit(request(name), key, *values),
        dashboard.refresh(request(name)),
        dashboard.opened(request(name)),
        app.on_load(request(name)),
    ]


@pytest.mark.parametrize("name", ["annotator1", "annotator2", "maintainer", None, "", "nobody", "adjudicator "])
def test_no_adjudicate_handler_gives_others_anything(app: MactionApp, project: Project, name: str | None) -> None:
    outputs = every_handler_output(app, project, name)
    text = strings_in([strings_in(out) for out in outputs])
    assert "SECRET-" not in text
    assert no_decisions(project)
    load = outputs[0]
    assert not visible(load[app.adjudicate_view.work_area]) and load[app.adjudicate_view.item_key] == ""
    assert "adjudicator role" in load[app.adjudicate_view.done_panel]["value"]


def test_the_check_is_made_on_every_call(app: MactionApp, project: Project) -> None:
    from curation.users import set_roles

    shown = app.adjudicate.load(request("adjudicator"))
    set_roles(project, "adjudicator", ["annotator"])  # the role is taken away while the page is open
    out = app.adjudicate.save_edit(
        request("adjudicator"), shown[app.adjudicate_view.item_key], *form(app, shown, ranking="Stop", reason="r")
    )
    assert "Not saved" in out[app.adjudicate_view.message]
    assert "SECRET-" not in strings_in(
        app.adjudicate.next(request("adjudicator"), shown[app.adjudicate_view.item_key])
    )
    set_roles(project, "adjudicator", ["adjudicator"])
    assert no_decisions(project)


@pytest.mark.parametrize("name", ["annotator1", "adjudicator", "judge2", None, "nobody"])
def test_only_maintainers_get_the_dashboard(app: MactionApp, name: str | None) -> None:
    d = app.dashboard_view
    out = app.dashboard.refresh(request(name))
    assert not visible(out[d.content]) and visible(out[d.denied]) and "maintainer role" in out[d.denied]["value"]
    assert all(out[plot] is None for plot in d.plots.values())
    assert "annotator1" not in strings_in(out) and "sparse" not in strings_in(out)
    assert app.dashboard.opened(request(name))[d.timer].active is False


# ------------------------------------------------------------------------------------------------ dashboard


def test_the_maintainer_gets_numbers_tables_and_plots(app: MactionApp) -> None:
    d = app.dashboard_view
    loaded = app.on_load(request("maintainer"))
    assert loaded[app.tab_bar]["selected"] == "dashboard" and loaded[d.timer].active is True
    assert visible(loaded[d.content])
    out = app.dashboard.refresh(request("maintainer"))
    tiles = out[d.progress]
    assert '<div class="mx-tile-value">6</div><div class="mx-tile-label">items</div>' in tiles
    assert '<div class="mx-tile-value">5</div><div class="mx-tile-label">2+ annotations</div>' in tiles
    assert '<div class="mx-tile-value">1</div><div class="mx-tile-label">one annotation</div>' in tiles
    assert '<div class="mx-tile-value">11</div><div class="mx-tile-label">submitted</div>' in tiles
    consensus = out[d.consensus]
    assert '<div class="mx-tile-value">2</div><div class="mx-tile-label">adjudicate</div>' in consensus
    assert '<div class="mx-tile-value">1</div><div class="mx-tile-label">resolved</div>' in consensus
    assert "<td>annotator1</td><td>6</td><td>20 s</td>" in out[d.annotators]
    assert "<td>annotator2</td><td>5</td><td>40 s</td>" in out[d.annotators]
    assert "Krippendorff α (MASI)" in out[d.agreement] and "<td>5</td>" in out[d.agreement]
    assert "Move forward-right" in out[d.per_action]
    assert all(isinstance(out[plot], Figure) for plot in d.plots.values())
    assert "Updated" in out[d.updated]
    assert app.dashboard.left()[d.timer].active is False


def test_a_dual_role_user_gets_both_views_and_the_dashboard_on_opening_it(app: MactionApp) -> None:
    out = app.on_load(request("lead"))
    assert out[app.tab_bar]["selected"] == "adjudicate"
    assert visible(out[app.tabs["adjudicate"]]) and visible(out[app.tabs["dashboard"]])
    assert secret("annotator1", 2) in out[app.adjudicate_view.card_a]
    assert app.dashboard_view.timer not in out  # the dashboard loads when its tab is opened
    opened = app.dashboard.opened(request("lead"))
    assert opened[app.dashboard_view.timer].active is True and visible(opened[app.dashboard_view.content])


def test_the_dashboard_of_a_fresh_project_draws_placeholders(tmp_path: Path) -> None:
    with Project.init(tmp_path / "empty") as project:
        add_user(project, "maintainer", ["maintainer"], PASSWORD)
        app = create_app(project)
        out = app.dashboard.refresh(request("maintainer"))
    d = app.dashboard_view
    assert '<div class="mx-tile-value">0</div><div class="mx-tile-label">items</div>' in out[d.progress]
    assert "no submitted annotations yet" in out[d.annotators]
    assert all(isinstance(out[plot], Figure) for plot in d.plots.values())
    empty = app.adjudicate.load(request("maintainer"))
    assert "adjudicator role" in empty[app.adjudicate_view.done_panel]["value"]


# ------------------------------------------------------------------------------------------------ annotate


def test_annotate_ownership_checks_never_write(tmp_path: Path, scenes: Path) -> None:
    with Project.init(tmp_path / "fresh") as project:
        ingest(project, [scenes / "images"], metadata=scenes / "metadata.csv")
        add_user(project, "annotator1", ["annotator"], PASSWORD)
        app = create_app(project)
        with project.db.read() as conn:
            first = item_rows.list_items(conn)[0].id
        blank = [None] * len(app.view.inputs)
        for key in (f"{first}:0", "no-such-item:0"):
            saved = app.annotate.autosave(request("annotator1"), key, *blank)
            assert "not open for you" in saved[app.view.save_state]
            assert "not open for you" in app.annotate.submit(request("annotator1"), key, *blank)[app.view.message]
            assert "not open for you" in app.annotate.skip(request("annotator1"), key, "dark")[app.view.message]
        # no lease was taken on the way: the item is not the caller's until they open it
        assert not assignment.holds(project, "annotator1", first)
        shown = app.annotate.load(request("annotator1"))
        assert shown[app.view.item_key] == f"{first}:0" and assignment.holds(project, "annotator1", first)
