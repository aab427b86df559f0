"""Hugging Face export: ``data/{split}-NNNNN-of-NNNNN.parquet`` shards that ``datasets.load_dataset`` reads.

Shards are written directly with pyarrow, row group by row group, so memory holds one row group of image bytes
at a time whatever the dataset size. The ``datasets.Features`` travel in each file's Arrow schema metadata (the
``huggingface`` key ``datasets`` itself writes), so ClassLabel names and the Image type survive a round trip
with or without the card.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq
from datasets import ClassLabel, Features, Image, List, Value

from curation.export.samples import Sample
from schemas.actions import ACTION_NAMES, Action
from schemas.records import DIFFICULTY_LEVELS

ROWS_PER_GROUP = 100
"""Rows per Parquet row group; ``datasets`` uses 100 for image datasets so the Hub viewer can page cheaply."""
MAX_SHARD_BYTES = 500_000_000
"""A shard is closed before it would exceed this many bytes of row content (the Hub's recommended size)."""


def hf_features() -> Features:
    """The exported columns and their types (also written into the card's ``dataset_info``)."""
    text = Value("string")
    return Features(
        {
            "id": text,
            "file_name": text,
            "images": List(Image()),
            "messages": List({"role": text, "content": List({"type": text, "text": text})}),
            "actions": List(ClassLabel(names=list(ACTION_NAMES))),
            "answer": text,
            "scene_description": text,
            "motion_prediction": text,
            "difficulty": ClassLabel(names=list(DIFFICULTY_LEVELS)),
            "difficulty_factors": List(text),
            "environment": text,
            "crowd_density": text,
            "route_options": Value("int32"),
            "influential_pedestrians": Value("int32"),
            "static_obstacles": text,
            "source": text,
            "sequence_id": text,
            "frame_index": Value("int32"),
            "width": Value("int32"),
            "height": Value("int32"),
            "consensus_tier": text,
            "decision": text,
            "annotators": List(text),
        }
    )


def _value(enum_value: Any) -> Any:
    return getattr(enum_value, "value", enum_value)


def hf_row(sample: Sample, image: bytes, image_name: str) -> dict[str, Any]:
    """One row in Arrow storage form (ClassLabels as ids, the image as ``{"bytes", "path"}``)."""
    record, item, attrs = sample.record, sample.record.item, sample.record.attributes
    return {
        "id": item.id,
        "file_name": item.file_name,
        "images": [{"bytes": image, "path": image_name}],
        "messages": sample.conversation.messages(),
        "actions": [Action(a).id for a in record.ranking],
        "answer": sample.answer,
        "scene_description": record.scene_description,
        "motion_prediction": record.motion_prediction,
        "difficulty": DIFFICULTY_LEVELS.index(sample.difficulty.value),
        "difficulty_factors": list(record.difficulty_factors),
        "environment": sample.environment,
        "crowd_density": _value(attrs.crowd_density),
        "route_options": attrs.route_options,
        "influential_pedestrians": attrs.influential_pedestrians,
        "static_obstacles": _value(attrs.static_obstacles),
        "source": item.source,
        "sequence_id": item.sequence_id,
        "frame_index": item.frame_index,
        "width": item.width,
        "height": item.height,
        "consensus_tier": record.tier.value,
        "decision": record.decision.value,
        "annotators": list(sample.annotators),
    }


def _row_size(row: dict[str, Any]) -> int:
    """Bytes a row adds to a shard, near enough: the image plus its texts."""
    images = sum(len(image["bytes"]) for image in row["images"])
    texts = sum(len(part["text"] or "") for message in row["messages"] for part in message["content"])
    return images + 2 * texts + 512


class ParquetShards:
    """Streams one split's rows into numbered shards; ``close`` gives them their final ``-of-N`` names."""

    def __init__(
        self,
        data_dir: Path,
        split: str,
        *,
        rows_per_group: int = ROWS_PER_GROUP,
        max_shard_bytes: int = MAX_SHARD_BYTES,
    ) -> None:
        self.data_dir = data_dir
        self.split = split
        self.rows_per_group = rows_per_group
        self.max_shard_bytes = max_shard_bytes
        self._schema = hf_features().arrow_schema
        self._buffer: list[dict[str, Any]] = []
        self._shards: list[Path] = []
        self._writer: pq.ParquetWriter | None = None
        self._shard_bytes = 0

    def add(self, row: dict[str, Any]) -> None:
        size = _row_size(row)
        if self._shard_bytes and self._shard_bytes + size > self.max_shard_bytes:
            self._flush()
            self._close_shard()
        self._buffer.append(row)
        self._shard_bytes += size
        if len(self._buffer) >= self.rows_per_group:
            self._flush()

    def _flush(self) -> None:
        if not self._buffer:
            return
        if self._writer is None:
            path = self.data_dir / f"{self.split}-{len(self._shards):05d}.parquet.partial"
            self._shards.append(path)
            self._writer = pq.ParquetWriter(path, self._schema)
        table = pa.Table.from_pylist(self._buffer, schema=self._schema)
        self._writer.write_table(table, row_group_size=self.rows_per_group)
        self._buffer = []

    def _close_shard(self) -> None:
        if self._writer is not None:
            self._writer.close()
            self._writer = None
        self._shard_bytes = 0

    def close(self) -> list[Path]:
        """Write what is buffered, close the last shard and rename all to ``{split}-NNNNN-of-NNNNN.parquet``."""
        self._flush()
        self._close_shard()
        total = len(self._shards)
        final = []
        for index, partial in enumerate(self._shards):
            path = self.data_dir / f"{self.split}-{index:05d}-of-{total:05d}.parquet"
            os.replace(partial, path)
            final.append(path)
        self._shards = []
        return final

    def abort(self) -> None:
        """Close an open file handle after a failure (the caller removes the directory)."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None
