"""Gold answers for evaluation: from an exported dataset folder or a JSONL file."""

from __future__ import annotations

import json
from pathlib import Path

from curation.errors import CurationError
from curation.metrics import GoldSample
from schemas.actions import ACTIONS
from schemas.ranking import parse_ranking
from schemas.records import DIFFICULTY_LEVELS


class GoldError(CurationError):
    """The gold file or export cannot be read as gold answers."""


def load_gold(path: Path, split: str = "test") -> dict[str, GoldSample]:
    """``id → GoldSample``. A folder is read as a ``maction export`` (its ``data/<split>-*.parquet``); a file
    as JSONL with ``id``, ``actions`` (names) or ``answer`` (ranked text), and optional ``difficulty``."""
    path = Path(path)
    if path.is_dir():
        return _from_export(path, split)
    if not path.is_file():
        raise GoldError(f"{path}: no such file or export folder")
    return _from_jsonl(path)


def _from_export(out: Path, split: str) -> dict[str, GoldSample]:
    import pyarrow.parquet as pq

    files = sorted((out / "data").glob(f"{split}-*.parquet"))
    if not files:
        raise GoldError(f"{out} has no {split} split (expected data/{split}-*.parquet from `maction export`)")
    gold: dict[str, GoldSample] = {}
    for file in files:
        table = pq.read_table(file, columns=["id", "actions", "difficulty"])
        for row in table.to_pylist():
            difficulty = row["difficulty"]
            gold[str(row["id"])] = GoldSample(
                id=str(row["id"]),
                actions=tuple(ACTIONS[i] for i in row["actions"]),
                difficulty=DIFFICULTY_LEVELS[difficulty] if isinstance(difficulty, int) else difficulty,
            )
    return gold


def _from_jsonl(path: Path) -> dict[str, GoldSample]:
    gold: dict[str, GoldSample] = {}
    for number, line in enumerate(path.read_text(encoding="utf-8-sig").splitlines(), start=1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except json.JSONDecodeError as e:
            raise GoldError(f"{path} line {number}: invalid JSON ({e.msg})") from e
        if not isinstance(row, dict) or "id" not in row:
            raise GoldError(f"{path} line {number}: expected an object with an 'id'")
        parsed = parse_ranking(row.get("actions") if row.get("actions") is not None else row.get("answer"))
        if not parsed.actions:
            raise GoldError(f"{path} line {number}: no gold actions ({'; '.join(parsed.issues)})")
        sample_id = str(row["id"])
        if sample_id in gold:
            raise GoldError(f"{path} line {number}: id {sample_id!r} appears twice")
        gold[sample_id] = GoldSample(id=sample_id, actions=parsed.actions, difficulty=row.get("difficulty"))
    return gold
