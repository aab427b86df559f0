"""The ``maction`` group and what every command shares: one-line errors, progress bars, JSON output."""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import click

from curation import __version__
from curation.errors import CurationError

EXIT_PARTIAL = 1  # the operation ran, but some inputs were rejected (ingest, import)


class CleanErrorGroup(click.Group):
    """Turns library errors into ``Error: <one line>`` and exit code 1, never a traceback."""

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except CurationError as e:
            raise click.ClickException(str(e).splitlines()[0] if str(e) else type(e).__name__) from e
        except KeyboardInterrupt as e:
            raise click.ClickException("interrupted") from e


@contextmanager
def progress_bar(label: str, enabled: bool = True) -> Iterator[Callable[[int, int], None]]:
    """A ``progress(done, total)`` callback drawing a bar on stderr (only on a terminal)."""
    from tqdm import tqdm

    bar: Any = None

    def update(done: int, total: int) -> None:
        nonlocal bar
        if bar is None:
            bar = tqdm(total=total, desc=label, unit="file", file=sys.stderr, disable=not enabled or None)
        bar.total = total
        bar.n = done
        bar.refresh()

    try:
        yield update
    finally:
        if bar is not None:
            bar.close()


def open_project(project_dir: Path):  # type: ignore[no-untyped-def]
    from curation.project import Project

    return Project.open(project_dir)


def print_json(data: Any) -> None:
    click.echo(json.dumps(data, indent=2, ensure_ascii=False, allow_nan=False, default=str))


project_argument = click.argument("project", type=click.Path(path_type=Path, file_okay=False))


@click.group(
    cls=CleanErrorGroup, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 110}
)
@click.version_option(__version__, prog_name="maction")
def cli() -> None:
    """Build multi-action socially compliant navigation datasets.

    \b
    The pipeline:
      maction synth scenes --n 50 --seed 1 --annotations scenes/ann.jsonl
      maction init proj
      maction ingest proj scenes --metadata scenes/metadata.csv
      maction import-annotations proj scenes/ann.jsonl
      maction status proj
    """


def main() -> None:
    cli(prog_name="maction")
