"""Ingest: validate image files, store them by content hash in ``media/``, record them as items.

One bad file never aborts the batch: each is reported with a reason. Re-running the same ingest is
idempotent (same content → duplicate, nothing changes). Media files are written before their database rows,
atomically, so a crash leaves at most an unreferenced media file that the next run reuses.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from curation.errors import IngestError
from curation.images import ImageInfo, ImageRejected, inspect_image
from curation.project import Project
from curation.storage import items as item_rows
from schemas.annotation import Environment, Item

IMAGE_EXTENSIONS = {".jpg", ".jpeg", ".png", ".webp", ".bmp", ".tif", ".tiff", ".gif"}
ITEM_ID_LENGTH = 16
_BATCH = 200
_KNOWN_COLUMNS = {"file_name", "source", "sequence_id", "frame_index", "environment"}


@dataclass
class IngestReport:
    ingested: list[Item] = field(default_factory=list)
    duplicates: list[tuple[str, str]] = field(default_factory=list)  # (path, id of the existing item)
    rejected: list[tuple[str, str]] = field(default_factory=list)  # (path, reason)
    ignored: list[str] = field(default_factory=list)  # non-image files met while walking folders

    def summary(self) -> str:
        line = f"ingested {len(self.ingested)}, duplicates {len(self.duplicates)}, rejected {len(self.rejected)}"
        if self.ignored:
            line += f" (ignored {len(self.ignored)} non-image files in folders)"
        return line

    def to_json(self) -> dict[str, Any]:
        return {
            "ingested": len(self.ingested),
            "duplicates": len(self.duplicates),
            "rejected": [{"path": p, "reason": r} for p, r in self.rejected],
            "ignored": len(self.ignored),
        }


@dataclass(frozen=True)
class Candidate:
    path: Path
    key: str  # path relative to the folder it was found in (or the base name), for metadata matching
    explicit: bool  # named on the command line rather than found in a folder


def collect_candidates(paths: Iterable[Path]) -> Iterator[Candidate]:
    """Files named directly, and image files found recursively in folders (sorted, hidden entries skipped)."""
    for path in paths:
        path = Path(path)
        if path.is_dir():
            for dirpath, dirnames, filenames in os.walk(path):
                dirnames[:] = sorted(d for d in dirnames if not d.startswith("."))
                for name in sorted(filenames):
                    if name.startswith("."):
                        continue
                    file = Path(dirpath) / name
                    yield Candidate(file, file.relative_to(path).as_posix(), explicit=False)
        else:
            yield Candidate(path, path.name, explicit=True)


def load_metadata(path: Path) -> dict[str, dict[str, Any]]:
    """Rows keyed by ``file_name`` from a CSV (header row) or JSONL file."""
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as e:
        raise IngestError(f"cannot read metadata file {path}: {e}") from e
    rows: list[dict[str, Any]] = []
    if path.suffix.lower() in {".jsonl", ".ndjson"}:
        for number, line in enumerate(text.splitlines(), start=1):
            if not line.strip():
                continue
            try:
                row = json.loads(line)
            except json.JSONDecodeError as e:
                raise IngestError(f"{path}:{number}: invalid JSON: {e.msg}") from e
            if not isinstance(row, dict):
                raise IngestError(f"{path}:{number}: expected a JSON object")
            rows.append(row)
    else:
        reader = csv.DictReader(text.splitlines())
        if not reader.fieldnames or "file_name" not in reader.fieldnames:
            raise IngestError(f"{path}: the metadata needs a 'file_name' column")
        rows = [dict(r) for r in reader]
    by_name: dict[str, dict[str, Any]] = {}
    for number, row in enumerate(rows, start=2):
        name = str(row.get("file_name") or "").strip()
        if not name:
            raise IngestError(f"{path}: row {number} has no file_name")
        if name in by_name:
            raise IngestError(f"{path}: file_name {name!r} appears twice")
        by_name[name] = row
    return by_name


def _item_from(
    info: ImageInfo, candidate: Candidate, meta: dict[str, Any] | None, default_source: str | None
) -> Item:
    meta = dict(meta or {})
    extra = {k: v for k, v in meta.items() if k not in _KNOWN_COLUMNS and v not in (None, "")}
    frame = meta.get("frame_index")
    environment = meta.get("environment") or None
    try:
        return Item(
            id=info.sha256[:ITEM_ID_LENGTH],
            sha256=info.sha256,
            file_name=candidate.path.name,
            media_path=f"{info.sha256[:2]}/{info.sha256}{info.extension}",
            width=info.width,
            height=info.height,
            source=(meta.get("source") or default_source) or None,
            sequence_id=str(meta["sequence_id"]) if meta.get("sequence_id") not in (None, "") else None,
            frame_index=int(frame) if frame not in (None, "") else None,
            environment=Environment(str(environment).strip().lower()) if environment else None,
            metadata=extra,
        )
    except (ValueError, ValidationError) as e:
        raise ImageRejected(f"metadata: {str(e).splitlines()[0]}") from e


def _store_media(project: Project, source: Path, item: Item) -> None:
    target = project.media_dir / item.media_path
    if target.exists():
        return
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    try:
        shutil.copyfile(source, tmp)
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)


def ingest(
    project: Project,
    paths: Iterable[Path],
    *,
    metadata: Path | None = None,
    source: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> IngestReport:
    """Ingest files and folders. ``progress(done, total)`` is called as files are processed."""
    meta_rows = load_metadata(Path(metadata)) if metadata else {}
    candidates = list(collect_candidates(paths))
    report = IngestReport()
    with project.db.read() as conn:
        known = item_rows.known_hashes(conn)
    batch_hashes: dict[str, str] = {}
    pending: list[Item] = []
    max_pixels = project.config.images.max_pixels

    def flush() -> None:
        if not pending:
            return
        with project.db.write() as conn:
            fresh = [i for i in pending if item_rows.find_by_sha256(conn, i.sha256) is None]
            item_rows.insert_items(conn, fresh)
        report.ingested.extend(fresh)
        for item in pending:
            if item not in fresh:
                report.duplicates.append((item.file_name, item.id))
        pending.clear()

    for done, candidate in enumerate(candidates, start=1):
        shown = str(candidate.path)
        if not candidate.explicit and candidate.path.suffix.lower() not in IMAGE_EXTENSIONS:
            report.ignored.append(shown)
        else:
            try:
                info = inspect_image(candidate.path, max_pixels=max_pixels)
                if info.sha256 in known or info.sha256 in batch_hashes:
                    report.duplicates.append((shown, info.sha256[:ITEM_ID_LENGTH]))
                else:
                    meta = meta_rows.get(candidate.key) or meta_rows.get(candidate.path.name)
                    item = _item_from(info, candidate, meta, source)
                    _store_media(project, candidate.path, item)
                    batch_hashes[info.sha256] = shown
                    pending.append(item)
            except ImageRejected as e:
                report.rejected.append((shown, str(e)))
            except OSError as e:
                report.rejected.append((shown, f"unreadable: {e.strerror or e}"))
        if len(pending) >= _BATCH:
            flush()
        if progress:
            progress(done, len(candidates))
    flush()
    return report
