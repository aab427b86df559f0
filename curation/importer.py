"""Bulk import of existing annotations (JSONL), validated exactly like a submission from the app.

Each line is applied inside its own savepoint: a bad line is reported with its number and leaves nothing
behind, while good lines are stored. Importing the same content again changes nothing ("unchanged").
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from curation.assignment import build_submission, submit
from curation.errors import CurationError, ValidationFailed
from curation.project import Project
from curation.storage import annotations as rows
from curation.storage import items as item_rows
from curation.users import ensure_annotator
from schemas.annotation import SCENE_ATTRIBUTE_NAMES, Submission

_BATCH = 100
_CONTENT_KEYS = {
    "scene_description",
    "motion_prediction",
    "judgements",
    "tie_order",
    "ranking",
    "unsure",
    "comment",
    "override_reason",
    "active_seconds",
}


@dataclass
class ImportReport:
    imported: int = 0
    unchanged: int = 0
    errors: list[tuple[int, str]] = field(default_factory=list)  # (line number, message)

    def summary(self) -> str:
        return f"imported {self.imported}, unchanged {self.unchanged}, failed {len(self.errors)}"


def _submission_from(record: dict[str, Any]) -> Submission:
    data = {k: record[k] for k in _CONTENT_KEYS if k in record}
    attributes = dict(record.get("attributes") or {})
    attributes.update({k: record[k] for k in SCENE_ATTRIBUTE_NAMES if record.get(k) not in (None, "")})
    data["attributes"] = attributes
    if isinstance(data.get("ranking"), str):
        from schemas.ranking import parse_ranking

        parsed = parse_ranking(data["ranking"])
        if parsed.issues:
            raise ValidationFailed(f"ranking: {'; '.join(parsed.issues)}")
        data["ranking"] = list(parsed.actions)
    return build_submission(data)


def resolve_item_id(conn: Any, record: dict[str, Any]) -> str:
    """The item a line means, by its ``id`` or its (unique) original ``file_name``."""
    if record.get("id"):
        item = item_rows.get_item(conn, str(record["id"]))
        if item is None:
            raise ValidationFailed(f"no item with id {record['id']!r}")
        return item.id
    name = record.get("file_name")
    if not name:
        raise ValidationFailed("each line needs the item's 'id' or 'file_name'")
    matches = item_rows.find_by_file_name(conn, str(name))
    if not matches:
        raise ValidationFailed(f"no item with file_name {name!r} (ingest the image first)")
    if len(matches) > 1:
        raise ValidationFailed(f"file_name {name!r} matches {len(matches)} items; give the item 'id' instead")
    return matches[0].id


def _same_content(existing: Any, submission: Submission) -> bool:
    if existing is None or existing.status.value != rows.SUBMITTED:
        return False
    keep = set(Submission.model_fields) - {"active_seconds"}
    return existing.model_dump(include=keep, mode="json") == submission.model_dump(include=keep, mode="json")


def _import_line(project: Project, conn: Any, record: Any) -> bool:
    """Apply one line; True if stored, False if identical content was already there."""
    if not isinstance(record, dict):
        raise ValidationFailed("expected a JSON object")
    annotator = str(record.get("annotator") or "").strip()
    if not annotator:
        raise ValidationFailed("missing 'annotator'")
    submission = _submission_from(record)
    item_id = resolve_item_id(conn, record)
    ensure_annotator(conn, annotator)
    if _same_content(rows.get_annotation(conn, item_id, annotator), submission):
        return False
    submit(project, annotator, item_id, submission, origin="import", conn=conn)
    return True


def import_annotations(
    project: Project, path: Path, *, progress: Callable[[int, int], None] | None = None
) -> ImportReport:
    try:
        lines = Path(path).read_text(encoding="utf-8-sig").splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise CurationError(f"cannot read {path}: {e}") from e
    report = ImportReport()
    numbered = [(n, line) for n, line in enumerate(lines, start=1) if line.strip()]
    for start in range(0, len(numbered), _BATCH):
        with project.db.write() as conn:
            for number, line in numbered[start : start + _BATCH]:
                try:
                    record = json.loads(line)
                except json.JSONDecodeError as e:
                    report.errors.append((number, f"invalid JSON: {e.msg}"))
                    continue
                savepoint = conn.begin_nested()
                try:
                    stored = _import_line(project, conn, record)
                except CurationError as e:
                    savepoint.rollback()
                    report.errors.append((number, str(e)))
                    continue
                savepoint.commit()
                if stored:
                    report.imported += 1
                else:
                    report.unchanged += 1
        if progress:
            progress(min(start + _BATCH, len(numbered)), len(numbered))
    return report
