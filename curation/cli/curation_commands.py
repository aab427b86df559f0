"""Commands that turn annotations into labels: agreement, consensus, adjudicate, difficulty, split."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from curation.cli.base import EXIT_PARTIAL, cli, open_project, print_json, progress_bar, project_argument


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

    with open_project(project) as p:
        report = project_agreement(p, bootstrap=bootstrap, seed=seed)
    if report_dir is not None:
        written = write_report(report, report_dir)
        click.echo(f"wrote {len(written)} files to {report_dir} (open index.html)", err=True)
    if as_json:
        print_json(report.to_json())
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

    with open_project(project) as p, progress_bar("consensus") as progress:
        result = run_consensus(p, accept_review=accept_review, by=by, progress=progress)
    if as_json:
        print_json(result)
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

    with open_project(project) as p:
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

    with open_project(project) as p:
        if override:
            override_difficulty(p, override[0], override[1], by=by or default_operator(), reason=reason)
        result = tag_all(p)
    if as_json:
        print_json(result)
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

    with open_project(project) as p:
        counts = make_split(
            p,
            test_size=parse_test_size(test_size),
            seed=seed,
            stratify=stratify,
            group_by=group_by,
            reshuffle=reshuffle,
        )
    if as_json:
        print_json(counts)
    else:
        click.echo(f"train {counts['train']}, test {counts['test']}")
