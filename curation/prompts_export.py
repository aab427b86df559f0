"""``maction prompts``: per-sample prompts for querying a baseline model, from an exported dataset."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from curation.errors import CurationError
from curation.prompts import build_prompt_messages, conversation_questions


class PromptsError(CurationError):
    """The export cannot be turned into prompts (no such split, not an export)."""


def write_prompts(
    out: Path,
    *,
    split: str = "test",
    style: str = "zero-shot",
    system_variant: str | None = None,
    output: Path | None = None,
    questions: tuple[str, str, str] | None = None,
) -> tuple[Path, int]:
    """Write ``{"id", "image", "messages"}`` JSONL for one split of an export; returns (path, count).

    ``image`` is the sample's image file, relative to the JSONL file (images are extracted next to it from
    the parquet shards, so the prompts work without the VILA export).
    """
    import pyarrow.parquet as pq

    files = sorted((Path(out) / "data").glob(f"{split}-*.parquet"))
    if not files:
        raise PromptsError(f"{out} has no {split} split (expected data/{split}-*.parquet from `maction export`)")
    target = Path(output) if output else Path(out) / "prompts" / f"{split}-{style}.jsonl"
    images_dir = target.parent / "images"
    images_dir.mkdir(parents=True, exist_ok=True)
    try:
        base = build_prompt_messages(style, questions or conversation_questions(None), system_variant)
    except ValueError as e:
        raise PromptsError(str(e)) from e
    lines: list[str] = []
    for file in files:
        for row in pq.read_table(file, columns=["id", "images"]).to_pylist():
            image: dict[str, Any] = row["images"][0]
            suffix = Path(image.get("path") or "image.jpg").suffix or ".jpg"
            image_path = images_dir / f"{row['id']}{suffix}"
            if not image_path.exists():
                image_path.write_bytes(image["bytes"])
            record = {"id": row["id"], "image": os.path.relpath(image_path, target.parent), "messages": base}
            lines.append(json.dumps(record, ensure_ascii=False))
    tmp = target.with_name(f".{target.name}.tmp")
    tmp.write_text("\n".join(lines) + "\n", encoding="utf-8")
    os.replace(tmp, target)
    return target, len(lines)
