"""Display-size copies of item images: made once from the original with ``write_display_copy``, then reused.

The originals in ``media/`` can be many megabytes and are never modified; the app only ever serves the copy in
``project.display_dir`` (a derived cache that can be deleted and rebuilt).
"""

from __future__ import annotations

from pathlib import Path

from curation.images import ImageRejected, write_display_copy
from curation.project import Project
from schemas.annotation import Item


def display_copy(project: Project, item: Item) -> Path:
    """The display copy of ``item``'s image, written on first use; raises ``ImageRejected`` if unreadable."""
    max_side = project.config.images.display_max_side
    target = project.display_dir / f"{item.id}-{max_side}.jpg"
    if not target.is_file():
        target.parent.mkdir(parents=True, exist_ok=True)
        write_display_copy(
            project.media_dir / item.media_path,
            target,
            max_side=max_side,
            max_pixels=project.config.images.max_pixels,
        )
    return target


def try_display_copy(project: Project, item: Item) -> tuple[Path | None, str]:
    """``(path, "")``, or ``(None, reason)`` when the image cannot be shown (the item can still be skipped)."""
    try:
        return display_copy(project, item), ""
    except ImageRejected as e:
        return None, f"image unavailable: {e.reason}"
    except OSError as e:
        return None, f"image unavailable: {e.strerror or e}"
