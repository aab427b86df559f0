"""Item rows: one per ingested image, identified by its content hash."""

from __future__ import annotations

import json
from collections.abc import Iterable
from datetime import UTC, datetime
from typing import Any

from sqlalchemy import Connection, func, insert, select

from curation.storage.tables import items
from schemas.annotation import Item


def row_to_item(row: Any) -> Item:
    return Item(
        id=row.id,
        sha256=row.sha256,
        file_name=row.file_name,
        media_path=row.media_path,
        width=row.width,
        height=row.height,
        source=row.source,
        sequence_id=row.sequence_id,
        frame_index=row.frame_index,
        environment=row.environment,
        metadata=json.loads(row.metadata_json or "{}"),
        ingested_at=row.ingested_at,
        position=row.position,
    )


def get_item(conn: Connection, item_id: str) -> Item | None:
    row = conn.execute(select(items).where(items.c.id == item_id)).first()
    return row_to_item(row) if row else None


def find_by_sha256(conn: Connection, sha256: str) -> Item | None:
    row = conn.execute(select(items).where(items.c.sha256 == sha256)).first()
    return row_to_item(row) if row else None


def find_by_file_name(conn: Connection, file_name: str) -> list[Item]:
    rows = conn.execute(select(items).where(items.c.file_name == file_name).order_by(items.c.position))
    return [row_to_item(r) for r in rows]


def known_hashes(conn: Connection) -> set[str]:
    return set(conn.execute(select(items.c.sha256)).scalars())


def insert_items(conn: Connection, new_items: Iterable[Item]) -> int:
    """Insert items after the current last position (call inside a write transaction)."""
    start = conn.execute(select(func.coalesce(func.max(items.c.position), 0))).scalar_one()
    rows = []
    now = datetime.now(UTC)
    for offset, item in enumerate(new_items, start=1):
        rows.append(
            {
                "id": item.id,
                "sha256": item.sha256,
                "file_name": item.file_name,
                "media_path": item.media_path,
                "width": item.width,
                "height": item.height,
                "source": item.source,
                "sequence_id": item.sequence_id,
                "frame_index": item.frame_index,
                "environment": item.environment.value if item.environment else None,
                "metadata_json": json.dumps(item.metadata, ensure_ascii=False, sort_keys=True),
                "ingested_at": item.ingested_at or now,
                "position": start + offset,
            }
        )
    if rows:
        conn.execute(insert(items), rows)
    return len(rows)


def count_items(conn: Connection) -> int:
    return conn.execute(select(func.count()).select_from(items)).scalar_one()


def list_items(conn: Connection) -> list[Item]:
    return [row_to_item(r) for r in conn.execute(select(items).order_by(items.c.position))]
