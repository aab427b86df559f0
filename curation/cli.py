"""The ``maction`` command: a thin skin over the library. Each command parses options, makes one library
call and turns library errors into one clear line on stderr with a non-zero exit code."""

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


class _Group(click.Group):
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


def _open(project_dir: Path):  # type: ignore[no-untyped-def]
    from curation.project import Project

    return Project.open(project_dir)


def _print_json(data: Any) -> None:
    click.echo(json.dumps(data, indent=2, ensure_ascii=False, allow_nan=False, default=str))


project_argument = click.argument("project", type=click.Path(path_type=Path, file_okay=False))


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 110})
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

    with _open(project) as p:
        data = project_status(p)
    if as_json:
        _print_json(data)
    else:
        click.echo(format_status(data))


# -------------------------------------------------------------------------------------------------- users
@cli.group(cls=_Group)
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
    with _open(project) as p:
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

    with _open(project) as p:
        found = list_users(p)
    rows: list[dict[str, Any]] = [
        {"name": u.name, "roles": sorted(r.value for r in u.roles), "can_log_in": u.has_password} for u in found
    ]
    if as_json:
        _print_json(rows)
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

    with _open(project) as p:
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

    with _open(project) as p:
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

    with _open(project) as p:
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

    with _open(project) as p, progress_bar("ingest") as progress:
        report = run_ingest(p, paths, metadata=metadata, source=source, progress=progress)
    if as_json:
        _print_json(report.to_json())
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

    with _open(project) as p, progress_bar("import") as progress:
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


# ------------------------------------------------------------------------------- agreement and consensus
@cli.command()
@project_argument
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object (SPEC keys).")
@click.option(
    "--report", "report_dir", type=click.Path(path_type=Path, file_okay=False), help="Write CSV, PNG, HTML."
)
@click.option(
    "--bootstrap", type=click.IntRange(min=0), default=1000, show_default=True, help="Resamples for the CI."
)
@click.option("--seed", type=int, default=0, show_default=True, help="Bootstrap seed.")
def agreement(project: Path, as_json: bool, report_dir: Path | None, bootstrap: int, seed: int) -> None:
    """Inter-annotator agreement: Krippendorff's α (MASI, Jaccard, exact), per-action κ and AC1, rankings.

    \b
    Examples:
      maction agreement my-dataset
      maction agreement my-dataset --json --report reports/agreement
    """
    from curation.agreement_report import format_agreement, project_agreement, write_report

    with _open(project) as p:
        report = project_agreement(p, bootstrap=bootstrap, seed=seed)
    if report_dir is not None:
        written = write_report(report, report_dir)
        click.echo(f"wrote {len(written)} files to {report_dir} (open index.html)", err=True)
    if as_json:
        _print_json(report.to_json())
    else:
        click.echo(format_agreement(report))


@cli.command()
@project_argument
@click.option("--accept-review", is_flag=True, help="Accept the suggestion of every review item (recorded).")
@click.option("--by", help="Who accepts review items in bulk (default: the operating-system user).")
@click.option("--json", "as_json", is_flag=True, help="Print JSON with every item's tier and consensus.")
def consensus(project: Path, accept_review: bool, by: str | None, as_json: bool) -> None:
    """Merge each item's two annotations: A ∩ B, Borda order, and a tier (auto, review, adjudicate).

    Auto items are resolved; review and adjudicate items wait for an adjudicator. Re-running never
    overwrites a human decision.

    \b
    Examples:
      maction consensus my-dataset
      maction consensus my-dataset --accept-review --by alice --json
    """
    from curation.resolution import format_consensus, run_consensus

    with _open(project) as p, progress_bar("consensus") as progress:
        result = run_consensus(p, accept_review=accept_review, by=by, progress=progress)
    if as_json:
        _print_json(result)
    else:
        click.echo(format_consensus(result))


@cli.command()
@project_argument
@click.option(
    "--from",
    "source",
    required=True,
    type=click.Path(path_type=Path, dir_okay=False, exists=True),
    help="JSONL of decisions: id or file_name, ranking, reason, optional texts and attributes.",
)
@click.option("--by", required=True, help="Name recorded as the decider.")
@click.option("--override", is_flag=True, help="Also replace labels of items that are already resolved.")
def adjudicate(project: Path, source: Path, by: str, override: bool) -> None:
    """Record adjudication decisions in bulk from a file, validated like decisions made in the app.

    Lines for already resolved items are skipped unless --override. A bad line is reported with its number
    and stores nothing; exit code 1 if any line failed.

    \b
    Example:
      maction adjudicate my-dataset --from decisions.jsonl --by alice
    """
    from curation.resolution import adjudicate_from_file

    with _open(project) as p:
        report = adjudicate_from_file(p, source, by=by, override=override)
    for number, message in report.errors:
        click.echo(f"{source}:{number}: {message}", err=True)
    click.echo(report.summary())
    if report.errors:
        sys.exit(EXIT_PARTIAL)


# ------------------------------------------------------------------------------------- difficulty and split
@cli.command()
@project_argument
@click.option("--json", "as_json", is_flag=True, help="Print the distribution and every item's tag as JSON.")
@click.option(
    "--set", "override", nargs=2, metavar="ITEM LEVEL", help="Override one item's tag (kept on re-runs)."
)
@click.option("--by", help="Who sets the override (default: the operating-system user).")
@click.option("--reason", default="", help="Why the override was set.")
def difficulty(
    project: Path, as_json: bool, override: tuple[str, str] | None, by: str | None, reason: str
) -> None:
    """Tag resolved items easy / medium / difficult by the rules in maction.toml (road network,
    pedestrians, environment), keeping maintainer overrides.

    \b
    Examples:
      maction difficulty my-dataset
      maction difficulty my-dataset --set 3fa2c1d0e4b5a697 difficult --reason "crowd behind the pillar"
    """
    from curation.difficulty import format_difficulty, override_difficulty, tag_all
    from curation.resolution import default_operator

    with _open(project) as p:
        if override:
            override_difficulty(p, override[0], override[1], by=by or default_operator(), reason=reason)
        result = tag_all(p)
    if as_json:
        _print_json(result)
    else:
        click.echo(format_difficulty(result))


@cli.command()
@project_argument
@click.option(
    "--test-size", default="0.1", show_default=True, help="Test items: a count (79) or a fraction (0.1)."
)
@click.option("--seed", type=int, default=0, show_default=True, help="Random seed.")
@click.option("--stratify", type=click.Choice(["difficulty"]), help="Keep the difficulty mix in both splits.")
@click.option("--group-by", type=click.Choice(["sequence_id"]), help="Keep each sequence in one split.")
@click.option("--reshuffle", is_flag=True, help="Discard the stored split and draw a new one.")
@click.option("--json", "as_json", is_flag=True, help='Print {"train": n, "test": n}.')
def split(
    project: Path,
    test_size: str,
    seed: int,
    stratify: str | None,
    group_by: str | None,
    reshuffle: bool,
    as_json: bool,
) -> None:
    """Split resolved items into train and test. Stored and stable: re-running only assigns new items.

    \b
    Examples:
      maction split my-dataset                       # 10 % test, e.g. 789 -> 710 / 79
      maction split my-dataset --test-size 79 --stratify difficulty --group-by sequence_id --seed 3
    """
    from curation.split import make_split, parse_test_size

    with _open(project) as p:
        counts = make_split(
            p,
            test_size=parse_test_size(test_size),
            seed=seed,
            stratify=stratify,
            group_by=group_by,
            reshuffle=reshuffle,
        )
    if as_json:
        _print_json(counts)
    else:
        click.echo(f"train {counts['train']}, test {counts['test']}")


# ------------------------------------------------------------------------------------ evaluate and prompts
@cli.command()
@click.argument("predictions", type=click.Path(path_type=Path, dir_okay=False, exists=True))
@click.option(
    "--gold",
    required=True,
    type=click.Path(path_type=Path, exists=True),
    help="An exported dataset folder, or JSONL with id, actions/answer, difficulty.",
)
@click.option("--split", "split_name", default="test", show_default=True, help="Split of an exported folder.")
@click.option("--by", type=click.Choice(["difficulty"]), help="Also report per difficulty level.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON (overall, by_difficulty).")
def evaluate(predictions: Path, gold: Path, split_name: str, by: str | None, as_json: bool) -> None:
    """Score model predictions with the paper's five metrics: Pred@1, Pred@n, APG, MAA and ER.

    PREDICTIONS is JSONL: {"id": ..., "prediction": "<raw model text>"} or {"id": ..., "actions": [names]}.
    Raw text is parsed forgivingly; gold ids without a prediction count as empty (reported as missing).

    \b
    Example:
      maction evaluate predictions.jsonl --gold exports/v1 --split test --by difficulty
    """
    from curation.gold import load_gold
    from curation.metrics import evaluate as run_evaluate
    from curation.metrics import load_predictions_jsonl

    report = run_evaluate(load_predictions_jsonl(predictions), load_gold(gold, split_name), by=by)
    if as_json:
        _print_json(report.to_json())
    else:
        click.echo(report.to_table())


@cli.command()
@click.argument("out", type=click.Path(path_type=Path, file_okay=False, exists=True))
@click.option("--split", "split_name", default="test", show_default=True, help="Which split of the export.")
@click.option(
    "--style",
    type=click.Choice(["zero-shot", "mcp"]),
    default="zero-shot",
    show_default=True,
    help="zero-shot: the paper's constrained prompt; mcp: the dataset's first turn with the MCP prompt.",
)
@click.option("--system-prompt", "system_variant", help="System prompt variant (default: the style's own).")
@click.option("--output", type=click.Path(path_type=Path, dir_okay=False), help="JSONL to write.")
def prompts(out: Path, split_name: str, style: str, system_variant: str | None, output: Path | None) -> None:
    """Write per-sample prompts ({"id", "image", "messages"} JSONL) to query a baseline model.

    \b
    Example:
      maction prompts exports/v1 --split test --style zero-shot
    """
    from curation.prompts_export import write_prompts

    path, count = write_prompts(out, split=split_name, style=style, system_variant=system_variant, output=output)
    click.echo(f"wrote {count} prompts to {path}")


# ------------------------------------------------------------------------------------------ export and push
@cli.command()
@project_argument
@click.argument("out", type=click.Path(path_type=Path, file_okay=False))
@click.option(
    "--system-prompt",
    "system_prompt",
    default="mcp",
    show_default=True,
    help="none, meta, com-human, com-self, com-ai, meta+com-human, meta+com-self, meta+com-ai, mcp.",
)
@click.option("--formats", default="hf,vila", show_default=True, help="Comma-separated: hf, vila.")
@click.option("--force", is_flag=True, help="Replace an existing export (only once the new one is complete).")
def export(project: Path, out: Path, system_prompt: str, formats: str, force: bool) -> None:
    """Export resolved, split items as a Hugging Face dataset, NVILA/VILA JSON and a dataset card.

    Atomic: a failed export leaves any previous OUT intact. Needs `maction split` (and `maction difficulty`).

    \b
    Examples:
      maction export my-dataset exports/v1
      maction export my-dataset exports/v1-nomcp --system-prompt none --formats hf --force
    """
    from curation.agreement_report import project_agreement
    from curation.export import DatasetStats, export_dataset
    from curation.resolution import consensus_tier_counts, resolved_records, unresolved_count

    with _open(project) as p:
        records = resolved_records(p)
        stats = DatasetStats(
            agreement=project_agreement(p).to_json() if records else None, consensus_tiers=consensus_tier_counts(p)
        )
        with progress_bar("export") as progress:
            report = export_dataset(
                records,
                p,
                out,
                system_prompt_variant=system_prompt,
                formats=[f.strip() for f in formats.split(",") if f.strip()],
                force=force,
                stats=stats,
                excluded_unresolved=unresolved_count(p),
                progress=progress,
            )
    counts = ", ".join(f"{name} {n}" for name, n in report.counts.items())
    click.echo(f"exported {counts} to {out} ({', '.join(report.formats)})")
    if report.excluded_unresolved:
        click.echo(
            f"left out {report.excluded_unresolved} unresolved items (not annotated twice or not adjudicated)"
        )


@cli.command()
@click.argument("out", type=click.Path(path_type=Path, file_okay=False, exists=True))
@click.argument("repo_id")
@click.option("--public", is_flag=True, help="Make a new repository public (default: private).")
def push(out: Path, repo_id: str, public: bool) -> None:
    """Publish an export to the Hugging Face Hub (token from HF_TOKEN or the hub login).

    \b
    Example:
      maction push exports/v1 my-lab/walkways
    """
    from curation.export import push_dataset

    url = push_dataset(out, repo_id, public=public)
    click.echo(f"pushed {out} to {url}")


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

    with _open(project):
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


def main() -> None:
    cli(prog_name="maction")


if __name__ == "__main__":
    main()
