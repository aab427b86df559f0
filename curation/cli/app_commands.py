"""Commands that serve the web app: serve, demo."""

from __future__ import annotations

from pathlib import Path

import click

from curation.cli.base import cli, open_project, project_argument


# ----------------------------------------------------------------------------------------------------- app
@cli.command()
@project_argument
@click.option("--host", help="Address to bind (default from maction.toml: 127.0.0.1).")
@click.option("--port", type=click.IntRange(1, 65535), help="Port (default from maction.toml: 7860).")
def serve(project: Path, host: str | None, port: int | None) -> None:
    """Serve the annotation app for a project (login required for everything).

    \b
    Example:
      maction serve my-dataset --port 7860
    """
    from app.server import serve as run_server

    with open_project(project):
        pass  # fail early, with a clean message, if the project cannot be opened
    run_server(project, host=host, port=port)


@cli.command()
@click.option("--port", type=click.IntRange(1, 65535), default=7860, show_default=True, help="Port.")
@click.option(
    "--dir",
    "directory",
    type=click.Path(path_type=Path, file_okay=False),
    default=Path("demo-project"),
    show_default=True,
    help="Where the demo project lives (reused if it exists).",
)
def demo(port: int, directory: Path) -> None:
    """Create (or reuse) a demo project from synthetic scenes with demo users, print their passwords, serve it.

    Works offline right after install.

    \b
    Example:
      maction demo --port 7860
    """
    from app.demo import run_demo

    run_demo(directory, port=port)
