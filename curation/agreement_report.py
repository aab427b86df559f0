"""Agreement of a project's annotators: computed from the store, shown as tables, written as a report
(CSV tables, PNG plots and a small HTML page) for reviewers."""

from __future__ import annotations

import csv
import html
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

from curation.agreement import AgreementReport, Rating, compute_agreement
from curation.project import Project
from curation.storage import annotations as annotation_rows
from schemas.actions import ACTION_NAMES, ACTIONS

if TYPE_CHECKING:
    from matplotlib.figure import Figure

PLOTS = ("per_action_kappa.png", "cooccurrence.png", "set_sizes.png")


def project_agreement(project: Project, *, bootstrap: int = 1000, seed: int = 0) -> AgreementReport:
    """Agreement over every item with at least two submitted annotations."""
    with project.db.read() as conn:
        annotations = annotation_rows.submitted_annotations(conn)
    ratings = [Rating.from_annotation(a) for a in annotations if a.ranking is not None]
    return compute_agreement(ratings, bootstrap=bootstrap, seed=seed)


def _fmt(value: float | None, digits: int = 3) -> str:
    return "n/a" if value is None else f"{value:.{digits}f}"


def format_agreement(report: AgreementReport) -> str:
    """Readable tables: the summary, then per action."""
    data = report.to_json()
    ci = data["alpha_masi_ci"]
    rows = [
        ("items (two annotations)", str(data["items"])),
        ("annotators", str(data["annotators"])),
        ("Krippendorff α (MASI)", _fmt(data["alpha_masi"]) + (f"  [{ci[0]:.3f}, {ci[1]:.3f}]" if ci else "")),
        ("Krippendorff α (Jaccard)", _fmt(data["alpha_jaccard"])),
        ("Krippendorff α (exact set)", _fmt(data["alpha_exact"])),
        ("exact set", _fmt(data["exact_set"])),
        ("exact ranking", _fmt(data["exact_ranking"])),
        ("top-1 agreement", _fmt(data["top1_agreement"])),
        ("top-1 Cohen κ", _fmt(data["top1_kappa"])),
        ("mean Jaccard", _fmt(data["mean_jaccard"])),
        ("mean Kendall K(½)", _fmt(data["mean_kendall"])),
    ]
    width = max(len(name) for name, _ in rows)
    lines = [f"{name:<{width}}  {value}" for name, value in rows]
    lines += ["", f"{'action':<20} {'rate A':>7} {'rate B':>7} {'agree':>7} {'κ':>7} {'AC1':>7}"]
    for name in ACTION_NAMES:
        a = data["per_action"][name]
        lines.append(
            f"{name:<20} {_fmt(a['rate_a']):>7} {_fmt(a['rate_b']):>7} {_fmt(a['agreement']):>7} "
            f"{_fmt(a['kappa']):>7} {_fmt(a['ac1']):>7}"
        )
    if data["pairs"] and data["annotators"] > 2:
        lines += ["", f"{'annotator pair':<36} {'items':>6} {'exact':>7} {'Jaccard':>8} {'α MASI':>7}"]
        for pair in data["pairs"]:
            names = " / ".join(pair["annotators"])
            lines.append(
                f"{names:<36} {pair['items']:>6} {_fmt(pair['exact_set']):>7} {_fmt(pair['mean_jaccard']):>8} "
                f"{_fmt(pair['alpha_masi']):>7}"
            )
    return "\n".join(lines)


# ------------------------------------------------------------------------------------------------- plots
def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_per_action(report: AgreementReport) -> Figure:
    """Cohen's κ and Gwet's AC1 per action (undefined κ drawn as a gap, labelled n/a)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 3.6), dpi=110)
    x = range(len(ACTIONS))
    kappas = [report.per_action[a].kappa for a in ACTIONS]
    ac1s = [report.per_action[a].ac1 for a in ACTIONS]
    ax.bar([i - 0.2 for i in x], [k or 0 for k in kappas], width=0.4, label="Cohen κ", color="#3b6ea5")
    ax.bar([i + 0.2 for i in x], [v or 0 for v in ac1s], width=0.4, label="Gwet AC1", color="#e39b3b")
    for i, k in enumerate(kappas):
        if k is None:
            ax.text(i - 0.2, 0.02, "n/a", ha="center", fontsize=7, rotation=90)
    ax.set_xticks(list(x), [a.value.replace("Move ", "") for a in ACTIONS], rotation=20, fontsize=8)
    ax.set_ylim(min([0.0, *(v for v in kappas + ac1s if v is not None)]) - 0.05, 1.05)
    ax.axhline(0, color="black", linewidth=0.6)
    ax.set_ylabel("agreement on inclusion")
    ax.set_title("Per-action agreement (slot A vs slot B)")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    return fig


def plot_cooccurrence(report: AgreementReport) -> Figure:
    """6×6 heat map: items where slot A includes row action and slot B includes column action."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.4, 4.6), dpi=110)
    matrix = [list(row) for row in report.cooccurrence]
    image = ax.imshow(matrix, cmap="Blues")
    labels = [a.value.replace("Move ", "") for a in ACTIONS]
    ax.set_xticks(range(6), labels, rotation=35, ha="right", fontsize=8)
    ax.set_yticks(range(6), labels, fontsize=8)
    peak = max(max(row) for row in matrix) or 1
    for i, row in enumerate(matrix):
        for j, value in enumerate(row):
            ax.text(
                j,
                i,
                str(value),
                ha="center",
                va="center",
                fontsize=7,
                color="white" if value > peak / 2 else "black",
            )
    ax.set_xlabel("slot B includes")
    ax.set_ylabel("slot A includes")
    ax.set_title("Action co-occurrence")
    fig.colorbar(image, ax=ax, fraction=0.046)
    fig.tight_layout()
    return fig


def plot_set_sizes(report: AgreementReport) -> Figure:
    """How many actions each slot's annotations list."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.4, 3.4), dpi=110)
    sizes = range(1, 7)
    ax.bar([s - 0.2 for s in sizes], report.set_sizes_a, width=0.4, label="slot A", color="#3b6ea5")
    ax.bar([s + 0.2 for s in sizes], report.set_sizes_b, width=0.4, label="slot B", color="#e39b3b")
    ax.set_xticks(list(sizes))
    ax.set_xlabel("actions in the ranked subset")
    ax.set_ylabel("items")
    ax.set_title("Set sizes")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------------------------ report
def _write_csv(path: Path, header: list[str], rows: list[list[Any]]) -> None:
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(["" if v is None else v for v in row] for row in rows)


def write_report(report: AgreementReport, directory: Path) -> list[Path]:
    """CSV tables, PNG plots and ``index.html`` in ``directory``, written to a temporary folder first and
    moved into place file by file (a failed run leaves earlier files as they were)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    data = report.to_json()
    written: list[Path] = []
    with tempfile.TemporaryDirectory(dir=directory, prefix=".report-") as tmp:
        staging = Path(tmp)
        summary_keys = [k for k, v in data.items() if not isinstance(v, dict | list) or k == "alpha_masi_ci"]
        _write_csv(
            staging / "summary.csv",
            ["metric", "value"],
            [[k, "; ".join(map(str, data[k])) if isinstance(data[k], list) else data[k]] for k in summary_keys],
        )
        _write_csv(
            staging / "per_action.csv",
            ["action", "rate_a", "rate_b", "agreement", "kappa", "ac1"],
            [[name, *data["per_action"][name].values()] for name in ACTION_NAMES],
        )
        _write_csv(
            staging / "cooccurrence.csv",
            ["slot A \\ slot B", *ACTION_NAMES],
            [[name, *row] for name, row in zip(ACTION_NAMES, data["cooccurrence"], strict=True)],
        )
        _write_csv(
            staging / "pairs.csv",
            ["annotator_1", "annotator_2", "items", "exact_set", "mean_jaccard", "alpha_masi"],
            [
                [*p["annotators"], p["items"], p["exact_set"], p["mean_jaccard"], p["alpha_masi"]]
                for p in data["pairs"]
            ],
        )
        plt = _pyplot()
        for name, plot in zip(PLOTS, (plot_per_action, plot_cooccurrence, plot_set_sizes), strict=True):
            fig = plot(report)
            fig.savefig(staging / name)
            plt.close(fig)
        (staging / "index.html").write_text(_html(report), encoding="utf-8")
        for file in sorted(staging.iterdir()):
            os.replace(file, directory / file.name)
            written.append(directory / file.name)
    return written


def _html(report: AgreementReport) -> str:
    table = html.escape(format_agreement(report))
    images = "\n".join(f'<figure><img src="{name}" alt="{name[:-4]}"></figure>' for name in PLOTS)
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>Annotator agreement</title>
<style>body{{font-family:system-ui,sans-serif;max-width:980px;margin:2em auto;color:#222}}
pre{{background:#f5f5f5;padding:1em;overflow:auto}}figure{{display:inline-block;margin:.5em}}
img{{max-width:460px}}</style></head>
<body><h1>Annotator agreement</h1>
<p>{report.items} items with two submitted annotations; slots A and B are the first two by submission time.
CSV tables: <a href="summary.csv">summary</a>, <a href="per_action.csv">per action</a>,
<a href="cooccurrence.csv">co-occurrence</a>, <a href="pairs.csv">annotator pairs</a>.</p>
<pre>{table}</pre>
{images}
</body></html>
"""
