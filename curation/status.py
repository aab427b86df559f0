"""Project status: how far annotation has come."""

from __future__ import annotations

from typing import Any

from curation.project import Project
from curation.storage import annotations as rows
from curation.storage import items as item_rows


def project_status(project: Project) -> dict[str, Any]:
    """``items``, ``annotations`` (submitted), ``by_status``, ``by_count`` ("2" = two or more), ``annotators``."""
    with project.db.read() as conn:
        counts = rows.status_counts(conn)
        n_items = item_rows.count_items(conn)
    by_status = {s: counts["by_status"].get(s, 0) for s in (rows.DRAFT, rows.SUBMITTED, rows.SKIPPED)}
    return {
        "items": n_items,
        "annotations": by_status[rows.SUBMITTED],
        "by_status": by_status,
        "by_count": counts["by_count"],
        "annotators": counts["annotators"],
        "overlap": project.config.assignment.overlap,
    }


def format_status(status: dict[str, Any]) -> str:
    lines = [
        f"items: {status['items']}",
        f"submitted annotations: {status['annotations']}",
        "annotations by status: " + ", ".join(f"{k} {v}" for k, v in status["by_status"].items()),
        "items by submitted annotations: "
        + ", ".join(f"{k}{'+' if k == '2' else ''}: {v}" for k, v in status["by_count"].items()),
    ]
    if status["annotators"]:
        width = max(len(n) for n in status["annotators"])
        lines.append("per annotator (submitted):")
        lines += [f"  {name:<{width}}  {n}" for name, n in status["annotators"].items()]
    return "\n".join(lines)
