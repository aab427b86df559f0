"""Annotation rows, their revision history, drafts and leases.

These functions expect to run inside a transaction opened by the caller (``Database.write()`` for changes),
so one assignment decision reads and writes under a single lock.
"""

from __future__ import annotations

import json
from datetime import datetime
from typing import Any

from sqlalchemy import Connection, and_, case, delete, exists, func, insert, literal, select, update

from curation.storage.database import upsert
from curation.storage.tables import annotation_revisions, items, leases
from curation.storage.tables import annotations as annotation_table
from schemas.annotation import PROTOCOL_VERSION, Annotation, AnnotationInput, AnnotationStatus, SceneAttributes

SUBMITTED = AnnotationStatus.SUBMITTED.value
SKIPPED = AnnotationStatus.SKIPPED.value
DRAFT = AnnotationStatus.DRAFT.value


def _json_or_none(value: Any) -> str | None:
    return None if value is None else json.dumps(value, ensure_ascii=False)


def payload_values(data: AnnotationInput) -> dict[str, Any]:
    """Column values for the annotation content (texts, judgements, ranking, attributes, flags)."""
    dumped = data.model_dump(mode="json")
    attributes = dumped["attributes"]
    return {
        "scene_description": data.scene_description,
        "motion_prediction": data.motion_prediction,
        "judgements_json": _json_or_none(dumped["judgements"]),
        "tie_order_json": _json_or_none(dumped["tie_order"]),
        "ranking_json": _json_or_none(dumped["ranking"]),
        **{k: attributes[k] for k in SceneAttributes.model_fields},
        "unsure": data.unsure,
        "comment": data.comment,
        "override_reason": data.override_reason,
    }


def row_to_annotation(row: Any) -> Annotation:
    attributes = {k: getattr(row, k) for k in SceneAttributes.model_fields}
    return Annotation(
        id=row.id,
        item_id=row.item_id,
        annotator=row.annotator,
        status=row.status,
        revision=row.revision,
        scene_description=row.scene_description,
        motion_prediction=row.motion_prediction,
        judgements=json.loads(row.judgements_json) if row.judgements_json else None,
        tie_order=json.loads(row.tie_order_json) if row.tie_order_json else None,
        ranking=json.loads(row.ranking_json) if row.ranking_json else None,
        attributes=SceneAttributes.model_validate(attributes),
        unsure=bool(row.unsure),
        comment=row.comment,
        override_reason=row.override_reason,
        skip_reason=row.skip_reason,
        active_seconds=row.active_seconds,
        started_at=row.started_at,
        submitted_at=row.submitted_at,
        updated_at=row.updated_at,
        protocol_version=row.protocol_version,
        origin=row.origin,
    )


def get_row(conn: Connection, item_id: str, annotator: str) -> Any:
    return conn.execute(
        select(annotation_table).where(
            annotation_table.c.item_id == item_id, annotation_table.c.annotator == annotator
        )
    ).first()


def get_annotation(conn: Connection, item_id: str, annotator: str) -> Annotation | None:
    row = get_row(conn, item_id, annotator)
    return row_to_annotation(row) if row else None


def get_draft(conn: Connection, item_id: str, annotator: str) -> dict[str, Any] | None:
    row = conn.execute(
        select(annotation_table.c.draft_json).where(
            annotation_table.c.item_id == item_id, annotation_table.c.annotator == annotator
        )
    ).first()
    return json.loads(row.draft_json) if row and row.draft_json else None


def lock_item(conn: Connection, item_id: str) -> bool:
    """Lock the item row until the transaction ends (PostgreSQL ``FOR UPDATE``; SQLite already holds the
    database write lock). Returns whether the item exists."""
    return conn.execute(select(items.c.id).where(items.c.id == item_id).with_for_update()).first() is not None


def submitted_count(conn: Connection, item_id: str, *, excluding: str | None = None) -> int:
    query = select(func.count()).where(
        annotation_table.c.item_id == item_id, annotation_table.c.status == SUBMITTED
    )
    if excluding is not None:
        query = query.where(annotation_table.c.annotator != excluding)
    return conn.execute(query).scalar_one()


def open_item_of(conn: Connection, annotator: str, now: datetime) -> str | None:
    """The item this annotator is in the middle of: a live lease or a draft, not yet submitted or skipped."""
    finished = exists().where(
        annotation_table.c.item_id == leases.c.item_id,
        annotation_table.c.annotator == annotator,
        annotation_table.c.status.in_([SUBMITTED, SKIPPED]),
    )
    row = conn.execute(
        select(leases.c.item_id)
        .join(items, items.c.id == leases.c.item_id)
        .where(leases.c.annotator == annotator, leases.c.expires_at > now, ~finished)
        .order_by(items.c.position)
        .limit(1)
    ).first()
    if row:
        return row.item_id
    row = conn.execute(
        select(annotation_table.c.item_id)
        .join(items, items.c.id == annotation_table.c.item_id)
        .where(annotation_table.c.annotator == annotator, annotation_table.c.status == DRAFT)
        .order_by(items.c.position)
        .limit(1)
    ).first()
    return row.item_id if row else None


def _submitted_counts() -> Any:
    """Subquery: item id → number of submitted annotations."""
    return (
        select(annotation_table.c.item_id, func.count().label("n"))
        .where(annotation_table.c.status == SUBMITTED)
        .group_by(annotation_table.c.item_id)
        .subquery()
    )


def _finished(item_column: Any, annotator: Any) -> Any:
    """EXISTS: ``annotator`` has submitted or skipped the item in ``item_column``."""
    return exists().where(
        annotation_table.c.item_id == item_column,
        annotation_table.c.annotator == annotator,
        annotation_table.c.status.in_([SUBMITTED, SKIPPED]),
    )


def find_next_item_id(conn: Connection, annotator: str, overlap: int, now: datetime) -> str | None:
    """SPEC §2 ordering: not yet done or skipped by this annotator, submitted + other live leases below
    ``overlap``; items that already have a submitted annotation first, then ingest order."""
    submitted = _submitted_counts()
    finished_by_holder = _finished(leases.c.item_id, leases.c.annotator)
    leased = (  # other people's live leases on items they have not finished (a finished one already counts)
        select(leases.c.item_id, func.count().label("n"))
        .where(leases.c.annotator != annotator, leases.c.expires_at > now, ~finished_by_holder)
        .group_by(leases.c.item_id)
        .subquery()
    )
    mine = _finished(items.c.id, annotator)
    n_submitted = func.coalesce(submitted.c.n, 0)
    query = (
        select(items.c.id)
        .outerjoin(submitted, submitted.c.item_id == items.c.id)
        .outerjoin(leased, leased.c.item_id == items.c.id)
        .where(~mine, n_submitted + func.coalesce(leased.c.n, 0) < overlap)
        .order_by(case((n_submitted > 0, 0), else_=1), items.c.position)
        .limit(1)
    )
    row = conn.execute(query).first()
    return row.id if row else None


def remaining_for(conn: Connection, annotator: str, overlap: int) -> int:
    """Items this annotator could still be given (ignoring leases, which come and go)."""
    submitted = _submitted_counts()
    mine = _finished(items.c.id, annotator)
    query = (
        select(func.count())
        .select_from(items)
        .outerjoin(submitted, submitted.c.item_id == items.c.id)
        .where(~mine, func.coalesce(submitted.c.n, 0) < overlap)
    )
    return conn.execute(query).scalar_one()


def put_lease(conn: Connection, item_id: str, annotator: str, expires_at: datetime) -> None:
    upsert(
        conn,
        leases,
        {"item_id": item_id, "annotator": annotator, "expires_at": expires_at},
        ["item_id", "annotator"],
        ["expires_at"],
    )


def drop_lease(conn: Connection, item_id: str, annotator: str) -> None:
    conn.execute(delete(leases).where(leases.c.item_id == item_id, leases.c.annotator == annotator))


def drop_expired_leases(conn: Connection, now: datetime) -> None:
    conn.execute(delete(leases).where(leases.c.expires_at <= now))


def ensure_row(conn: Connection, item_id: str, annotator: str, now: datetime) -> Any:
    """The annotation row for (item, annotator), created as an empty draft when missing."""
    row = get_row(conn, item_id, annotator)
    if row is None:
        conn.execute(
            insert(annotation_table).values(
                item_id=item_id,
                annotator=annotator,
                status=DRAFT,
                revision=0,
                scene_description="",
                motion_prediction="",
                unsure=False,
                comment="",
                override_reason="",
                skip_reason="",
                started_at=now,
                updated_at=now,
                protocol_version=PROTOCOL_VERSION,
                origin="app",
            )
        )
        row = get_row(conn, item_id, annotator)
    return row


def set_draft(conn: Connection, annotation_id: int, draft: dict[str, Any] | None, now: datetime) -> None:
    conn.execute(
        update(annotation_table)
        .where(annotation_table.c.id == annotation_id)
        .values(draft_json=_json_or_none(draft), updated_at=now)
    )


def write_submission(
    conn: Connection,
    annotation_id: int,
    data: AnnotationInput,
    *,
    status: str,
    revision: int,
    now: datetime,
    submitted_at: datetime | None,
    skip_reason: str = "",
    origin: str = "app",
    started_at: datetime | None = None,
) -> None:
    values = payload_values(data) | {
        "status": status,
        "revision": revision,
        "skip_reason": skip_reason,
        "draft_json": None,
        "active_seconds": data.active_seconds,
        "submitted_at": submitted_at,
        "updated_at": now,
        "protocol_version": PROTOCOL_VERSION,
        "origin": origin,
    }
    if started_at is not None:
        values["started_at"] = started_at
    conn.execute(update(annotation_table).where(annotation_table.c.id == annotation_id).values(**values))


def record_revision(conn: Connection, annotation: Annotation, now: datetime) -> None:
    conn.execute(
        insert(annotation_revisions).values(
            annotation_id=annotation.id,
            revision=annotation.revision,
            status=annotation.status.value,
            snapshot_json=annotation.model_dump_json(),
            recorded_at=now,
        )
    )


def list_revisions(conn: Connection, annotation_id: int) -> list[Annotation]:
    rows = conn.execute(
        select(annotation_revisions.c.snapshot_json)
        .where(annotation_revisions.c.annotation_id == annotation_id)
        .order_by(annotation_revisions.c.revision)
    )
    return [Annotation.model_validate_json(r.snapshot_json) for r in rows]


def history_of(conn: Connection, annotator: str, limit: int = 200) -> list[tuple[str, str]]:
    """(item id, status) of this annotator's finished annotations, most recently *first finished* first —
    so editing an earlier item (drafts, re-submissions) never reshuffles the "back" order."""
    first_finished = (
        select(func.min(annotation_revisions.c.recorded_at))
        .where(annotation_revisions.c.annotation_id == annotation_table.c.id)
        .scalar_subquery()
    )
    rows = conn.execute(
        select(annotation_table.c.item_id, annotation_table.c.status)
        .where(annotation_table.c.annotator == annotator, annotation_table.c.status.in_([SUBMITTED, SKIPPED]))
        .order_by(first_finished.desc(), annotation_table.c.id.desc())
        .limit(limit)
    )
    return [(r.item_id, r.status) for r in rows]


def holds(conn: Connection, item_id: str, annotator: str, now: datetime) -> bool:
    """Whether the annotator may work on the item: they have an annotation row of it or a live lease."""
    if get_row(conn, item_id, annotator) is not None:
        return True
    return (
        conn.execute(
            select(leases.c.item_id).where(
                leases.c.item_id == item_id, leases.c.annotator == annotator, leases.c.expires_at > now
            )
        ).first()
        is not None
    )


def count_done(conn: Connection, annotator: str) -> int:
    return conn.execute(
        select(func.count()).where(
            annotation_table.c.annotator == annotator, annotation_table.c.status == SUBMITTED
        )
    ).scalar_one()


def submitted_annotations(conn: Connection) -> list[Annotation]:
    """All submitted annotations in submission order (for agreement and consensus — never for annotators)."""
    rows = conn.execute(
        select(annotation_table)
        .where(annotation_table.c.status == SUBMITTED)
        .order_by(annotation_table.c.item_id, annotation_table.c.submitted_at, annotation_table.c.id)
    )
    return [row_to_annotation(r) for r in rows]


def status_counts(conn: Connection) -> dict[str, Any]:
    """Counts for ``maction status``: by status, items by number of submitted annotations, per annotator."""
    by_status = {
        r.status: r.n
        for r in conn.execute(
            select(annotation_table.c.status, func.count().label("n")).group_by(annotation_table.c.status)
        )
    }
    per_item = (
        select(items.c.id, func.count(annotation_table.c.id).label("n"))
        .outerjoin(
            annotation_table,
            and_(annotation_table.c.item_id == items.c.id, annotation_table.c.status == SUBMITTED),
        )
        .group_by(items.c.id)
        .subquery()
    )
    bucket = case((per_item.c.n >= 2, literal("2")), (per_item.c.n == 1, literal("1")), else_=literal("0"))
    by_count = {"0": 0, "1": 0, "2": 0}
    for r in conn.execute(select(bucket.label("b"), func.count().label("n")).group_by(bucket)):
        by_count[r.b] = r.n
    annotators = {
        r.annotator: r.n
        for r in conn.execute(
            select(annotation_table.c.annotator, func.count().label("n"))
            .where(annotation_table.c.status == SUBMITTED)
            .group_by(annotation_table.c.annotator)
            .order_by(annotation_table.c.annotator)
        )
    }
    return {"by_status": by_status, "by_count": by_count, "annotators": annotators}
