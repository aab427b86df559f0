"""``export_dataset``: resolved records → OUT (dataset card, Parquet shards, NVILA/VILA files), atomically.

Images go through ``encode_for_export`` once per sample; the bytes feed both formats and are dropped before the
next sample, so memory holds at most one Parquet row group of images whatever the export size.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

from curation.export import card as card_module
from curation.export.atomic import staged_directory
from curation.export.hf import ParquetShards, hf_row
from curation.export.model import DatasetStats, ExportError, ExportReport
from curation.export.samples import Sample, build_samples, questions_of, split_counts
from curation.export.vila import VilaWriter, registry_prefix
from curation.images import ImageRejected, encode_for_export
from curation.project import Project
from curation.prompts import DEFAULT_SYSTEM_PROMPT_VARIANT, resolve_system_variant, system_prompt
from schemas.records import ResolvedRecord

FORMATS: tuple[str, ...] = ("hf", "vila")
"""Export formats: ``hf`` (Parquet under ``data/``) and ``vila`` (LLaVA-style JSON under ``vila/``)."""

Progress = Callable[[int, int], None]


def check_formats(formats: str | Iterable[str]) -> tuple[str, ...]:
    """The requested formats (names or ``"hf,vila"`` text) in canonical order, duplicates dropped.

    ``ExportError`` naming the valid ones for anything else.
    """
    parts = [formats] if isinstance(formats, str) else list(formats)
    requested = [f.strip().lower() for part in parts for f in part.split(",") if f.strip()]
    unknown = [f for f in requested if f not in FORMATS]
    if unknown or not requested:
        what = f"unknown export format {unknown[0]!r}" if unknown else "no export format given"
        raise ExportError(f"{what}; valid formats: {', '.join(FORMATS)}")
    return tuple(f for f in FORMATS if f in requested)


def check_variant(variant: str) -> str:
    try:
        return resolve_system_variant(variant)
    except ValueError as e:
        raise ExportError(str(e)) from e


def export_dataset(
    records: Sequence[ResolvedRecord],
    project: Project,
    out: Path,
    *,
    system_prompt_variant: str = DEFAULT_SYSTEM_PROMPT_VARIANT,
    formats: str | Sequence[str] = FORMATS,
    force: bool = False,
    stats: DatasetStats | None = None,
    excluded_unresolved: int = 0,
    progress: Progress | None = None,
) -> ExportReport:
    """Write the dataset to ``out`` (SPEC §7). Every record needs a split and a difficulty tag.

    Everything is built in a staging directory next to ``out`` and renamed into place at the end; with
    ``force`` an existing export is replaced only once the new one is complete. On any failure ``out`` is
    unchanged and no staging directory remains. ``progress(done, total)`` is called after each sample.
    """
    chosen = check_formats(formats)
    variant = check_variant(system_prompt_variant)
    system = system_prompt(variant)
    samples = build_samples(
        records, questions_of(project.config.questions), system, project_hint=str(project.root)
    )
    out = Path(out).absolute()
    with staged_directory(out, force=force) as staging:
        card = card_module.render_card(
            records,
            project.config,
            system_prompt_variant=system_prompt_variant,
            stats=stats,
            excluded_unresolved=excluded_unresolved,
            formats=chosen,
        )
        _write_samples(samples, project, staging, chosen, system, progress)
        (staging / "README.md").write_text(card, encoding="utf-8")
        files = {str(p.relative_to(staging)): p.stat().st_size for p in sorted(staging.rglob("*")) if p.is_file()}
    return ExportReport(
        out=out,
        counts=split_counts(samples),
        formats=chosen,
        system_prompt_variant=variant,
        excluded_unresolved=excluded_unresolved,
        bytes_written=sum(files.values()),
        files=files,
    )


def _encoded_image(project: Project, sample: Sample) -> tuple[bytes, str]:
    item = sample.record.item
    path = project.media_dir / item.media_path
    try:
        return encode_for_export(path, max_pixels=project.config.images.max_pixels)
    except ImageRejected as e:
        raise ExportError(f"item {item.id} ({item.file_name}): media/{item.media_path}: {e.reason}") from e


def _write_samples(
    samples: Sequence[Sample],
    project: Project,
    staging: Path,
    formats: Sequence[str],
    system: str | None,
    progress: Progress | None,
) -> None:
    shards: dict[str, ParquetShards] = {}
    vila: VilaWriter | None = None
    if "hf" in formats:
        (staging / "data").mkdir()
    if "vila" in formats:
        vila = VilaWriter(staging / "vila")
    try:
        for done, sample in enumerate(samples, start=1):
            image, extension = _encoded_image(project, sample)
            image_name = f"{sample.id}{extension}"
            if "hf" in formats:
                writer = shards.get(sample.split)
                if writer is None:
                    writer = shards[sample.split] = ParquetShards(staging / "data", sample.split)
                writer.add(hf_row(sample, image, image_name))
            if vila is not None:
                vila.add(sample, image, image_name)
            if progress is not None:
                progress(done, len(samples))
        for writer in shards.values():
            writer.close()
        if vila is not None:
            vila.close(registry_prefix(project.config.project.name), system)
    except BaseException:
        for writer in shards.values():
            writer.abort()
        if vila is not None:
            vila.abort()
        raise
