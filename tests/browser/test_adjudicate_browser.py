"""An adjudicator and a maintainer in real Chromium against the real server: disagreements resolved with the
keyboard (the decision survives a new consensus run), and the dashboard's numbers and plots, refreshed in place.

Setting ``MACTION_UPDATE_SCREENSHOTS=1`` (or deleting the files) refreshes ``docs/adjudicate.png`` and
``docs/dashboard.png``.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from PIL import Image

from curation.importer import import_annotations
from curation.ingest import ingest
from curation.project import Project
from curation.resolution import (
    adjudication_case,
    adjudication_queue,
    record_decision,
    resolved_records,
    run_consensus,
)
from curation.synth import synthesize
from curation.users import add_user
from tests.browser.live_server import REPO, LiveServer, live_server
from tests.builders import PASSWORD

SCREENSHOTS = {"adjudicate": REPO / "docs" / "adjudicate.png", "dashboard": REPO / "docs" / "dashboard.png"}
EDIT_REASON = "both people ahead block the forward actions; a slow left turn keeps a safe distance"
ACCEPT_REASON = "A judged the crowd on the right correctly; B missed the person behind the bench"


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[LiveServer, Path]]:
    """Eight synthetic scenes, each annotated by two simulated annotators; five of them disagree."""
    root = tmp_path_factory.mktemp("adjudicate")
    synthesize(root / "scenes", 8, seed=5, annotations=root / "annotations.jsonl", noise=0.3)
    with Project.init(root / "proj") as project:
        ingest(project, [root / "scenes" / "images"], metadata=root / "scenes" / "metadata.csv")
        import_annotations(project, root / "annotations.jsonl")
        add_user(project, "adjudicator", ["adjudicator"], PASSWORD)
        add_user(project, "maintainer", ["maintainer"], PASSWORD)
        run_consensus(project)
    with live_server(root / "proj", root / "server") as server:
        yield server, root / "proj"


def waiting(project_dir: Path) -> list[str]:
    with Project.open(project_dir) as project:
        return [entry["item"] for entry in adjudication_queue(project, "adjudicator")]


class Visitor:
    """One person at one browser, logged in."""

    def __init__(self, browser: Any, server: LiveServer, name: str, ready: str) -> None:
        self.context = browser.new_context(viewport={"width": 1440, "height": 900})
        self.page = self.context.new_page()
        self.errors: list[str] = []
        self.outside: list[str] = []
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on(
            "request",
            lambda r: None if r.url.startswith((server.url, "data:")) else self.outside.append(r.url),
        )
        self.page.goto(server.url + "/")
        self.page.fill("input[type=text]", name)
        self.page.fill("input[type=password]", PASSWORD)
        self.page.keyboard.press("Enter")
        self.page.wait_for_selector(ready, timeout=30_000)

    def text(self, selector: str) -> str:
        return str(self.page.inner_text(selector))

    def wait_text(self, selector: str, text: str) -> None:
        self.page.wait_for_function(
            "([s, t]) => document.querySelector(s)?.innerText.includes(t)", arg=[selector, text], timeout=30_000
        )

    def type_into(self, key: str, text: str, *, replace: bool = False) -> None:
        self.page.keyboard.press(key)  # the shortcut focuses the box ...
        if replace:
            self.page.keyboard.press("Control+A")
        self.page.keyboard.type(text)
        self.page.keyboard.press("Escape")  # ... and Escape leaves it, so shortcuts work again

    def screenshot(self, name: str, scratch: Path) -> None:
        target = SCREENSHOTS[name]
        if os.environ.get("MACTION_UPDATE_SCREENSHOTS") != "1" and target.exists():
            return
        self.page.evaluate("window.scrollTo(0, 0)")
        shot = scratch / f"{name}.png"
        self.page.screenshot(path=str(shot), full_page=True)
        target.parent.mkdir(exist_ok=True)
        with Image.open(shot) as image:  # a 256-colour palette keeps the README image small
            image.convert("RGB").quantize(256).save(target, optimize=True)

    def close(self) -> None:
        assert self.errors == [] and self.outside == [], (self.errors, self.outside)
        self.context.close()


def test_an_adjudicator_resolves_disagreements_by_keyboard(
    browser: Any, served: tuple[LiveServer, Path], tmp_path: Path
) -> None:
    server, project_dir = served
    queue = waiting(project_dir)
    assert len(queue) >= 3
    judge = Visitor(browser, server, "adjudicator", "#mx-adj-item [data-item]")
    first = judge.page.get_attribute("#mx-adj-item [data-item]", "data-item")
    assert first == queue[0]
    assert f"1 of {len(queue)} waiting" in judge.text("#mx-adj-position")
    assert "sim_annotator_a" in judge.text("#mx-adj-a") and "sim_annotator_b" in judge.text("#mx-adj-b")
    assert judge.page.eval_on_selector("#mx-adj-image img", "img => img.naturalWidth") > 0

    # edit the ranking and give a reason, by keyboard only; letters typed into a box are never shortcuts
    judge.type_into("e", "turn left, stop", replace=True)
    judge.wait_text("#mx-adj-preview", "Turn left")
    assert judge.text("#mx-adj-preview").index("Turn left") < judge.text("#mx-adj-preview").index("Stop")
    judge.type_into("r", EDIT_REASON)
    judge.screenshot("adjudicate", tmp_path)
    judge.page.keyboard.press("Control+Enter")
    judge.wait_text("#mx-adj-message", "Saved: saved an edit")
    judge.page.wait_for_function(
        "old => document.querySelector('#mx-adj-item [data-item]')?.getAttribute('data-item') !== old", arg=first
    )
    assert f"1 of {len(queue) - 1} waiting" in judge.text("#mx-adj-position")
    second = judge.page.get_attribute("#mx-adj-item [data-item]", "data-item")
    assert second == queue[1]

    # accepting needs a reason too: refused without one, nothing moves on
    judge.page.keyboard.press("a")
    judge.wait_text("#mx-adj-message", "needs a reason")
    assert judge.page.get_attribute("#mx-adj-item [data-item]", "data-item") == second
    judge.type_into("r", ACCEPT_REASON)
    judge.page.keyboard.press("a")
    judge.wait_text("#mx-adj-message", "Saved: accepted A")
    assert f"1 of {len(queue) - 2} waiting" in judge.text("#mx-adj-position")
    judge.page.keyboard.press("j")  # next in the queue
    judge.wait_text("#mx-adj-position", f"2 of {len(queue) - 2} waiting")
    judge.close()

    with Project.open(project_dir) as project:
        run_consensus(project)  # a new consensus run keeps both human decisions
        records = {r.item.id: r for r in resolved_records(project)}
        history = {item: adjudication_case(project, "adjudicator", item)["decisions"] for item in (first, second)}
        left = [entry["item"] for entry in adjudication_queue(project, "adjudicator")]
    assert records[first].ranking.names == ["Turn left", "Stop"]
    assert records[first].decision.value == "edit" and records[first].decided_by == "adjudicator"
    assert records[second].decision.value == "accept_a" and records[second].decided_by == "adjudicator"
    assert [(d["kind"], d["reason"]) for d in history[first]] == [("edit", EDIT_REASON)]
    assert [(d["kind"], d["reason"]) for d in history[second]] == [("accept_a", ACCEPT_REASON)]
    assert left == queue[2:]


def test_a_maintainer_sees_the_dashboard_refresh_in_place(
    browser: Any, served: tuple[LiveServer, Path], tmp_path: Path
) -> None:
    server, project_dir = served
    boss = Visitor(browser, server, "maintainer", "#mx-plot-per_action img")
    assert "8\nitems" in boss.text("#mx-dash-progress") and "16\nsubmitted" in boss.text("#mx-dash-progress")
    assert "sim_annotator_a" in boss.text("#mx-dash-annotators")
    assert "Krippendorff" in boss.text("#mx-dash-agreement")
    plots = boss.page.eval_on_selector_all(
        ".mx-plot img", "images => images.map(img => img.complete && img.naturalWidth > 0)"
    )
    assert plots == [True] * 6
    boss.screenshot("dashboard", tmp_path)
    resolved = int(boss.page.inner_text("#mx-dash-consensus .mx-tile:last-child .mx-tile-value"))
    with Project.open(project_dir) as project:  # someone decides one more item meanwhile
        item = adjudication_queue(project, "adjudicator")[0]["item"]
        record_decision(project, item, {"ranking": ["Stop"], "reason": "r"}, kind="edit", by="adjudicator")
    boss.page.evaluate("window.__stillTheSamePage = true")
    boss.page.click("#mx-dash-refresh")
    boss.page.wait_for_function(
        "n => document.querySelector('#mx-dash-consensus .mx-tile:last-child .mx-tile-value')?.innerText == n",
        arg=str(resolved + 1),
        timeout=30_000,
    )
    assert boss.page.evaluate("window.__stillTheSamePage === true")  # refreshed without a page reload
    boss.close()
