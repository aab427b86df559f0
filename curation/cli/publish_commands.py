"""Commands that take the dataset out: evaluate, prompts, export, push."""

from __future__ import annotations

from pathlib import Path

import click

from curation.cli.base import cli, open_project, print_json, progress_bar, project_argument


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
@click.option("--plot", type=click.Path(path_type=Path, dir_okay=False), help="Also draw the metrics to a PNG.")
def evaluate(
    predictions: Path, gold: Path, split_name: str, by: str | None, as_json: bool, plot: Path | None
) -> None:
    """Score model predictions with the paper's five metrics: Pred@1, Pred@n, APG, MAA and ER.

    PREDICTIONS is JSONL: {"id": ..., "prediction": "<raw model text>"} or {"id": ..., "actions": [names]}.
    Raw text is parsed forgivingly; gold ids without a prediction count as empty (reported as missing).

    \b
    Example:
      maction evaluate predictions.jsonl --gold exports/v1 --split test --by difficulty --plot eval.png
    """
    from curation.gold import load_gold
    from curation.metrics import evaluate as run_evaluate
    from curation.metrics import load_predictions_jsonl

    report = run_evaluate(load_predictions_jsonl(predictions), load_gold(gold, split_name), by=by)
    if plot is not None:
        from curation.evaluation_plot import plot_evaluation

        click.echo(f"wrote {plot_evaluation(report, plot)}", err=True)
    if as_json:
        print_json(report.to_json())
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

    with open_project(project) as p:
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
