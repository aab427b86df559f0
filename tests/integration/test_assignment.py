"""Dual assignment on a real SQLite file: ordering, leases, drafts, history, and the invariants under
concurrency (threads and processes)."""

from __future__ import annotations

import multiprocessing
import random
import threading
from collections import Counter
from datetime import UTC, datetime, timedelta
from pathlib import Path

import pytest
from sqlalchemy import select, update

from curation import assignment
from curation.errors import AssignmentError, ItemFull, PermissionDenied, ValidationFailed
from curation.project import Project
from curation.storage.tables import annotations, leases
from curation.users import add_user
from tests.builders import project_with_items, submission


@pytest.fixture
def project(tmp_path):
    p = project_with_items(tmp_path / "proj", n_items=6, annotators=3)
    yield p
    p.close()


def test_items_with_one_annotation_come_first_then_ingest_order(project):
    first = assignment.next_item_for(project, "annotator1")
    assert first.item.position == 1
    assignment.submit(project, "annotator1", first.item.id, submission())
    second = assignment.next_item_for(project, "annotator1")
    assert second.item.position == 2
    # annotator2 is sent to the half-done item 1 before anything else, then to item 2 (leased by annotator1)
    other = assignment.next_item_for(project, "annotator2")
    assert other.item.id == first.item.id


def test_open_item_comes_back_on_reload(project):
    a = assignment.next_item_for(project, "annotator1")
    again = assignment.next_item_for(project, "annotator1")
    assert again.item.id == a.item.id


def test_leases_reserve_until_they_expire(project):
    project.config.assignment.overlap = 1
    a = assignment.next_item_for(project, "annotator1")
    b = assignment.next_item_for(project, "annotator2")
    assert a.item.id != b.item.id  # overlap 1: a live lease fills the item
    with project.db.write() as conn:
        conn.execute(update(leases).values(expires_at=datetime.now(UTC) - timedelta(seconds=1)))
    c = assignment.next_item_for(project, "annotator3")
    assert c.item.id == a.item.id  # expired leases no longer count


def test_never_more_than_overlap_and_never_twice(project):
    item = assignment.next_item_for(project, "annotator1").item
    assignment.submit(project, "annotator1", item.id, submission())
    assignment.submit(project, "annotator2", item.id, submission())
    with pytest.raises(ItemFull):
        assignment.submit(project, "annotator3", item.id, submission())
    # annotator3 is never offered it
    offered = {assignment.next_item_for(project, "annotator3").item.id}
    assert item.id not in offered


def test_resubmission_keeps_history(project):
    item = assignment.next_item_for(project, "annotator1").item
    assignment.submit(project, "annotator1", item.id, submission("first"))
    assignment.submit(project, "annotator1", item.id, submission("second", move_forward="excluded"))
    current = assignment.my_annotation(project, "annotator1", item.id)
    assert current.revision == 2 and current.scene_description == "second: scene"
    history = assignment.revisions_of(project, "annotator1", item.id)
    assert [r.scene_description for r in history] == ["first: scene", "second: scene"]
    assert history[0].ranking.top.value == "Move forward"
    assert history[1].ranking.top.value == "Move forward-right"
    assert assignment.progress_for(project, "annotator1").done == 1  # still one item, not two


def test_draft_survives_and_does_not_unsubmit(project):
    item = assignment.next_item_for(project, "annotator1").item
    assignment.save_draft(project, "annotator1", item.id, {"scene_description": "half typed"})
    assert assignment.next_item_for(project, "annotator1").draft == {"scene_description": "half typed"}
    assignment.submit(project, "annotator1", item.id, submission())
    reopened = assignment.open_item(project, "annotator1", item.id)
    assert reopened.draft is None  # submitting clears the draft
    assignment.save_draft(project, "annotator1", item.id, {"scene_description": "editing"})
    assert assignment.my_annotation(project, "annotator1", item.id).status.value == "submitted"


def test_skip_needs_reason_and_is_not_offered_again(project):
    item = assignment.next_item_for(project, "annotator1").item
    with pytest.raises(ValidationFailed):
        assignment.skip(project, "annotator1", item.id, "  ")
    assignment.skip(project, "annotator1", item.id, "image too dark")
    assert assignment.next_item_for(project, "annotator1").item.id != item.id
    assert assignment.my_annotation(project, "annotator1", item.id).skip_reason == "image too dark"


def test_previous_item_walks_back_through_my_history(project):
    done = []
    for _ in range(3):
        item = assignment.next_item_for(project, "annotator1").item
        assignment.submit(project, "annotator1", item.id, submission())
        done.append(item.id)
    assert assignment.previous_item_for(project, "annotator1") == done[-1]
    assert assignment.previous_item_for(project, "annotator1", done[-1]) == done[-2]
    assert assignment.previous_item_for(project, "annotator1", done[0]) is None
    assert assignment.previous_item_for(project, "annotator2") is None


def test_roles_are_checked_and_unknown_users_get_nothing(project):
    add_user(project, "boss", ["maintainer"], "pw")
    with pytest.raises(PermissionDenied):
        assignment.next_item_for(project, "boss")
    with pytest.raises(PermissionDenied):
        assignment.next_item_for(project, "nobody")
    item = assignment.next_item_for(project, "annotator1").item
    with pytest.raises(AssignmentError):
        assignment.open_item(project, "annotator2", item.id)  # never worked on it
    with pytest.raises(AssignmentError):
        assignment.submit(project, "annotator1", "no-such-item", submission())


def test_progress_counts_done_and_remaining(project):
    item = assignment.next_item_for(project, "annotator1").item
    assignment.submit(project, "annotator1", item.id, submission())
    progress = assignment.progress_for(project, "annotator1")
    assert (progress.done, progress.remaining) == (1, 5)


def _check_invariants(project: Project, overlap: int) -> Counter:
    with project.db.read() as conn:
        rows = conn.execute(
            select(annotations.c.item_id, annotations.c.annotator).where(annotations.c.status == "submitted")
        ).all()
    per_item = Counter(r.item_id for r in rows)
    assert max(per_item.values()) <= overlap
    assert len(rows) == len(set(rows))  # never two by one user
    return Counter(r.annotator for r in rows)


def _worker(root: str, name: str, operations: int, seed: int) -> int:
    """One annotator doing a random mix of open/draft/submit/skip; returns the number of successful submits."""
    rng = random.Random(seed)
    project = Project.open(Path(root))
    submitted = 0
    try:
        for _ in range(operations):
            work = assignment.next_item_for(project, name)
            if work is None:
                break
            roll = rng.random()
            try:
                if roll < 0.15:
                    assignment.save_draft(project, name, work.item.id, {"scene_description": "typing"})
                elif roll < 0.2:
                    assignment.skip(project, name, work.item.id, "blurry")
                else:
                    assignment.submit(project, name, work.item.id, submission(name))
                    submitted += 1
            except ItemFull:
                pass  # lease expired and the slot went to someone else: allowed, and nothing stored
    finally:
        project.close()
    return submitted


def test_invariants_under_threads(tmp_path):
    project = project_with_items(tmp_path / "proj", n_items=120, annotators=8)
    project.config.assignment.lease_minutes = 0.0001  # leases expire at once: maximum contention
    results: dict[str, int] = {}

    def run(k: int) -> None:
        results[f"annotator{k}"] = _worker(str(project.root), f"annotator{k}", 200, k)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(1, 9)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    per_annotator = _check_invariants(project, overlap=2)
    assert dict(per_annotator) == {k: v for k, v in results.items() if v}  # no lost submission
    project.close()


def test_invariants_under_processes(tmp_path):
    project = project_with_items(tmp_path / "proj", n_items=150, annotators=8)
    (project.root / "maction.toml").write_text(
        (project.root / "maction.toml").read_text().replace("lease_minutes = 30.0", "lease_minutes = 0.0001")
    )
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(8) as pool:
        counts = pool.starmap(
            _worker, [(str(project.root), f"annotator{k}", 200, k) for k in range(1, 9)], chunksize=1
        )
    per_annotator = _check_invariants(project, overlap=2)
    assert sum(per_annotator.values()) == sum(counts)  # every successful submit is stored
    assert sum(counts) > 100
    project.close()


def test_going_back_to_a_finished_item_never_blocks_its_second_annotator(project):
    first = assignment.next_item_for(project, "annotator1").item
    assignment.submit(project, "annotator1", first.id, submission())
    assignment.open_item(project, "annotator1", first.id)  # "Back"
    assignment.save_draft(project, "annotator1", first.id, {"scene_description": "edit"})
    with project.db.write() as conn:  # a lease left over from before the item was finished
        conn.execute(
            leases.insert().values(
                item_id=first.id, annotator="annotator1", expires_at=datetime.now(UTC) + timedelta(hours=1)
            )
        )
    # one submission + annotator1's lease would be 2 = overlap; but annotator1 has finished, so it still counts 1
    assert assignment.next_item_for(project, "annotator2").item.id == first.id


def test_holds_is_read_only_and_exact(project):
    work = assignment.next_item_for(project, "annotator1")
    assert assignment.holds(project, "annotator1", work.item.id)
    assert not assignment.holds(project, "annotator2", work.item.id)
    assert not assignment.holds(project, "annotator1", "bogus")
    with project.db.read() as conn:
        before = conn.execute(select(leases)).all()
    assignment.holds(project, "annotator2", "bogus")
    with project.db.read() as conn:
        assert conn.execute(select(leases)).all() == before


def test_back_order_follows_first_finish_not_later_edits(project):
    done = []
    for _ in range(3):
        item = assignment.next_item_for(project, "annotator1").item
        assignment.submit(project, "annotator1", item.id, submission())
        done.append(item.id)
    assignment.submit(project, "annotator1", done[0], submission("edited later"))
    assert assignment.previous_item_for(project, "annotator1") == done[-1]
    assert assignment.previous_item_for(project, "annotator1", done[1]) == done[0]
