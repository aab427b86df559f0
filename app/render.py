"""Small HTML fragments of the app. Every value that comes from a user or a file is escaped here."""

from __future__ import annotations

import time
from datetime import UTC, datetime
from html import escape
from typing import Any

from app.form import Preview
from curation.assignment import Progress
from schemas import ACTIONS, Judgement
from schemas.annotation import Annotation, AnnotationStatus, Item, User

_JUDGEMENT_CLASS = {Judgement.COMFORTABLE: "ok", Judgement.UNCOMFORTABLE: "meh", Judgement.EXCLUDED: "out"}


def user_badge(user: User | None) -> str:
    if user is None:
        return '<div class="mx-user">not signed in</div>'
    roles = ", ".join(sorted(r.value for r in user.roles)) or "no role"
    return f'<div class="mx-user"><b>{escape(user.name)}</b> <span class="mx-dim">{escape(roles)}</span></div>'


def item_header(item: Item, annotation: Annotation | None, editing: bool, key: str) -> str:
    parts = [
        f'<span class="mx-file">{escape(item.file_name)}</span>',
        f'<span class="mx-dim">{escape(item.id)}</span>',
    ]
    where = " · ".join(escape(str(v)) for v in (item.source, item.sequence_id) if v)
    if where:
        parts.append(f'<span class="mx-dim">{where}</span>')
    if editing and annotation is not None:
        if annotation.status is AnnotationStatus.SKIPPED:
            parts.append('<span class="mx-tag">skipped earlier</span>')
        elif annotation.status is AnnotationStatus.SUBMITTED:
            parts.append(f'<span class="mx-tag">editing revision {annotation.revision}</span>')
    return f'<div class="mx-item" data-item="{escape(item.id)}" data-key="{escape(key)}">{" ".join(parts)}</div>'


def progress_line(progress: Progress | None) -> str:
    if progress is None:
        return ""
    return f'<div class="mx-progress"><b>{progress.done}</b> done · <b>{progress.remaining}</b> remaining</div>'


def clock_time(when: datetime | None) -> str:
    """``HH:MM:SS`` in the server's time zone (stored times without a zone are UTC)."""
    if when is None:
        return ""
    return (when if when.tzinfo else when.replace(tzinfo=UTC)).astimezone().strftime("%H:%M:%S")


def save_state(key: Any, kind: str, text: str, when: datetime | None = None, *, reply: bool = False) -> str:
    """The draft indicator for the item ``key``: ``kind`` is ``saved``, ``error`` or ``info``.

    Each fragment differs from the last (so the browser always sees an update), and names its item: a reply
    that arrives after the page moved on to another item is hidden by the keyboard script, never shown as if
    it were about the new one. ``reply`` marks the answer to an autosave (the autosave script waits for it).
    """
    stamp = f" {clock_time(when)}" if when else ""
    return (
        f'<div class="mx-save mx-{escape(kind)}" data-for="{escape(str(key or ""))}" '
        f'data-reply="{"autosave" if reply else ""}" data-n="{time.perf_counter_ns()}">'
        f"{escape(text)}{escape(stamp)}</div>"
    )


def notice(text: str, kind: str = "info") -> str:
    return f'<div class="mx-notice mx-{escape(kind)}">{escape(text)}</div>' if text else ""


def ranking_panel(preview: Preview, key: Any) -> str:
    """The ranking that would be submitted now, with each action's judgement, or what is still missing."""
    return f'<div data-for="{escape(str(key or ""))}">{_ranking(preview)}</div>'


def _ranking(preview: Preview) -> str:
    if preview.ranking is None:
        return (
            '<div class="mx-ranking"><span class="mx-label">Ranking</span>'
            f'<span class="mx-missing">{escape(preview.problem)}</span></div>'
        )
    chips = []
    for position, action in enumerate(preview.ranking, start=1):
        css = _JUDGEMENT_CLASS.get(preview.judgements.get(action, Judgement.COMFORTABLE), "ok")
        chips.append(f'<span class="mx-chip mx-{css}"><b>{position}</b>{escape(action.value)}</span>')
    out = [a for a in ACTIONS if preview.judgements.get(a) is Judgement.EXCLUDED]
    excluded = "".join(f'<span class="mx-chip mx-out">{escape(a.value)}</span>' for a in out)
    label = "Ranking (override)" if preview.overridden else "Ranking"
    html = f'<div class="mx-ranking"><span class="mx-label">{label}</span>{"".join(chips)}{excluded}</div>'
    if preview.deviations:
        items = "".join(f"<li>{escape(d)}</li>" for d in preview.deviations)
        html += f'<div class="mx-deviations">Deviates from the protocol (give a reason):<ul>{items}</ul></div>'
    if preview.problem:
        html += notice(preview.problem, "error")
    return html
