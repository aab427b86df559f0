"""The real server over HTTP: what anonymous visitors get, what a logged-in annotator can reach, and that no
request annotator A can make — through any event, any input, or another browser's session id — returns or
changes annotator B's work.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from gradio_client import Client

from app.client import AppClient, AppClientError
from curation import assignment
from curation.ingest import ingest
from curation.project import Project
from curation.resolution import adjudication_case, adjudication_queue, resolved_records, run_consensus
from curation.storage import items as item_rows
from curation.synth import synthesize
from curation.users import add_user
from schemas import Submission
from schemas.config import ProjectConfig
from tests.browser.live_server import REPO, LiveServer, live_server
from tests.builders import PASSWORD, submission

B_SUBMITTED = "B-SECRET-SUBMITTED-7731"
B_DRAFT = "B-SECRET-DRAFT-4410"
PAIR_SECRETS = {"annotator2": "PAIR-SECRET-OF-B-2208", "annotator3": "PAIR-SECRET-OF-C-6150"}


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[LiveServer, Path, dict[str, str]]]:
    root = tmp_path_factory.mktemp("http")
    scenes = root / "scenes"
    synthesize(scenes, 5, seed=11)
    config = ProjectConfig()
    config.server.max_failed_logins = 3
    project = Project.init(root / "proj", config)
    ingest(project, [scenes / "images"], metadata=scenes / "metadata.csv")
    for name, role in [("annotator1", "annotator"), ("annotator2", "annotator"), ("maintainer", "maintainer")]:
        add_user(project, name, [role], PASSWORD)
    add_user(project, "annotator3", ["annotator"], PASSWORD)
    add_user(project, "adjudicator", ["adjudicator"], PASSWORD)
    add_user(project, "victim", ["annotator"], PASSWORD)
    # B's work before the server starts: one submitted item, one draft in progress.
    first = assignment.next_item_for(project, "annotator2")
    assert first is not None
    done = submission(B_SUBMITTED).model_copy(update={"comment": B_SUBMITTED})
    assignment.submit(project, "annotator2", first.item.id, done)
    second = assignment.next_item_for(project, "annotator2")
    assert second is not None
    assignment.save_draft(project, "annotator2", second.item.id, {"form": {"scene_description": B_DRAFT}})
    items = {"submitted": first.item.id, "draft": second.item.id}
    # A disagreement waiting for the adjudicator: B and a third annotator on the last item.
    with project.db.read() as conn:
        pair = item_rows.list_items(conn)[-1].id
    for name, ranking in (("annotator2", ["Stop"]), ("annotator3", ["Move forward", "Turn left"])):
        text = PAIR_SECRETS[name]
        answer = Submission(scene_description=text, motion_prediction=text, comment=text, ranking=ranking)
        assignment.submit(project, name, pair, answer)
    run_consensus(project)
    items["pair"] = pair
    project.close()
    with live_server(root / "proj", root / "server") as server:
        yield server, root / "proj", items


@pytest.fixture
def server(served: tuple[LiveServer, Path, dict[str, str]]) -> LiveServer:
    return served[0]


def b_snapshot(project_dir: Path, items: dict[str, str]) -> dict[str, Any]:
    """Everything B has: their annotations, revisions and the draft (read through the library)."""
    with Project.open(project_dir) as project:
        rows = {k: assignment.my_annotation(project, "annotator2", v) for k, v in items.items()}
        revisions = {k: assignment.revisions_of(project, "annotator2", v) for k, v in items.items()}
    return {
        "annotations": {k: a.model_dump() if a else None for k, a in rows.items()},
        "revisions": {k: [r.model_dump() for r in v] for k, v in revisions.items()},
    }


def logged_in(server: LiveServer, name: str) -> AppClient:
    client = AppClient(server.url)
    client.login(name, PASSWORD)
    return client


# ------------------------------------------------------------------------------------------------ anonymous


def test_anonymous_visitors_get_the_login_page_and_nothing_else(server: LiveServer) -> None:
    page = httpx.get(server.url + "/")
    assert page.status_code == 200 and '"auth_required":true' in page.text.replace(" ", "")
    assert "mx-form" not in page.text and "Describe the scene" not in page.text and "autosave" not in page.text
    refused = {
        "GET /config": httpx.get(server.url + "/config"),
        "GET /gradio_api/info": httpx.get(server.url + "/gradio_api/info"),
        "GET /gradio_api/openapi.json": httpx.get(server.url + "/gradio_api/openapi.json"),
        "POST /gradio_api/queue/join": httpx.post(
            server.url + "/gradio_api/queue/join", json={"data": [], "fn_index": 5, "session_hash": "anon1"}
        ),
        "GET /gradio_api/queue/data": httpx.get(server.url + "/gradio_api/queue/data?session_hash=anon1"),
        "GET /gradio_api/heartbeat": httpx.get(server.url + "/gradio_api/heartbeat/anon1"),
        "POST /gradio_api/upload": httpx.post(server.url + "/gradio_api/upload", files={"files": b"x"}),
        "GET /monitoring": httpx.get(server.url + "/monitoring"),
    }
    assert {k: r.status_code for k, r in refused.items()} == dict.fromkeys(refused, 401)
    with pytest.raises(Exception):  # noqa: B017 - gradio_client raises a plain error when it cannot read the config
        Client(server.url, verbose=False)


def test_images_need_a_login(server: LiveServer) -> None:
    with logged_in(server, "annotator1") as a:
        a.run("on_load")
        image = a.value("mx-image")
        assert image and image["url"]
        url = image["url"]
        assert a.http.get(url).status_code == 200
    assert httpx.get(url).status_code == 401


def test_wrong_passwords_pause_the_name(server: LiveServer) -> None:
    for _ in range(3):
        response = httpx.post(server.url + "/login", data={"username": "victim", "password": "guess"})
        assert response.status_code == 400
    paused = httpx.post(server.url + "/login", data={"username": "victim", "password": PASSWORD})
    assert paused.status_code == 400  # the right password is refused during the pause
    assert (
        httpx.post(server.url + "/login", data={"username": "annotator1", "password": PASSWORD}).status_code == 200
    )


# ------------------------------------------------------------------------------------------------ signed in


def test_gradio_client_logs_in_but_finds_no_callable_api(server: LiveServer) -> None:
    with logged_in(server, "annotator1") as a:
        everything = a.http.get("/gradio_api/info", params={"all_endpoints": "true"}).json()
        assert not everything["named_endpoints"] and not everything["unnamed_endpoints"]
    client = Client(server.url, auth=("annotator1", PASSWORD), verbose=False)
    assert client.view_api(print_info=False, return_format="dict") == {
        "named_endpoints": {},
        "unnamed_endpoints": {},
    }
    assert client.endpoints  # the page has events, but none is callable through the client
    for fn_index, endpoint in client.endpoints.items():
        assert not endpoint.is_valid
        with pytest.raises(ValueError):
            client.predict(fn_index=fn_index)


def test_only_display_copies_are_servable(served: tuple[LiveServer, Path, dict[str, str]]) -> None:
    server, project_dir, _ = served
    with logged_in(server, "annotator1") as a:
        a.run("on_load")
        shown = a.http.get(a.value("mx-image")["url"])
        assert shown.status_code == 200 and shown.headers["content-type"] == "image/jpeg"
        original = next(project_dir.joinpath("media").rglob("*.jpg"))
        files = [original, project_dir / "maction.db", project_dir / "maction.toml", REPO / "pyproject.toml"]
        for path in [*files, Path("/etc/passwd")]:
            assert a.http.get(f"/gradio_api/file={path.resolve()}").status_code == 403, path
        assert a.http.get("/gradio_api/file=http://127.0.0.1:1/x.png").status_code == 404


@pytest.mark.parametrize(
    ("method", "path"),
    [
        ("POST", "/gradio_api/upload"),
        ("POST", "/gradio_api/call/submit"),
        ("POST", "/gradio_api/run/submit"),
        ("POST", "/gradio_api/api/submit"),
        ("GET", "/gradio_api/deep_link?session_hash=x"),
        ("GET", "/gradio_api/openapi.json"),
        ("GET", "/gradio_api/runs"),
        ("GET", "/gradio_api/queue/status"),
        ("POST", "/gradio_api/component_server"),
        ("GET", "/monitoring"),
        ("GET", "/docs"),
        ("GET", "/gradio_api/mcp/schema"),
    ],
)
def test_routes_the_app_does_not_use_are_closed(server: LiveServer, method: str, path: str) -> None:
    with logged_in(server, "annotator1") as a:
        assert a.http.request(method, path, json={"data": [], "session_hash": a.session_hash}).status_code == 404


def test_another_users_session_id_is_refused(served: tuple[LiveServer, Path, dict[str, str]]) -> None:
    server, _, _ = served
    with logged_in(server, "annotator2") as b, logged_in(server, "annotator1") as a:
        b.run("on_load")  # B's browser session now holds B's draft item in its state
        on_load = a.event("on_load").fn_index
        submit = a.event("submit").fn_index
        attempts = [
            a.http.get("/gradio_api/queue/data", params={"session_hash": b.session_hash}, timeout=5),
            a.http.get(f"/gradio_api/heartbeat/{b.session_hash}", timeout=5),
            a.http.post(
                "/gradio_api/cancel", json={"session_hash": b.session_hash, "fn_index": 1, "event_id": "x"}
            ),
            a.http.post(
                "/gradio_api/queue/join",
                json={"data": [None] * 21, "fn_index": submit, "session_hash": b.session_hash},
            ),
            a.http.post(
                "/gradio_api/queue/join", json={"data": [], "fn_index": on_load, "session_hash": b.session_hash}
            ),
        ]
        assert [r.status_code for r in attempts] == [403] * len(attempts)
        with pytest.raises(AppClientError) as refused:
            a.call(on_load, [], session_hash=b.session_hash)
        assert refused.value.status == 403


def _hostile_value(component: dict[str, Any], items: dict[str, str], target: str) -> Any:
    """An input value that names B or B's items, of a type the component accepts where possible."""
    kind = component.get("type")
    if component.get("props", {}).get("elem_id") == "mx-item-key":
        return f"{items[target]}:{1 if target == 'submitted' else 0}"
    if kind == "textbox":
        return f"annotator2 {items['draft']} {items['submitted']}"
    if kind == "radio":
        choices = component["props"].get("choices") or []
        return choices[-1][1] if choices else None
    if kind == "number":
        return 1
    if kind == "checkbox":
        return True
    return None


def test_no_event_returns_or_changes_bs_work(served: tuple[LiveServer, Path, dict[str, str]]) -> None:
    server, project_dir, items = served
    before = b_snapshot(project_dir, items)
    secrets = (B_SUBMITTED, B_DRAFT)
    seen: list[str] = []
    with logged_in(server, "annotator1") as a:
        components = {c["id"]: c for c in a.config["components"]}
        seen.append(a.http.get("/").text + json.dumps(a.config))
        events = a.events()
        assert {e.api_name for e in events} >= {
            "on_load",
            "autosave",
            "submit",
            "skip",
            "back",
            "resume",
            "release",
        }
        for session, target in [(a.session_hash, "draft"), ("fresh-session-of-a", "submitted")]:
            for event in events:
                data = [_hostile_value(components[i], items, target) for i in event.inputs]
                try:
                    seen.append(json.dumps(a.call(event.fn_index, data, session_hash=session)))
                except AppClientError as e:
                    seen.append(str(e))
            seen.append(json.dumps(a.call(a.event("on_load").fn_index, [], session_hash=session)))
    leaked = [s for s in secrets if any(s in text for text in seen)]
    assert leaked == []
    assert b_snapshot(project_dir, items) == before
    with Project.open(project_dir) as project:
        assert assignment.my_annotation(project, "annotator1", items["draft"]) is None


def test_two_annotators_over_http_stay_blind(served: tuple[LiveServer, Path, dict[str, str]]) -> None:
    server, project_dir, items = served
    judgements = {f"mx-j-{i}": v for i, v in enumerate(["comfortable"] * 3 + ["excluded"] * 3)}
    with logged_in(server, "annotator1") as a:
        a.run("on_load")
        item = a.values[a.component_id("mx-item")]
        a.run("submit", {"mx-desc": "A-SECRET-HTTP", "mx-motion": "A motion", **judgements})
        assert "Saved" in a.value("mx-message")
    assert items["submitted"] in item or items["draft"] in item
    with logged_in(server, "annotator2") as b:
        shown = json.dumps(b.run("on_load"))
        assert b.value("mx-desc") == B_DRAFT  # B's own draft comes back
        history = json.dumps(b.run("back")) + json.dumps(b.run("back"))
    assert "A-SECRET-HTTP" not in shown + history
    with Project.open(project_dir) as project:
        mine = [assignment.my_annotation(project, "annotator1", i) for i in items.values()]
        assert any(m is not None and m.scene_description == "A-SECRET-HTTP" for m in mine)


# ------------------------------------------------------------------------------------------------ adjudicate


ADJUDICATE_EVENTS = {
    "accept_a",
    "accept_b",
    "accept_suggestion",
    "save_edit",
    "next",
    "previous",
    "jump",
    "preview",
}
DASHBOARD_EVENTS = {"refresh", "opened", "left"}


def pair_state(project_dir: Path, pair: str) -> tuple[list[Any], int, list[str]]:
    """The pair item's decisions, the queue length and the resolved item ids (read through the library)."""
    with Project.open(project_dir) as project:
        decisions = adjudication_case(project, "adjudicator", pair)["decisions"]
        queue = adjudication_queue(project, "adjudicator")
        resolved = [r.item.id for r in resolved_records(project)]
    return decisions, len(queue), resolved


def _forged_decision_value(component: dict[str, Any], case_key: str, pair: str) -> Any:
    """An input value that names the waiting case, of a type the component accepts where possible."""
    elem_id = component.get("props", {}).get("elem_id")
    if elem_id == "mx-adj-key":
        return case_key
    if elem_id == "mx-adj-queue":
        return pair
    if elem_id == "mx-adj-ranking":
        return "1.Stop"
    if component.get("type") == "textbox":
        return "forged decision by adjudicator"
    return _hostile_value(component, {"draft": pair, "submitted": pair}, "draft")


@pytest.mark.parametrize("name", ["annotator1", "annotator3", "maintainer"])
def test_no_event_gives_others_the_adjudicators_view(
    served: tuple[LiveServer, Path, dict[str, str]], name: str
) -> None:
    server, project_dir, items = served
    pair = items["pair"]
    before = pair_state(project_dir, pair)
    assert before[0] == [] and before[1] == 1
    case_key = f"{pair}:0:1:1"
    seen: list[str] = []
    with logged_in(server, name) as caller:
        components = {c["id"]: c for c in caller.config["components"]}
        events = caller.events()
        assert {e.api_name for e in events} >= ADJUDICATE_EVENTS | DASHBOARD_EVENTS
        sessions = [caller.session_hash] + ([f"second-session-of-{name}"] if name != "maintainer" else [])
        for session in sessions:  # the maintainer's dashboard events are slow: one session is enough
            seen.append(json.dumps(caller.call(caller.event("on_load").fn_index, [], session_hash=session)))
            for event in events:
                data = [_forged_decision_value(components[i], case_key, pair) for i in event.inputs]
                try:
                    seen.append(json.dumps(caller.call(event.fn_index, data, session_hash=session)))
                except AppClientError as e:
                    seen.append(str(e))
    others = [text for owner, text in PAIR_SECRETS.items() if owner != name]
    assert [t for t in others if any(t in s for s in seen)] == []
    assert pair_state(project_dir, pair) == before  # no decision recorded, the item still waits


def test_the_adjudicator_decides_over_http(served: tuple[LiveServer, Path, dict[str, str]]) -> None:
    server, project_dir, items = served
    with logged_in(server, "adjudicator") as judge:
        shown = json.dumps(judge.run("on_load"))
        assert all(text in shown for text in PAIR_SECRETS.values())  # both annotations, side by side
        assert items["pair"] in judge.value("mx-adj-key")
        judge.run("save_edit", {"mx-adj-ranking": "1.Turn left 2.Stop"})
        assert "needs a reason" in judge.value("mx-adj-message")
        assert items["pair"] in judge.value("mx-adj-key")  # still on the same item
        judge.run("save_edit", {"mx-adj-ranking": "turn left, stop", "mx-adj-reason": "a person blocks the way"})
        assert "Saved: saved an edit" in judge.value("mx-adj-message")
        assert "Nothing is waiting" in json.dumps(judge.values[judge.component_id("mx-adj-done")])
    decisions, waiting, resolved = pair_state(project_dir, items["pair"])
    assert [(d["kind"], d["ranking"], d["reason"], d["decided_by"]) for d in decisions] == [
        ("edit", ["Turn left", "Stop"], "a person blocks the way", "adjudicator")
    ]
    assert waiting == 0 and items["pair"] in resolved


def test_the_maintainer_gets_the_dashboard_over_http(served: tuple[LiveServer, Path, dict[str, str]]) -> None:
    server, _project_dir, _items = served
    with logged_in(server, "maintainer") as boss:
        boss.run("on_load")
        tiles = boss.value("mx-dash-progress")
        assert '<div class="mx-tile-value">5</div><div class="mx-tile-label">items</div>' in tiles
        plot = boss.value("mx-plot-per_action")
        assert plot["type"] == "matplotlib" and plot["plot"].startswith("data:image/png;base64,")
        assert not any(text in json.dumps(boss.values) for text in PAIR_SECRETS.values())
    with logged_in(server, "adjudicator") as judge:
        refused = json.dumps(judge.run("refresh"))
        assert "maintainer role" in refused and "mx-tile" not in refused
