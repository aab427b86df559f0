"""Two annotators in real Chromium against the real server: keyboard-only annotation, drafts across a reload,
blindness in the rendered page, and the stored rankings afterwards.

Setting ``MACTION_UPDATE_SCREENSHOTS=1`` (or deleting the file) refreshes ``docs/annotate.png``.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from PIL import Image

from curation import assignment
from curation.ingest import ingest
from curation.project import Project
from curation.status import project_status
from curation.synth import synthesize
from curation.users import add_user
from tests.browser.live_server import REPO, LiveServer, live_server
from tests.builders import PASSWORD

SCREENSHOT = REPO / "docs" / "annotate.png"

# Per item: judgement keys for actions 1-6 (e/u/c), extra keys (tie swaps, unsure), and the ranking that must result
# under the default keep_right traffic side.
ANNOTATOR1 = [
    ("ccuece", "", ["Move forward", "Move forward-left", "Turn right", "Move forward-right"]),
    ("ccceee", "fs", ["Move forward", "Move forward-left", "Move forward-right"]),  # s: unsure
    ("eeeuuc", "t", ["Stop", "Turn left", "Turn right"]),
]
ANNOTATOR2 = [
    ("cuceee", "", ["Move forward", "Move forward-right", "Move forward-left"]),
    ("ucceeu", "", ["Move forward-right", "Move forward-left", "Move forward", "Stop"]),
    ("eeeece", "", ["Turn right"]),
]


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[LiveServer, Path]]:
    root = tmp_path_factory.mktemp("browser")
    synthesize(root / "scenes", 4, seed=5)
    with Project.init(root / "proj") as project:
        ingest(project, [root / "scenes" / "images"], metadata=root / "scenes" / "metadata.csv")
        add_user(project, "annotator1", ["annotator"], PASSWORD)
        add_user(project, "annotator2", ["annotator"], PASSWORD)
    with live_server(root / "proj", root / "server") as server:
        yield server, root / "proj"


class Annotator:
    """One person at one browser: logs in, and annotates with the keyboard only."""

    def __init__(self, browser: Any, server: LiveServer, name: str) -> None:
        self.name = name
        self.context = browser.new_context(viewport={"width": 1440, "height": 900})
        self.page = self.context.new_page()
        self.requests: list[str] = []
        self.errors: list[str] = []
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.goto(server.url + "/")
        self.page.fill("input[type=text]", name)
        self.page.fill("input[type=password]", PASSWORD)
        self.page.keyboard.press("Enter")
        self.wait_for_item()

    def close(self) -> None:
        self.context.close()

    def item(self) -> str:
        return str(self.page.get_attribute("#mx-item [data-item]", "data-item"))

    def wait_for_item(self, other_than: str | None = None) -> str:
        self.page.wait_for_selector("#mx-item [data-item]", timeout=30_000)
        if other_than:
            self.page.wait_for_function(
                "old => document.querySelector('#mx-item [data-item]')?.getAttribute('data-item') !== old",
                arg=other_than,
                timeout=30_000,
            )
        return self.item()

    def type_into(self, key: str, text: str) -> None:
        self.page.keyboard.press(key)  # the shortcut focuses the box ...
        self.page.keyboard.type(text)
        self.page.keyboard.press("Escape")  # ... and Escape leaves it, so shortcuts work again

    def judge(self, keys: str, extra: str = "") -> None:
        self.page.keyboard.press("1")
        for key in keys + extra:
            self.page.keyboard.press(key)

    def wait_saved(self, text: str) -> None:
        self.page.wait_for_function(
            "t => { const s = document.querySelector('#mx-save');"
            " return s && !s.hasAttribute('data-dirty') && s.innerText.includes(t); }",
            arg=text,
            timeout=30_000,
        )

    def submit(self) -> str:
        item = self.item()
        self.page.keyboard.press("Control+Enter")
        self.page.wait_for_function(
            "t => document.querySelector('#mx-message')?.innerText.includes(t)",
            arg=f"Saved: submitted {item}",
            timeout=30_000,
        )
        return item

    def html(self) -> str:
        return self.page.content()


def stored(project_dir: Path, name: str, item_id: str) -> tuple[list[str] | None, bool | None]:
    """The stored ranking and unsure flag of one annotation (read through the library)."""
    with Project.open(project_dir) as project:
        annotation = assignment.my_annotation(project, name, item_id)
    if annotation is None or annotation.ranking is None:
        return None, None
    return annotation.ranking.names, annotation.unsure


def test_two_annotators_annotate_by_keyboard_and_stay_blind(
    browser: Any, served: tuple[LiveServer, Path], tmp_path: Path
) -> None:
    server, project_dir = served
    a1 = Annotator(browser, server, "annotator1")
    done1: list[str] = []
    for index, (keys, extra, _expected) in enumerate(ANNOTATOR1):
        secret = f"(annotator1, item {index})"
        a1.type_into("d", f"Two pedestrians ahead on the right; the left of the walkway is clear {secret}")
        if index == 2:  # a reload in the middle of an item loses nothing
            a1.judge(keys[:2])
            a1.wait_saved("Draft saved")
            before = a1.item()
            a1.page.reload()
            assert a1.wait_for_item() == before
            assert secret in a1.page.input_value("#mx-desc textarea")
            assert a1.page.is_checked("#mx-j-0 input[value=excluded]")
            assert "Draft restored" in a1.page.inner_text("#mx-save")
        a1.type_into("m", f"Both keep walking away from the robot at the same pace {secret}")
        a1.judge(keys, extra)
        if index == 0:
            a1.wait_saved("Draft saved")
            a1.page.evaluate("window.scrollTo(0, 0)")
            shot = tmp_path / "annotate.png"
            a1.page.screenshot(path=str(shot), full_page=True)
            if os.environ.get("MACTION_UPDATE_SCREENSHOTS") == "1" or not SCREENSHOT.exists():
                SCREENSHOT.parent.mkdir(exist_ok=True)
                with Image.open(shot) as image:  # a 256-colour palette keeps the README image small
                    image.convert("RGB").quantize(256).save(SCREENSHOT, optimize=True)
        done1.append(a1.submit())
        a1.page.wait_for_timeout(300)  # a late autosave reply must not hide the confirmation
        assert f"Saved: submitted {done1[-1]}" in a1.page.inner_text("#mx-message")
    assert len(set(done1)) == 3

    a2 = Annotator(browser, server, "annotator2")
    done2: list[str] = []
    for index, (keys, extra, _expected) in enumerate(ANNOTATOR2):
        page = a2.html()
        assert "annotator1, item" not in page and a2.page.input_value("#mx-desc textarea") == ""
        a2.type_into("d", f"A2-NOTES-{index} scene")
        a2.type_into("m", f"A2-NOTES-{index} motion")
        a2.judge(keys, extra)
        done2.append(a2.submit())
        assert "annotator1, item" not in a2.html()
    a2.page.keyboard.press("b")  # back to my own previous item: my text, never annotator1's
    a2.page.wait_for_function("() => document.querySelector('#mx-desc textarea')?.value.includes('A2-NOTES-2')")
    assert "annotator1, item" not in a2.html()
    assert done2 == done1  # pairs are finished first: the same items, in the same order

    for annotator in (a1, a2):
        outside = [u for u in annotator.requests if not u.startswith(server.url) and not u.startswith("data:")]
        assert outside == [], "the app must work offline"
        assert annotator.errors == []
        annotator.close()

    for name, plan, items in (("annotator1", ANNOTATOR1, done1), ("annotator2", ANNOTATOR2, done2)):
        for item_id, (_keys, extra, expected) in zip(items, plan, strict=True):
            assert stored(project_dir, name, item_id) == (expected, "s" in extra), (name, item_id)
    with Project.open(project_dir) as project:
        status = project_status(project)
    assert status["annotations"] == 6
    assert status["by_count"]["2"] == 3
    assert status["annotators"] == {"annotator1": 3, "annotator2": 3}


def test_shortcuts_do_not_fire_while_typing(browser: Any, served: tuple[LiveServer, Path]) -> None:
    server, _project_dir = served
    a1 = Annotator(browser, server, "annotator1")
    try:
        a1.page.keyboard.press("o")  # focus the comment box
        a1.page.keyboard.type("1cce bumpy")  # shortcut letters typed as text
        a1.page.keyboard.press("Control+Enter")  # not a submit while in a text box
        assert a1.page.input_value("#mx-comment textarea, #mx-comment input") == "1cce bumpy"
        assert not a1.page.is_checked("#mx-j-0 input[value=comfortable]")
        a1.page.keyboard.press("Escape")
        a1.page.keyboard.press("c")  # outside the box the same key judges the first action
        a1.page.wait_for_function("() => document.querySelector('#mx-j-0 input[value=comfortable]').checked")
        a1.wait_saved("Draft saved")
        assert "Saved: submitted" not in a1.page.inner_text("#mx-message")
    finally:
        a1.close()


def test_logout_ends_the_session(browser: Any, served: tuple[LiveServer, Path]) -> None:
    server, _project_dir = served
    a2 = Annotator(browser, server, "annotator2")
    try:
        cookies = {c["name"]: c["value"] for c in a2.context.cookies()}
        assert httpx.get(server.url + "/config", cookies=cookies).status_code == 200
        a2.page.click("#mx-logout")
        a2.page.wait_for_selector("input[type=password]", timeout=30_000)
        # the old session cookie is dead on the server, not merely forgotten by the browser
        assert httpx.get(server.url + "/config", cookies=cookies).status_code == 401
    finally:
        a2.close()
