"""The Gradio app over a project store: ``build_app`` (the Blocks), ``launch_kwargs`` (how to serve them safely)
and ``serve`` (what ``maction serve`` runs).

The page is the same for everyone; what a user sees is decided on the server when the page loads, from their
roles: annotators get the Annotate view, adjudicators the Adjudicate view, maintainers the Dashboard. Every
handler re-derives the user from the authenticated request (and the library checks the role once more).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from html import escape
from pathlib import Path
from typing import Any

import gradio as gr
from starlette.middleware import Middleware

from app.adjudicate import AdjudicateHandlers
from app.adjudicate_view import AdjudicateView, build_adjudicate_view
from app.annotate import AnnotateHandlers
from app.annotate_view import AnnotateView, build_annotate_view
from app.auth import LoginGate, current_user
from app.dashboard import DashboardHandlers, DashboardView, build_dashboard_view
from app.guard import RequestGuard, SessionOwners
from app.render import notice, user_badge
from curation.project import Project
from schemas.annotation import Role

_HERE = Path(__file__).parent
CONCURRENCY_GROUP = "project"
"""All handlers share one concurrency limit (``server.concurrency``): they all talk to the same database."""


@dataclass(frozen=True)
class Section:
    """One tab of the app, shown to the users holding ``role``."""

    id: str
    title: str
    role: Role


SECTIONS = (
    Section("annotate", "Annotate", Role.ANNOTATOR),
    Section("adjudicate", "Adjudicate", Role.ADJUDICATOR),
    Section("dashboard", "Dashboard", Role.MAINTAINER),
)


def _private(**kwargs: Any) -> dict[str, Any]:
    """Event options shared by every handler: hidden from API docs, one concurrency pool, no spinners."""
    return {
        "api_visibility": "private",
        "concurrency_id": CONCURRENCY_GROUP,
        "show_progress": "hidden",
        **kwargs,
    }


def _wire_annotate(view: AnnotateView, handlers: AnnotateHandlers) -> None:
    outputs = view.outputs()
    form = [view.item_key, *view.inputs]
    # autosave.js clicks the hidden autosave button after edits (debounced, one save in flight at a time), and
    # holds back submit/skip/back until the last save has answered: no reply ever lands on another item.
    view.autosave_button.click(
        handlers.autosave,
        inputs=form,
        outputs=[view.save_state, view.ranking],
        **_private(trigger_mode="multiple"),
    )
    leave = _private()
    view.submit_button.click(handlers.submit, inputs=form, outputs=outputs, **leave)
    gr.on(
        triggers=[view.skip_button.click, view.skip_reason.submit],
        fn=handlers.skip,
        inputs=[view.item_key, view.skip_reason],
        outputs=outputs,
        **leave,
    )
    view.back_button.click(handlers.back, inputs=[view.item_key], outputs=outputs, **leave)
    view.resume_button.click(handlers.resume, inputs=[view.item_key], outputs=outputs, **leave)


def _wire_adjudicate(view: AdjudicateView, handlers: AdjudicateHandlers) -> None:
    outputs = view.outputs()
    form = [view.item_key, *view.inputs]
    decide = _private()
    view.accept_a_button.click(handlers.accept_a, inputs=form, outputs=outputs, **decide)
    view.accept_b_button.click(handlers.accept_b, inputs=form, outputs=outputs, **decide)
    view.accept_suggestion_button.click(handlers.accept_suggestion, inputs=form, outputs=outputs, **decide)
    view.save_button.click(handlers.save_edit, inputs=form, outputs=outputs, **decide)
    view.next_button.click(handlers.next, inputs=[view.item_key], outputs=outputs, **decide)
    view.previous_button.click(handlers.previous, inputs=[view.item_key], outputs=outputs, **decide)
    view.queue.input(handlers.jump, inputs=[view.queue], outputs=outputs, **decide)
    view.fields["ranking"].input(
        handlers.preview,
        inputs=[view.item_key, view.fields["ranking"]],
        outputs=[view.preview],
        **_private(trigger_mode="always_last"),
    )


def _wire_dashboard(view: DashboardView, handlers: DashboardHandlers, tabs: dict[str, gr.Tab]) -> None:
    outputs = view.outputs()
    view.refresh_button.click(handlers.refresh, outputs=outputs, **_private())
    view.timer.tick(handlers.refresh, outputs=outputs, **_private())
    # the timer runs only while the dashboard tab is open
    tabs["dashboard"].select(handlers.opened, outputs=[*outputs, view.timer], **_private())
    for section in SECTIONS:
        if section.id != "dashboard":
            tabs[section.id].select(handlers.left, outputs=[view.timer], **_private())


@dataclass
class MactionApp:
    """The built app: its Blocks plus handles on the parts that tests and later views need."""

    project: Project
    blocks: gr.Blocks
    view: AnnotateView
    annotate: AnnotateHandlers
    adjudicate_view: AdjudicateView
    adjudicate: AdjudicateHandlers
    dashboard_view: DashboardView
    dashboard: DashboardHandlers
    badge: gr.HTML
    no_access: gr.HTML
    tab_bar: gr.Tabs
    tabs: dict[str, gr.Tab]

    def on_load(self, request: gr.Request) -> dict[Any, Any]:
        """Show each user the sections of their roles; nothing at all for anyone else."""
        user = current_user(self.project, request)
        roles = user.roles if user is not None else frozenset()
        outputs: dict[Any, Any] = {self.badge: user_badge(user)}
        for section in SECTIONS:
            outputs[self.tabs[section.id]] = gr.update(visible=section.role in roles)
        mine = [section.id for section in SECTIONS if section.role in roles]
        outputs[self.tab_bar] = gr.update(selected=mine[0] if mine else None, visible=bool(mine))
        outputs[self.no_access] = gr.update(
            visible=not roles, value=notice("This account has no access to this project.", "error")
        )
        if Role.ANNOTATOR in roles:
            outputs.update(self.annotate.load(request))
        if Role.ADJUDICATOR in roles:
            outputs.update(self.adjudicate.load(request))
        if mine and mine[0] == "dashboard":  # otherwise it loads when its tab is opened
            outputs.update(self.dashboard.opened(request))
        return outputs

    def load_outputs(self) -> list[Any]:
        return [
            self.badge,
            self.no_access,
            self.tab_bar,
            *self.tabs.values(),
            *self.view.outputs(),
            *self.adjudicate_view.outputs(),
            *self.dashboard_view.outputs(),
            self.dashboard_view.timer,
        ]


def _tab(section_id: str) -> gr.Tab:
    """The (hidden until the page loads) tab of one of the ``SECTIONS``."""
    section = next(s for s in SECTIONS if s.id == section_id)
    return gr.Tab(section.title, id=section.id, visible=False, elem_id=f"mx-tab-{section.id}")


def create_app(project: Project) -> MactionApp:
    """Build the app for ``project``: the page layout, its handlers and their wiring."""
    title = f"maction · {project.config.project.name}"
    with gr.Blocks(title=title, analytics_enabled=False, fill_width=True) as blocks:
        with gr.Row(elem_classes=["mx-header"], equal_height=True):
            gr.HTML(f'<div class="mx-brand">maction <span>{escape(project.config.project.name)}</span></div>')
            badge = gr.HTML("", elem_id="mx-user")
            logout = gr.Button("Log out", size="sm", elem_id="mx-logout", scale=0, min_width=90)
        no_access = gr.HTML("", visible=False, elem_id="mx-no-access")
        tabs: dict[str, gr.Tab] = {}
        with gr.Tabs(elem_id="mx-tabs") as tab_bar:
            with _tab("annotate") as tabs["annotate"]:
                view = build_annotate_view(project)
            with _tab("adjudicate") as tabs["adjudicate"]:
                adjudicate_view = build_adjudicate_view(project)
            with _tab("dashboard") as tabs["dashboard"]:
                dashboard_view = build_dashboard_view()
        assert [section.id for section in SECTIONS] == list(tabs)
        handlers = AnnotateHandlers(project, view)
        adjudicate = AdjudicateHandlers(project, adjudicate_view)
        dashboard = DashboardHandlers(project, dashboard_view)
        _wire_annotate(view, handlers)
        _wire_adjudicate(adjudicate_view, adjudicate)
        _wire_dashboard(dashboard_view, dashboard, tabs)
        app = MactionApp(
            project,
            blocks,
            view,
            handlers,
            adjudicate_view,
            adjudicate,
            dashboard_view,
            dashboard,
            badge,
            no_access,
            tab_bar,
            tabs,
        )
        blocks.load(app.on_load, outputs=app.load_outputs(), **_private())
        logout.click(handlers.release, inputs=[view.item_key], outputs=[], **_private()).then(
            None, js="() => { window.location.href = 'logout'; }"
        )
    blocks.queue(api_open=False, default_concurrency_limit=project.config.server.concurrency)
    return app


def build_app(project: Project) -> gr.Blocks:
    """The app's Blocks for ``project`` (launch them with :func:`launch_kwargs`)."""
    return create_app(project).blocks


def theme() -> gr.themes.Base:
    """Gradio's default look with system fonts (nothing fetched from the internet)."""
    return gr.themes.Default(
        primary_hue="blue",
        neutral_hue="slate",
        radius_size="sm",
        spacing_size="sm",
        text_size="sm",
        font=["system-ui", "-apple-system", "Segoe UI", "Roboto", "sans-serif"],
        font_mono=["ui-monospace", "SFMono-Regular", "Menlo", "monospace"],
    )


def launch_kwargs(project: Project, host: str | None = None, port: int | None = None) -> dict[str, Any]:
    """Keyword arguments for ``Blocks.launch``: login, the gate, only the display cache servable, no extras."""
    display_dir = project.display_dir.resolve()
    display_dir.mkdir(parents=True, exist_ok=True)
    scripts = "".join(
        f"<script>{(_HERE / name).read_text(encoding='utf-8')}</script>" for name in ("keyboard.js", "autosave.js")
    )
    return {
        "auth": LoginGate(project).login,
        "auth_message": "Sign in with the account your project maintainer gave you.",
        "server_name": host or project.config.server.host,
        "server_port": port or project.config.server.port,
        "allowed_paths": [str(display_dir)],
        "blocked_paths": [str(project.media_dir.resolve()), str((project.root / "maction.db").resolve())],
        "app_kwargs": {
            "openapi_url": None,
            "docs_url": None,
            "redoc_url": None,
            "middleware": [Middleware(RequestGuard, owners=SessionOwners())],
        },
        "enable_monitoring": False,
        "footer_links": [],
        "run_history": False,
        "mcp_server": False,
        "ssr_mode": False,
        "pwa": False,
        "share": False,
        "show_error": False,
        "max_file_size": "1mb",
        "theme": theme(),
        "css": (_HERE / "style.css").read_text(encoding="utf-8"),
        "head": scripts,
        "quiet": True,
    }


def _server_environment(project: Project) -> None:
    """Process settings Gradio reads when the app is built: no telemetry, and its file cache (the only other
    place it serves files from) inside the project's derived ``cache/`` rather than a temp dir shared by every
    Gradio app of this machine's user. An explicit ``GRADIO_TEMP_DIR`` is respected."""
    os.environ.setdefault("GRADIO_ANALYTICS_ENABLED", "False")
    os.environ.setdefault("HF_HUB_DISABLE_TELEMETRY", "1")
    os.environ.setdefault("GRADIO_TEMP_DIR", str((project.root / "cache" / "gradio").resolve()))


def serve(project_dir: Path, host: str | None = None, port: int | None = None, *, block: bool = True) -> gr.Blocks:
    """Serve the project at ``http://host:port`` (default from the project's ``[server]`` settings).

    With ``block=False`` the server runs in a background thread and the launched Blocks are returned (call
    ``.close()`` to stop); otherwise this returns only when the server is stopped (Ctrl+C).
    """
    project = Project.open(Path(project_dir))
    _server_environment(project)
    blocks = build_app(project)
    kwargs = launch_kwargs(project, host, port)
    blocks.launch(prevent_thread_lock=True, **kwargs)
    if not block:
        return blocks
    print(f"maction: serving {project.root} at {blocks.local_url} (Ctrl+C to stop)", flush=True)
    try:
        blocks.block_thread()
    finally:
        blocks.close()
        project.close()
    return blocks
