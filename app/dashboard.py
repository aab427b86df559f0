"""The maintainer's Dashboard (SPEC §9): progress, annotator pace, agreement with its plots, consensus tiers and
the label distributions — one library call (``dashboard_summary``, which checks the maintainer role itself),
refreshed by a button and every ``REFRESH_SECONDS`` while the tab is open.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import TYPE_CHECKING, Any

import gradio as gr

from app.auth import current_user, has_role
from app.render import (
    agreement_rows,
    clock_time,
    notice,
    per_action_rows,
    seconds_text,
    stat_tiles,
    table,
)
from curation.agreement_report import plot_cooccurrence, plot_per_action, plot_set_sizes
from curation.dashboard import dashboard_summary
from curation.errors import CurationError
from curation.project import Project
from schemas.annotation import Role, User

if TYPE_CHECKING:
    from matplotlib.figure import Figure

Outputs = dict[Any, Any]

REFRESH_SECONDS = 30.0
"""How often an open dashboard refreshes itself."""
BOOTSTRAP = 200
"""Resamples for the α-MASI interval on the dashboard (kept small: it is redrawn on every refresh)."""


@dataclass
class DashboardView:
    """Handles on the Dashboard's components, for wiring events and for tests."""

    updated: gr.HTML
    refresh_button: gr.Button
    timer: gr.Timer
    content: gr.Column
    denied: gr.HTML
    progress: gr.HTML
    consensus: gr.HTML
    annotators: gr.HTML
    agreement: gr.HTML
    per_action: gr.HTML
    plots: dict[str, gr.Plot]

    def outputs(self) -> list[Any]:
        """Every component a refresh may update."""
        return [
            self.updated,
            self.content,
            self.denied,
            self.progress,
            self.consensus,
            self.annotators,
            self.agreement,
            self.per_action,
            *self.plots.values(),
        ]


PLOTS = ("per_action", "cooccurrence", "set_sizes", "actions", "sizes_all", "difficulty")


def build_dashboard_view() -> DashboardView:
    """Create the view's components inside the current Blocks context."""
    with gr.Row(elem_classes=["mx-toolbar"], elem_id="mx-dash-toolbar"):
        updated = gr.HTML("", elem_id="mx-dash-updated")
        refresh_button = gr.Button("Refresh", size="sm", elem_id="mx-dash-refresh", scale=0, min_width=90)
    timer = gr.Timer(REFRESH_SECONDS, active=False)
    denied = gr.HTML("", visible=False, elem_id="mx-dash-denied")
    plots: dict[str, gr.Plot] = {}
    with gr.Column(visible=False, elem_id="mx-dash", elem_classes=["mx-dash"]) as content:
        with gr.Row(equal_height=True):
            progress = gr.HTML("", elem_id="mx-dash-progress")
            consensus = gr.HTML("", elem_id="mx-dash-consensus")
        with gr.Row(equal_height=True):
            annotators = gr.HTML("", elem_id="mx-dash-annotators")
            agreement = gr.HTML("", elem_id="mx-dash-agreement")
            per_action = gr.HTML("", elem_id="mx-dash-per-action")
        with gr.Row(equal_height=False, elem_classes=["mx-plots"]):
            for name, scale in zip(PLOTS[:3], (4, 3, 3), strict=True):
                plots[name] = _plot(name, scale)
        with gr.Row(equal_height=False, elem_classes=["mx-plots"]):
            for name in PLOTS[3:]:
                plots[name] = _plot(name)
    return DashboardView(
        updated=updated,
        refresh_button=refresh_button,
        timer=timer,
        content=content,
        denied=denied,
        progress=progress,
        consensus=consensus,
        annotators=annotators,
        agreement=agreement,
        per_action=per_action,
        plots=plots,
    )


def _plot(name: str, scale: int = 1) -> gr.Plot:
    return gr.Plot(
        format="png",
        show_label=False,
        container=False,
        scale=scale,
        elem_id=f"mx-plot-{name}",
        elem_classes=["mx-plot"],
    )


class DashboardHandlers:
    """The event handlers of one Dashboard over one project."""

    def __init__(self, project: Project, view: DashboardView) -> None:
        self.project = project
        self.view = view
        self._drawing = threading.Lock()  # pyplot's figure registry is not thread-safe

    def maintainer(self, request: Any) -> User | None:
        """The caller, if they are an active maintainer (else None: they get nothing)."""
        user = current_user(self.project, request)
        return user if has_role(user, Role.MAINTAINER) else None

    def _denied(self, text: str) -> Outputs:
        v = self.view
        cleared: Outputs = {v.updated: "", v.content: gr.update(visible=False)}
        cleared |= {c: "" for c in (v.progress, v.consensus, v.annotators, v.agreement, v.per_action)}
        cleared |= dict.fromkeys(v.plots.values())
        return cleared | {v.denied: gr.update(visible=True, value=notice(text, "error"))}

    def refresh(self, request: gr.Request) -> Outputs:
        """Everything on the dashboard, as it stands now."""
        user = self.maintainer(request)
        if user is None:
            return self._denied("The dashboard needs the maintainer role.")
        try:
            summary = dashboard_summary(self.project, user.name, bootstrap=BOOTSTRAP)
        except CurationError as e:
            return self._denied(str(e))
        v = self.view
        return {
            v.updated: _updated_line(),
            v.content: gr.update(visible=True),
            v.denied: gr.update(visible=False, value=""),
            v.progress: _progress_tiles(summary),
            v.consensus: _consensus_tiles(summary),
            v.annotators: table(
                "Annotators",
                ["annotator", "submitted", "median time / item"],
                [
                    [a["annotator"], a["submitted"], seconds_text(a["median_seconds"])]
                    for a in summary["annotators"]
                ],
                empty="no submitted annotations yet",
            ),
            v.agreement: table(
                "Agreement (slot A vs B)", ["measure", "value"], agreement_rows(summary["agreement"])
            ),
            v.per_action: table(
                "Per action (included)",
                ["action", "rate A", "rate B", "agree", "κ", "AC1"],
                per_action_rows(summary["agreement"]),
            ),
            **dict(zip(v.plots.values(), self._figures(summary), strict=True)),
        }

    def opened(self, request: gr.Request) -> Outputs:
        """The tab was opened: refresh now, then every ``REFRESH_SECONDS``."""
        outputs = self.refresh(request)
        active = self.maintainer(request) is not None
        return outputs | {self.view.timer: gr.Timer(REFRESH_SECONDS, active=active)}

    def left(self) -> Outputs:
        """Another tab was opened: stop refreshing."""
        return {self.view.timer: gr.Timer(REFRESH_SECONDS, active=False)}

    def _figures(self, summary: dict[str, Any]) -> list[Figure]:
        """The six plots in ``PLOTS`` order, drawn one dashboard at a time and released from pyplot at once
        (Gradio renders them to PNG after the handler returns)."""
        report = summary["_report"]
        with self._drawing:
            if summary["agreement"].get("items"):
                agreement = [plot_per_action(report), plot_cooccurrence(report), plot_set_sizes(report)]
            else:
                agreement = [
                    message_figure(title, "no item has two annotations yet")
                    for title in ("Per-action agreement", "Action co-occurrence", "Set sizes")
                ]
            figures = [
                *agreement,
                bar_figure(
                    "Actions in submitted rankings", summary["actions"], short=True, empty="no annotation yet"
                ),
                bar_figure(
                    "Set sizes (all submitted)",
                    summary["set_sizes"],
                    xlabel="actions in the ranked subset",
                    empty="no annotation yet",
                ),
                bar_figure(
                    "Difficulty (resolved items)",
                    summary["difficulty"],
                    empty="no item tagged yet (maction difficulty)",
                ),
            ]
            for figure in figures:
                _pyplot().close(figure)
        return figures


def _updated_line() -> str:
    return (
        f'<div class="mx-dim">Updated {clock_time(datetime.now(UTC))} · refreshes every '
        f"{REFRESH_SECONDS:.0f} s while open</div>"
    )


def _progress_tiles(summary: dict[str, Any]) -> str:
    status = summary["status"]
    by_count = status["by_count"]
    return stat_tiles(
        "Progress",
        [
            ("items", status["items"], ""),
            ("no annotation", by_count.get("0", 0), ""),
            ("one annotation", by_count.get("1", 0), ""),
            ("2+ annotations", by_count.get("2", 0), ""),
            ("submitted", status["annotations"], f"{status['by_status'].get('draft', 0)} drafts"),
            ("skipped", status["by_status"].get("skipped", 0), ""),
        ],
    )


def _consensus_tiles(summary: dict[str, Any]) -> str:
    tiers = summary["consensus"]
    waiting = tiers.get("review", 0) + tiers.get("adjudicate", 0)
    return stat_tiles(
        "Consensus",
        [
            ("auto", tiers.get("auto", 0), "no person needed"),
            ("review", tiers.get("review", 0), "tier"),
            ("adjudicate", tiers.get("adjudicate", 0), "tier"),
            ("resolved", tiers.get("resolved", 0), f"{max(waiting - _decided(tiers), 0)} waiting"),
        ],
    )


def _decided(tiers: dict[str, int]) -> int:
    """Resolved items that needed a person (resolved minus the ``auto`` ones)."""
    return max(tiers.get("resolved", 0) - tiers.get("auto", 0), 0)


def bar_figure(
    title: str, counts: dict[str, int], *, xlabel: str = "", short: bool = False, empty: str = "nothing yet"
) -> Figure:
    """A small bar chart of ``counts`` in their given order, each bar labelled with its count."""
    if not any(counts.values()):
        return message_figure(title, empty)
    plt = _pyplot()
    labels = [name.replace("Move ", "") if short else name for name in counts]
    fig, ax = plt.subplots(figsize=(5.4, 3.0), dpi=110)
    bars = ax.bar(labels, list(counts.values()), color="#3b6ea5")
    ax.bar_label(bars, fontsize=8, padding=2)
    ax.set_title(title, fontsize=10)
    ax.set_ylabel("count", fontsize=8)
    if xlabel:
        ax.set_xlabel(xlabel, fontsize=8)
    ax.tick_params(axis="x", labelsize=8, rotation=20 if short else 0)
    ax.tick_params(axis="y", labelsize=8)
    ax.set_ylim(0, max(counts.values()) * 1.18)
    ax.spines[["top", "right"]].set_visible(False)
    fig.tight_layout()
    return fig


def message_figure(title: str, text: str) -> Figure:
    """A plot-sized placeholder saying why there is nothing to draw yet."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.4, 3.0), dpi=110)
    ax.set_title(title, fontsize=10)
    ax.text(0.5, 0.5, text, ha="center", va="center", fontsize=9, color="#64748b", transform=ax.transAxes)
    ax.set_axis_off()
    return fig


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
