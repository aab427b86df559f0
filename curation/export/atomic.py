"""Build an output directory completely before it appears: a staging directory next to OUT, then renames.

A reader sees either the previous OUT or the new one, never a half-written mix; a failure at any point leaves
the previous OUT as it was and removes the staging directory. Renames stay on one filesystem because the
staging directory is a sibling of OUT.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from curation.export.model import ExportError


def looks_like_export(path: Path) -> bool:
    """A previous export (safe to replace with ``force``): a README.md next to ``data/`` or ``vila/``."""
    return (path / "README.md").is_file() and ((path / "data").is_dir() or (path / "vila").is_dir())


def check_destination(out: Path, *, force: bool) -> None:
    """Refuse before any work: OUT exists without ``force``, or OUT is something ``force`` must not delete."""
    if not out.exists() and not out.is_symlink():
        return
    if not force:
        raise ExportError(f"{out} exists; use --force to replace it")
    if out.is_symlink() or not out.is_dir():
        raise ExportError(f"{out} exists and is not a directory; refusing to replace it")
    if any(out.iterdir()) and not looks_like_export(out):
        raise ExportError(
            f"{out} is not empty and does not look like an export (no README.md with data/ or vila/); "
            "refusing to replace it"
        )


@contextmanager
def staged_directory(out: Path, *, force: bool) -> Iterator[Path]:
    """Yield an empty staging directory; on success it becomes ``out`` (replacing an old ``out`` if ``force``)."""
    out = Path(out).absolute()
    check_destination(out, force=force)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".partial", dir=out.parent))
    try:
        yield staging
        _swap_in(staging, out, force=force)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise


def _swap_in(staging: Path, out: Path, *, force: bool) -> None:
    """Move the finished staging directory to ``out``; an old ``out`` is set aside first and deleted last."""
    check_destination(out, force=force)  # something may have appeared while we were writing
    if not out.exists():
        os.rename(staging, out)
        return
    aside = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".old", dir=out.parent))
    aside.rmdir()  # a unique name that no longer exists: rename() will not merge into it
    os.rename(out, aside)
    try:
        os.rename(staging, out)
    except BaseException:
        os.rename(aside, out)
        raise
    shutil.rmtree(aside, ignore_errors=True)
