"""NVILA/VILA export: LLaVA-style ``vila/{split}.json``, the images once in ``vila/images/`` and a registry YAML.

VILA's ``LLaVADataset`` rejects a system turn inside the conversations, so the system prompt goes into the
registry entry (``system_prompt:``, which VILA's ``BaseDataset`` prepends as the system turn). The ``none``
variant writes no ``system_prompt`` key, so training uses the model's own default, like the HF export without a
system message.

Paths in ``datasets.yaml`` are relative to the YAML file (``train.json``, ``images``): an export is meant to be
moved, pushed and downloaded elsewhere, and an absolute path would be wrong on every other machine and would
publish the exporter's directory layout. VILA opens the paths as given (relative to its working directory), so
the card shows how to make them absolute after download.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

import yaml

from curation.export.samples import Sample

VILA_TARGET = "llava.data.LLaVADataset"
REGISTRY_FILE = "datasets.yaml"
IMAGES_DIR = "images"


def registry_prefix(project_name: str) -> str:
    """A registry-friendly key stem from the dataset name (``maction-dataset`` → ``maction_dataset``)."""
    stem = re.sub(r"[^0-9a-zA-Z]+", "_", project_name).strip("_").lower()
    return stem or "maction"


def vila_entry(sample: Sample, image_name: str) -> dict[str, Any]:
    return {"id": sample.id, "image": image_name, "conversations": sample.conversation.vila_turns()}


def registry(prefix: str, splits: Sequence[str], system: str | None) -> dict[str, dict[str, str]]:
    """One registry entry per split, keyed ``<prefix>_<split>``."""
    entries: dict[str, dict[str, str]] = {}
    for split in splits:
        entry = {"_target_": VILA_TARGET, "data_path": f"{split}.json", "media_dir": IMAGES_DIR}
        if system is not None:
            entry["system_prompt"] = system
        entries[f"{prefix}_{split}"] = entry
    return entries


class VilaWriter:
    """Streams the per-split JSON lists and writes each image file once."""

    def __init__(self, vila_dir: Path) -> None:
        self.vila_dir = vila_dir
        self.images_dir = vila_dir / IMAGES_DIR
        self.images_dir.mkdir(parents=True)
        self._files: dict[str, IO[str]] = {}

    def add(self, sample: Sample, image: bytes, image_name: str) -> None:
        (self.images_dir / image_name).write_bytes(image)
        stream = self._files.get(sample.split)
        if stream is None:
            stream = (self.vila_dir / f"{sample.split}.json").open("w", encoding="utf-8")
            stream.write("[\n")
            self._files[sample.split] = stream
        else:
            stream.write(",\n")
        stream.write(json.dumps(vila_entry(sample, image_name), ensure_ascii=False))

    def close(self, prefix: str, system: str | None) -> list[str]:
        """Finish the JSON lists and write the registry; returns the splits written."""
        splits = list(self._files)
        for stream in self._files.values():
            stream.write("\n]\n")
            stream.close()
        self._files = {}
        header = (
            "# NVILA/VILA dataset registry. data_path and media_dir are relative to this file: make them\n"
            "# absolute (or start training from this directory) before pointing VILA_DATASETS at it.\n"
        )
        body = yaml.safe_dump(
            registry(prefix, splits, system), sort_keys=False, allow_unicode=True, width=1_000_000
        )
        (self.vila_dir / REGISTRY_FILE).write_text(header + body, encoding="utf-8")
        return splits

    def abort(self) -> None:
        for stream in self._files.values():
            stream.close()
        self._files = {}
