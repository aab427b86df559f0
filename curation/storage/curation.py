"""Rows produced by curation: consensus results, human decisions (append-only), difficulty tags, splits."""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from datetime import datetime
from typing import Any

from sqlalchemy import Connection, delete, func, insert, select

from curation.storage.database import upsert
from curation.storage.tables import consensus_results, decisions, difficulty_tags, splits


def _dumps(value: Any) -> str:
    return json.dumps(value, ensure_ascii=False)


# ------------------------------------------------------------------------------------------------ consensus
def put_consensus(conn: Connection, item_id: str, values: Mapping[str, Any], now: datetime) -> None:
    """Store (or replace) the computed consensus of an item. Human decisions live elsewhere and are untouched."""
    row = {
        "item_id": item_id,
        "tier": values["tier"],
        "ranking_json": _dumps(values["ranking"]) if values.get("ranking") else None,
        "reasons_json": _dumps(values.get("reasons", [])),
        "scene_description": values.get("scene_description", ""),
        "motion_prediction": values.get("motion_prediction", ""),
        "attributes_json": _dumps(values.get("attributes", {})),
        "provenance_json": _dumps(values.get("provenance", {})),
        "sources_json": _dumps(values.get("sources", [])),
        "computed_at": now,
    }
    upsert(conn, consensus_results, row, ["item_id"], [k for k in row if k != "item_id"])


def _consensus_row(row: Any) -> dict[str, Any]:
    return {
        "item": row.item_id,
        "tier": row.tier,
        "ranking": json.loads(row.ranking_json) if row.ranking_json else [],
        "reasons": json.loads(row.reasons_json),
        "scene_description": row.scene_description,
        "motion_prediction": row.motion_prediction,
        "attributes": json.loads(row.attributes_json),
        "provenance": json.loads(row.provenance_json),
        "sources": [tuple(s) for s in json.loads(row.sources_json)],
        "computed_at": row.computed_at,
    }


def get_consensus(conn: Connection, item_id: str) -> dict[str, Any] | None:
    row = conn.execute(select(consensus_results).where(consensus_results.c.item_id == item_id)).first()
    return _consensus_row(row) if row else None


def list_consensus(conn: Connection) -> dict[str, dict[str, Any]]:
    return {r.item_id: _consensus_row(r) for r in conn.execute(select(consensus_results))}


def drop_consensus(conn: Connection, item_ids: Iterable[str]) -> None:
    ids = list(item_ids)
    if ids:
        conn.execute(delete(consensus_results).where(consensus_results.c.item_id.in_(ids)))


# ------------------------------------------------------------------------------------------------ decisions
def add_decision(conn: Connection, item_id: str, values: Mapping[str, Any], now: datetime) -> int:
    result = conn.execute(
        insert(decisions).values(
            item_id=item_id,
            kind=values["kind"],
            ranking_json=_dumps(values["ranking"]),
            scene_description=values.get("scene_description", ""),
            motion_prediction=values.get("motion_prediction", ""),
            attributes_json=_dumps(values.get("attributes", {})),
            reason=values["reason"],
            decided_by=values["decided_by"],
            decided_at=now,
        )
    )
    return int(result.inserted_primary_key[0])  # type: ignore[index]


def _decision_row(row: Any) -> dict[str, Any]:
    return {
        "id": row.id,
        "item": row.item_id,
        "kind": row.kind,
        "ranking": json.loads(row.ranking_json),
        "scene_description": row.scene_description,
        "motion_prediction": row.motion_prediction,
        "attributes": json.loads(row.attributes_json),
        "reason": row.reason,
        "decided_by": row.decided_by,
        "decided_at": row.decided_at,
    }


def current_decisions(conn: Connection) -> dict[str, dict[str, Any]]:
    """The latest decision per item (earlier ones stay in the table as history)."""
    latest = select(func.max(decisions.c.id)).group_by(decisions.c.item_id).scalar_subquery()
    rows = conn.execute(select(decisions).where(decisions.c.id.in_(latest)))
    return {r.item_id: _decision_row(r) for r in rows}


def decision_history(conn: Connection, item_id: str) -> list[dict[str, Any]]:
    rows = conn.execute(select(decisions).where(decisions.c.item_id == item_id).order_by(decisions.c.id))
    return [_decision_row(r) for r in rows]


# ----------------------------------------------------------------------------------------------- difficulty
def put_difficulty(
    conn: Connection,
    item_id: str,
    level: str,
    factors: list[str],
    *,
    origin: str,
    now: datetime,
    set_by: str | None = None,
    reason: str = "",
) -> None:
    row = {
        "item_id": item_id,
        "level": level,
        "factors_json": _dumps(factors),
        "origin": origin,
        "set_by": set_by,
        "reason": reason,
        "set_at": now,
    }
    upsert(conn, difficulty_tags, row, ["item_id"], [k for k in row if k != "item_id"])


def list_difficulty(conn: Connection) -> dict[str, dict[str, Any]]:
    return {
        r.item_id: {
            "level": r.level,
            "factors": json.loads(r.factors_json),
            "origin": r.origin,
            "set_by": r.set_by,
            "reason": r.reason,
        }
        for r in conn.execute(select(difficulty_tags))
    }


# --------------------------------------------------------------------------------------------------- splits
def list_splits(conn: Connection) -> dict[str, str]:
    return {r.item_id: r.split for r in conn.execute(select(splits.c.item_id, splits.c.split))}


def put_splits(conn: Connection, assignment: Mapping[str, str], seed: int, now: datetime) -> None:
    if assignment:
        conn.execute(
            insert(splits),
            [{"item_id": i, "split": s, "seed": seed, "assigned_at": now} for i, s in assignment.items()],
        )


def clear_splits(conn: Connection) -> None:
    conn.execute(delete(splits))
