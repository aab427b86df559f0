"""Commands that build a project: init, status, users, ingest, import-annotations, synth."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import click

from curation.cli.base import (
    EXIT_PARTIAL,
    CleanErrorGroup,
    cli,
    open_project,
    print_json,
    progress_bar,
    project_argument,
)


# ------------------------------------------------------------------------------------------------ project
@cli.command()
@click.argument("directory", type=click.Path(path_type=Path, file_okay=False))
def init(directory: Path) -> None:
    """Create a project in DIRECTORY: maction.toml, the SQLite database maction.db and media/.

    \b
    Example:
      maction init my-dataset
    """
    from curation.project import Project

    project = Project.init(directory)
    project.close()
    click.echo(f"created project {directory} (edit {directory / 'maction.toml'} to configure it)")


@cli.command()
@project_argument
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of text.")
def status(project: Path, as_json: bool) -> None:
    """Show items, annotations by status, items by number of annotations, and per-annotator counts.

    \b
    Example:
      maction status my-dataset --json
    """
    from curation.status import format_status, project_status

    with open_project(project) as p:
        data = project_status(p)
    if as_json:
        print_json(data)
    else:
        click.echo(format_status(data))


# -------------------------------------------------------------------------------------------------- users
@cli.group(cls=CleanErrorGroup)
def users() -> None:
    """Manage annotators, adjudicators and maintainers."""


def _read_password(password_stdin: bool) -> str:
    if password_stdin:
        password = sys.stdin.readline().rstrip("\r\n")
        if not password:
            raise click.ClickException("no password on standard input")
        return password
    if not sys.stdin.isatty():
        raise click.ClickException("no terminal to ask for a password: use --password-stdin")
    return click.prompt("Password", hide_input=True, confirmation_prompt=True)


@users.command("add")
@project_argument
@click.argument("name")
@click.option(
    "--role",
    "roles",
    multiple=True,
    required=True,
    help="annotator, adjudicator or maintainer; repeat or comma-separate for several.",
)
@click.option("--password-stdin", is_flag=True, help="Read the password from the first line of standard input.")
@click.option("--no-password", is_flag=True, help="Create the user without a password (cannot log in).")
def users_add(project: Path, name: str, roles: tuple[str, ...], password_stdin: bool, no_password: bool) -> None:
    """Add a user. The password is asked for (not echoed) unless --password-stdin or --no-password.

    \b
    Examples:
      maction users add my-dataset alice --role annotator
      echo "$PASSWORD" | maction users add my-dataset bob --role adjudicator,maintainer --password-stdin
    """
    from curation.users import add_user, parse_roles

    parse_roles(roles)
    password = None if no_password else _read_password(password_stdin)
    with open_project(project) as p:
        user = add_user(p, name, roles, password)
    click.echo(f"added {user.name} ({', '.join(sorted(r.value for r in user.roles))})")


@users.command("list")
@project_argument
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of text.")
def users_list(project: Path, as_json: bool) -> None:
    """List users with their roles.

    \b
    Example:
      maction users list my-dataset
    """
    from curation.users import list_users

    with open_project(project) as p:
        found = list_users(p)
    rows: list[dict[str, Any]] = [
        {"name": u.name, "roles": sorted(r.value for r in u.roles), "can_log_in": u.has_password} for u in found
    ]
    if as_json:
        print_json(rows)
        return
    for row in rows:
        login = "" if row["can_log_in"] else "  (no password)"
        click.echo(f"{row['name']:<24} {','.join(row['roles'])}{login}")


@users.command("passwd")
@project_argument
@click.argument("name")
@click.option("--password-stdin", is_flag=True, help="Read the password from the first line of standard input.")
def users_passwd(project: Path, name: str, password_stdin: bool) -> None:
    """Set a user's password.

    \b
    Example:
      maction users passwd my-dataset alice
    """
    from curation.users import get_user, set_password

    with open_project(project) as p:
        get_user(p, name)
        set_password(p, name, _read_password(password_stdin))
    click.echo(f"password of {name} changed")


@users.command("roles")
@project_argument
@click.argument("name")
@click.option("--role", "roles", multiple=True, required=True, help="The user's new roles (replaces the old).")
def users_roles(project: Path, name: str, roles: tuple[str, ...]) -> None:
    """Replace a user's roles.

    \b
    Example:
      maction users roles my-dataset alice --role annotator,adjudicator
    """
    from curation.users import set_roles

    with open_project(project) as p:
        user = set_roles(p, name, roles)
    click.echo(f"{user.name}: {', '.join(sorted(r.value for r in user.roles))}")


@users.command("remove")
@project_argument
@click.argument("name")
def users_remove(project: Path, name: str) -> None:
    """Remove a user: they can no longer log in; their annotations are kept.

    \b
    Example:
      maction users remove my-dataset alice
    """
    from curation.users import remove_user

    with open_project(project) as p:
        remove_user(p, name)
    click.echo(f"removed {name} (their annotations are kept)")


# ------------------------------------------------------------------------------------------------- ingest
@cli.command()
@project_argument
@click.argument("paths", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option(
    "--metadata",
    type=click.Path(path_type=Path, dir_okay=False),
    help="CSV or JSONL with a file_name column: source, sequence_id, frame_index, environment, scene attributes.",
)
@click.option("--source", help="Source name (e.g. SCAND, MuSoHu, own) for files the metadata gives none.")
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON.")
def ingest(
    project: Path, paths: tuple[Path, ...], metadata: Path | None, source: str | None, as_json: bool
) -> None:
    """Add images (files, or folders searched recursively) to the project.

    Each file is validated (format, corruption, size, mode) and stored once by content hash. Bad files are
    reported with a reason and never stop the batch. Running the same ingest again changes nothing.

    Exit code: 0 when nothing was rejected, 1 when some files were rejected (the others are ingested).

    \b
    Examples:
      maction ingest my-dataset images/ --metadata images/metadata.csv
      maction ingest my-dataset a.jpg b.png --source own
    """
    from curation.ingest import ingest as run_ingest

    with open_project(project) as p, progress_bar("ingest") as progress:
        report = run_ingest(p, paths, metadata=metadata, source=source, progress=progress)
    if as_json:
        print_json(report.to_json())
    else:
        for path, reason in report.rejected:
            click.echo(f"rejected {path}: {reason}", err=True)
        click.echo(report.summary())
    if report.rejected:
        sys.exit(EXIT_PARTIAL)


@cli.command("import-annotations")
@project_argument
@click.argument("file", type=click.Path(path_type=Path, dir_okay=False, exists=True))
def import_annotations(project: Path, file: Path) -> None:
    """Import existing annotations from JSONL, validated like submissions in the app.

    One object per line: annotator, the item's file_name or id, ranking (list of names or ranked text),
    scene_description, motion_prediction, and optionally judgements, tie_order, scene attributes, unsure,
    comment, override_reason, active_seconds. Unknown annotators are created (without a password).
    A bad line is reported with its number and stores nothing; exit code 1 if any line failed.

    \b
    Example:
      maction import-annotations my-dataset annotations.jsonl
    """
    from curation.importer import import_annotations as run_import

    with open_project(project) as p, progress_bar("import") as progress:
        report = run_import(p, file, progress=progress)
    for number, message in report.errors:
        click.echo(f"{file}:{number}: {message}", err=True)
    click.echo(report.summary())
    if report.errors:
        sys.exit(EXIT_PARTIAL)


# -------------------------------------------------------------------------------------------------- synth
@cli.command()
@click.argument("out", type=click.Path(path_type=Path, file_okay=False))
@click.option("--n", "count", type=click.IntRange(min=1), default=50, show_default=True, help="Number of scenes.")
@click.option("--seed", type=int, default=0, show_default=True, help="Random seed (same seed, same files).")
@click.option(
    "--annotations",
    type=click.Path(path_type=Path, dir_okay=False),
    help="Also write two simulated annotators' answers here (import-annotations format).",
)
@click.option(
    "--noise",
    type=click.FloatRange(0, 1),
    default=0.1,
    show_default=True,
    help="How often the simulated annotators deviate from the reference answer.",
)
def synth(out: Path, count: int, seed: int, annotations: Path | None, noise: float) -> None:
    """Render synthetic first-person walkway scenes with their reference answers.

    Writes OUT/images/, OUT/metadata.csv (for ingest) and OUT/reference.jsonl (the protocol's answer from each
    scene's geometry, in the `adjudicate --from` format).

    \b
    Example:
      maction synth scenes --n 789 --seed 1 --annotations scenes/ann.jsonl --noise 0.2
    """
    from curation.synth import synthesize

    with progress_bar("synth") as progress:
        summary = synthesize(
            out, count, seed, annotations=annotations, noise=noise, progress=lambda k: progress(k, count)
        )
    click.echo(f"wrote {summary.images} scenes to {out}")
