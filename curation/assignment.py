"""Dual assignment: which item an annotator works on next, drafts, submissions, skips and going back.

Invariants, under any concurrency: an item never gets more than ``overlap`` submitted annotations, one user
never holds two annotations of one item (a unique constraint), and a submission is never lost. Every
operation checks the user's role itself and only ever returns the caller's own annotation (blindness).
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import UTC, datetime, timedelta
from typing import Any

from pydantic import ValidationError

from curation.errors import AssignmentError, ItemFull, PermissionDenied, ValidationFailed
from curation.project import Project
from curation.storage import annotations as rows
from curation.storage import items as item_rows
from curation.storage import users as user_rows
from schemas.annotation import Annotation, AnnotationStatus, Item, Role, Submission, User
from schemas.ranking import full_tie_order


@dataclass(frozen=True)
class Progress:
    done: int
    remaining: int


@dataclass(frozen=True)
class WorkItem:
    """An item opened for one annotator: the item, their own annotation (if any) and their draft (if any)."""

    item: Item
    annotation: Annotation | None
    draft: dict[str, Any] | None


def _now() -> datetime:
    return datetime.now(UTC)


def _annotator(project: Project, user: User | str, conn: Any = None) -> str:
    """The user's name, after checking server-side that they are an active annotator (fail closed)."""
    name = user if isinstance(user, str) else user.name
    if conn is None:
        with project.db.read() as c:
            current = user_rows.get_user(c, name)
    else:
        current = user_rows.get_user(conn, name)
    if current is None or Role.ANNOTATOR not in current.roles:
        raise PermissionDenied(f"{name!r} is not an annotator")
    return name


def _lock_for(project: Project, conn: Any, user: User | str, item_id: str) -> str:
    """Check the annotator, then lock the item for this transaction; returns the annotator's name."""
    name = _annotator(project, user, conn)
    if not rows.lock_item(conn, item_id):
        raise AssignmentError(f"no item {item_id!r}")
    return name


def _lease_until(project: Project, now: datetime) -> datetime:
    return now + timedelta(minutes=project.config.assignment.lease_minutes)


def _work_item(conn: Any, item_id: str, annotator: str) -> WorkItem:
    item = item_rows.get_item(conn, item_id)
    if item is None:
        raise AssignmentError(f"no item {item_id!r}")
    return WorkItem(item, rows.get_annotation(conn, item_id, annotator), rows.get_draft(conn, item_id, annotator))


def next_item_for(project: Project, user: User | str) -> WorkItem | None:
    """The item this annotator should work on now, leased to them; None when nothing is left for them.

    An item they already have open (a live lease or an unsubmitted draft) comes back first, so a reload or a
    second tab never hands out a new item.
    """
    now = _now()
    with project.db.write() as conn:
        name = _annotator(project, user, conn)
        item_id = rows.open_item_of(conn, name, now)
        if item_id is None:
            item_id = rows.find_next_item_id(conn, name, project.config.assignment.overlap, now)
        if item_id is None:
            return None
        rows.lock_item(conn, item_id)
        rows.put_lease(conn, item_id, name, _lease_until(project, now))
        return _work_item(conn, item_id, name)


def open_item(project: Project, user: User | str, item_id: str) -> WorkItem:
    """Open one of the annotator's own items again (e.g. "back to my previous item"). Renews the lease."""
    now = _now()
    with project.db.write() as conn:
        name = _lock_for(project, conn, user, item_id)
        own = rows.get_row(conn, item_id, name)
        if own is None:
            raise AssignmentError("you can only reopen items you have worked on")
        if own.status == rows.DRAFT:  # a finished item already counts; a lease would only block others
            rows.put_lease(conn, item_id, name, _lease_until(project, now))
        return _work_item(conn, item_id, name)


def holds(project: Project, user: User | str, item_id: str) -> bool:
    """Read-only: whether this annotator may work on the item (their own annotation or a live lease)."""
    with project.db.read() as conn:
        name = _annotator(project, user, conn)
        return rows.holds(conn, item_id, name, _now())


def save_draft(project: Project, user: User | str, item_id: str, draft: dict[str, Any]) -> datetime:
    """Keep the unsaved form state (any JSON-able dict). Returns the commit time. Renews the lease."""
    now = _now()
    with project.db.write() as conn:
        name = _lock_for(project, conn, user, item_id)
        row = rows.get_row(conn, item_id, name)
        if row is None and rows.submitted_count(conn, item_id) >= project.config.assignment.overlap:
            raise ItemFull("this item already has all its annotations; open the next one")
        row = rows.ensure_row(conn, item_id, name, now)
        rows.set_draft(conn, row.id, draft, now)
        if row.status == rows.DRAFT:
            rows.put_lease(conn, item_id, name, _lease_until(project, now))
    return now


def _with_project_tie_order(project: Project, submission: Submission) -> Submission:
    if submission.judgements is None:
        return submission
    order = full_tie_order(submission.tie_order, project.config.protocol.traffic_side)
    if submission.tie_order == order:
        return submission
    try:
        return Submission.model_validate(submission.model_dump() | {"tie_order": order})
    except ValidationError as e:
        raise ValidationFailed(validation_message(e)) from e


def validation_message(error: ValidationError) -> str:
    """One line from a pydantic error: the first problem, with where it is."""
    first = error.errors()[0]
    where = ".".join(str(p) for p in first["loc"])
    message = str(first["msg"]).removeprefix("Value error, ")
    return f"{where}: {message}" if where else message


def build_submission(data: dict[str, Any]) -> Submission:
    """Validate a submission from plain data (the app's form or an import line)."""
    try:
        return Submission.model_validate(data)
    except ValidationError as e:
        raise ValidationFailed(validation_message(e)) from e


def submit(
    project: Project,
    user: User | str,
    item_id: str,
    submission: Submission,
    *,
    origin: str = "app",
    started_at: datetime | None = None,
    conn: Any = None,
) -> Annotation:
    """Store a submitted annotation (a re-submission becomes a new revision; earlier ones are kept)."""
    submission = _with_project_tie_order(project, submission)
    if conn is not None:
        return _submit_in(project, conn, user, item_id, submission, origin, started_at)
    with project.db.write() as c:
        return _submit_in(project, c, user, item_id, submission, origin, started_at)


def _submit_in(
    project: Project,
    conn: Any,
    user: User | str,
    item_id: str,
    submission: Submission,
    origin: str,
    started_at: datetime | None,
) -> Annotation:
    now = _now()
    name = _lock_for(project, conn, user, item_id)
    row = rows.get_row(conn, item_id, name)
    already_submitted = row is not None and row.status == rows.SUBMITTED
    if not already_submitted and rows.submitted_count(conn, item_id) >= project.config.assignment.overlap:
        raise ItemFull(f"item {item_id} already has {project.config.assignment.overlap} submitted annotations")
    row = rows.ensure_row(conn, item_id, name, now)
    return _finish(
        conn,
        row,
        submission,
        now,
        status=rows.SUBMITTED,
        submitted_at=row.submitted_at if already_submitted else now,
        origin=origin,
        started_at=started_at,
    )


def _finish(conn: Any, row: Any, data: Any, now: datetime, **values: Any) -> Annotation:
    """Write a submission or skip as the row's next revision, release the lease, keep the revision history."""
    rows.write_submission(conn, row.id, data, revision=row.revision + 1, now=now, **values)
    rows.drop_lease(conn, row.item_id, row.annotator)
    stored = rows.get_annotation(conn, row.item_id, row.annotator)
    assert stored is not None
    rows.record_revision(conn, stored, now)
    return stored


def skip(project: Project, user: User | str, item_id: str, reason: str) -> Annotation:
    """Mark an item as skipped by this annotator (e.g. a bad image), with the reason. It is not offered again."""
    reason = reason.strip()
    if not reason:
        raise ValidationFailed("skipping needs a reason (e.g. 'image too dark')")
    now = _now()
    with project.db.write() as conn:
        name = _lock_for(project, conn, user, item_id)
        row = rows.get_row(conn, item_id, name)
        if row is not None and row.status == rows.SUBMITTED:
            raise AssignmentError("this item is already submitted; edit it instead of skipping it")
        row = rows.ensure_row(conn, item_id, name, now)
        current = rows.row_to_annotation(row)
        return _finish(conn, row, current, now, status=rows.SKIPPED, submitted_at=None, skip_reason=reason)


def previous_item_for(project: Project, user: User | str, current_item_id: str | None = None) -> str | None:
    """The annotator's own finished item before ``current_item_id`` (or their latest one), for "Back"."""
    with project.db.read() as conn:
        name = _annotator(project, user, conn)
        history = [item_id for item_id, _status in rows.history_of(conn, name)]
    if not history:
        return None
    if current_item_id in history:
        index = history.index(current_item_id) + 1
        return history[index] if index < len(history) else None
    return history[0]


def my_annotation(project: Project, user: User | str, item_id: str) -> Annotation | None:
    """The caller's own annotation of an item — the only annotation an annotator can ever read."""
    with project.db.read() as conn:
        name = _annotator(project, user, conn)
        return rows.get_annotation(conn, item_id, name)


def revisions_of(project: Project, user: User | str, item_id: str) -> list[Annotation]:
    with project.db.read() as conn:
        name = _annotator(project, user, conn)
        row = rows.get_row(conn, item_id, name)
        return rows.list_revisions(conn, row.id) if row else []


def progress_for(project: Project, user: User | str) -> Progress:
    with project.db.read() as conn:
        name = _annotator(project, user, conn)
        return Progress(
            done=rows.count_done(conn, name),
            remaining=rows.remaining_for(conn, name, project.config.assignment.overlap),
        )


def release(project: Project, user: User | str, item_id: str) -> None:
    """Give an open item back (logout): drop the lease, keep any draft."""
    with project.db.write() as conn:
        name = _annotator(project, user, conn)
        rows.drop_lease(conn, item_id, name)


__all__ = [
    "AnnotationStatus",
    "Progress",
    "WorkItem",
    "build_submission",
    "holds",
    "my_annotation",
    "next_item_for",
    "open_item",
    "previous_item_for",
    "progress_for",
    "release",
    "revisions_of",
    "save_draft",
    "skip",
    "submit",
    "validation_message",
]
