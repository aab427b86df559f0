"""A picture of an evaluation: the five metrics overall and per difficulty, small multiples."""

from __future__ import annotations

from pathlib import Path

from curation.metrics import EvaluationReport

_PANELS = (
    ("Pred@1 ↑", 0, (0, 1)),
    ("Pred@n ↑", 1, (-1, 1)),
    ("APG ↑", 2, (0, 1)),
    ("MAA ↑", 3, (0, 6)),
    ("ER ↓", 4, (0, 1)),
)
_COLOURS = {"Overall": "#444444", "Easy": "#5b9e5b", "Medium": "#e3a33b", "Difficult": "#c0504d"}


def plot_evaluation(report: EvaluationReport, path: Path) -> Path:
    """Write a PNG with one panel per metric and one bar per group (overall, then each difficulty)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = [("Overall", report.overall)]
    if report.by_difficulty is not None:
        groups += [(level.capitalize(), group) for level, group in report.by_difficulty.items()]
    fig, axes = plt.subplots(1, len(_PANELS), figsize=(13, 3.2), dpi=110)
    for ax, (title, index, limits) in zip(axes, _PANELS, strict=True):
        values = [group.metrics[index] for _, group in groups]
        labels = [name for name, _ in groups]
        bars = ax.bar(labels, [v or 0 for v in values], color=[_COLOURS.get(n, "#3b6ea5") for n in labels])
        for bar, value in zip(bars, values, strict=True):
            text = "–" if value is None else f"{value:.3f}"
            ax.annotate(
                text, (bar.get_x() + bar.get_width() / 2, bar.get_height()), ha="center", va="bottom", fontsize=7
            )
        ax.set_ylim(*limits)
        ax.axhline(0, color="black", linewidth=0.5)
        ax.set_title(title, fontsize=10)
        ax.tick_params(axis="x", labelrotation=30, labelsize=8)
    fig.suptitle(f"Evaluation over {report.overall.n} samples", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
