"""Dataset exports (SPEC §7): Hugging Face Parquet, NVILA/VILA JSON, the dataset card, and publishing."""

from curation.export.card import render_card
from curation.export.exporter import FORMATS, export_dataset
from curation.export.model import DatasetStats, ExportError, ExportReport
from curation.export.push import PushError, push_dataset

__all__ = [
    "FORMATS",
    "DatasetStats",
    "ExportError",
    "ExportReport",
    "PushError",
    "export_dataset",
    "push_dataset",
    "render_card",
]
