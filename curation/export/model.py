"""What an export takes besides the records (statistics measured elsewhere) and what it reports back."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from curation.errors import CurationError


class ExportError(CurationError):
    """The records, the options or the destination do not allow an export; nothing was changed."""


@dataclass(frozen=True)
class DatasetStats:
    """Project-level statistics the records alone cannot give, for the dataset card.

    ``agreement`` is the ``maction agreement --json`` object (SPEC §3 keys); ``consensus_tiers`` counts items per
    tier over the whole project, resolved or not (``{"auto": n, "review": n, "adjudicate": n}``). Either may be
    ``None``: the card then says "not computed" instead of inventing a number.
    """

    agreement: Mapping[str, Any] | None = None
    consensus_tiers: Mapping[str, int] | None = None


@dataclass(frozen=True)
class ExportReport:
    """What ``export_dataset`` wrote. ``counts`` maps each split name to its number of samples."""

    out: Path
    counts: Mapping[str, int]
    formats: tuple[str, ...]
    system_prompt_variant: str
    excluded_unresolved: int = 0
    bytes_written: int = 0
    files: Mapping[str, int] = field(default_factory=dict)  # relative path -> size, the card and data included

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    def summary(self) -> str:
        """One line for the CLI."""
        splits = ", ".join(f"{name} {n}" for name, n in self.counts.items())
        excluded = (
            f"; {self.excluded_unresolved} unresolved items not exported" if self.excluded_unresolved else ""
        )
        megabytes = self.bytes_written / 1e6
        return (
            f"exported {self.total} samples ({splits}) as {', '.join(self.formats)} to {self.out} "
            f"({megabytes:.1f} MB, system prompt {self.system_prompt_variant}){excluded}"
        )
