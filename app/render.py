"""Small HTML fragments of the app. Every value that comes from a user or a file is escaped here."""

from __future__ import annotations

import time
from datetime import UTC, datetime
from html import escape
from typing import Any

from app.form import Preview
from curation.assignment import Progress
from schemas import ACTIONS, Action, Judgement, ParseResult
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


# ------------------------------------------------------------------------------------------------ adjudicate
_ATTRIBUTE_LABELS = {
    "environment": "environment",
    "crowd_density": "crowd",
    "route_options": "routes",
    "influential_pedestrians": "influential pedestrians",
    "static_obstacles": "obstacles",
}
_TIER_CLASS = {"adjudicate": "mx-tier-adjudicate", "review": "mx-tier-review", "auto": "mx-tier-auto"}


def when_text(when: datetime | None) -> str:
    """``YYYY-MM-DD HH:MM`` in the server's time zone (stored times without a zone are UTC)."""
    if when is None:
        return ""
    return (when if when.tzinfo else when.replace(tzinfo=UTC)).astimezone().strftime("%Y-%m-%d %H:%M")


def tier_tag(tier: str) -> str:
    return f'<span class="mx-tier {_TIER_CLASS.get(tier, "")}">{escape(tier)}</span>'


def case_header(item: Item, tier: str, key: str) -> str:
    """The item being adjudicated; ``data-item``/``data-key`` tell the keyboard script a new case is shown."""
    parts = [
        tier_tag(tier),
        f'<span class="mx-file">{escape(item.file_name)}</span>',
        f'<span class="mx-dim">{escape(item.id)}</span>',
    ]
    where = " · ".join(escape(str(v)) for v in (item.source, item.sequence_id) if v)
    if where:
        parts.append(f'<span class="mx-dim">{where}</span>')
    return f'<div class="mx-item" data-item="{escape(item.id)}" data-key="{escape(key)}">{" ".join(parts)}</div>'


def queue_position(position: int | None, tiers: dict[str, int]) -> str:
    """``3 of 12 waiting`` (``position`` is 1-based; None when the shown item is not waiting any more)."""
    total = sum(tiers.values())
    split = " · ".join(f"{n} {escape(tier)}" for tier, n in tiers.items() if n)
    where = f"<b>{position}</b> of <b>{total}</b> waiting" if position else f"<b>{total}</b> waiting"
    return f'<div class="mx-progress">{where}{f" <span class=mx-dim>({split})</span>" if split else ""}</div>'


def _chips(actions: list[Action], judgements: dict[Action, Judgement], only: set[Action]) -> str:
    chips = []
    for position, action in enumerate(actions, start=1):
        judgement = judgements.get(action)
        css = _JUDGEMENT_CLASS.get(judgement, "plain") if judgement else "plain"
        extra = " mx-only" if action in only else ""
        title = f"{judgement.value}" if judgement else ""
        if action in only:
            title += (", " if title else "") + "not in the other annotation"
        chips.append(
            f'<span class="mx-chip mx-{css}{extra}" title="{escape(title)}"><b>{position}</b>'
            f"{escape(action.value)}</span>"
        )
    excluded = [a for a in ACTIONS if judgements.get(a) is Judgement.EXCLUDED]
    chips += [f'<span class="mx-chip mx-out" title="excluded">{escape(a.value)}</span>' for a in excluded]
    return "".join(chips)


def _attribute_value(value: Any) -> str:
    if value is None:
        return "—"
    return str(value.value if hasattr(value, "value") else value)


def annotation_card(slot: str, annotation: Annotation, other: Annotation) -> str:
    """One annotation as the adjudicator sees it: who, ranking with judgements, attributes (differences marked)
    and the texts — all of it escaped, texts kept as plain text with their line breaks."""
    ranking = list(annotation.ranking or ())
    other_set = set(other.ranking or ())
    judgements = dict(annotation.judgements or {})
    tags = []
    if annotation.unsure:
        tags.append('<span class="mx-tag mx-warn">unsure</span>')
    if annotation.override_reason:
        tags.append('<span class="mx-tag mx-warn">order overridden</span>')
    if annotation.origin != "app":
        tags.append(f'<span class="mx-tag">{escape(annotation.origin)}</span>')
    meta = [f"submitted {escape(when_text(annotation.submitted_at))}", f"rev {annotation.revision}"]
    if annotation.active_seconds is not None:
        meta.append(f"{annotation.active_seconds:.0f} s")
    rows = []
    for name, label in _ATTRIBUTE_LABELS.items():
        mine, theirs = getattr(annotation.attributes, name), getattr(other.attributes, name)
        css = ' class="mx-diff"' if mine != theirs else ""
        rows.append(f"<span{css}><i>{escape(label)}</i> {escape(_attribute_value(mine))}</span>")
    notes = []
    if annotation.override_reason:
        notes.append(_text_block("Override reason", annotation.override_reason))
    if annotation.comment:
        notes.append(_text_block("Comment", annotation.comment))
    return (
        f'<div class="mx-card" data-slot="{escape(slot)}">'
        f'<div class="mx-card-head"><span class="mx-slot">{escape(slot)}</span>'
        f"<b>{escape(annotation.annotator)}</b>"
        f'<span class="mx-dim">{" · ".join(meta)}</span>{"".join(tags)}</div>'
        f'<div class="mx-ranking">{_chips(ranking, judgements, set(ranking) - other_set)}</div>'
        f'<div class="mx-attrs">{"".join(rows)}</div>'
        f"{_text_block('Scene', annotation.scene_description)}"
        f"{_text_block('Motion', annotation.motion_prediction)}"
        f"{''.join(notes)}</div>"
    )


def _text_block(label: str, text: str) -> str:
    return f'<div class="mx-text"><span class="mx-text-label">{escape(label)}</span>{escape(text)}</div>'


def suggestion_panel(consensus: dict[str, Any] | None, history: list[dict[str, Any]], stale: bool) -> str:
    """The consensus suggestion, why the item needs a person, earlier decisions and a stale-suggestion note."""
    if consensus is None:
        return notice("No consensus has been computed for this item yet (run `maction consensus`).", "error")
    ranking = [Action(a) for a in consensus.get("ranking") or []]
    chips = _chips(ranking, {}, set()) or '<span class="mx-missing">no action both annotators kept</span>'
    reasons = "".join(f"<li>{escape(str(r))}</li>" for r in consensus.get("reasons") or [])
    html = (
        f'<div class="mx-suggestion"><div class="mx-ranking"><span class="mx-label">Suggestion</span>{chips}</div>'
        f"{f'<ul class=mx-reasons>{reasons}</ul>' if reasons else ''}</div>"
    )
    if stale:
        html += notice(
            "An annotation changed after consensus was computed: run consensus again for a fresh suggestion.",
            "error",
        )
    for decision in history:
        html += (
            f'<div class="mx-history">Decided before: <b>{escape(str(decision.get("kind", "")))}</b> by '
            f"{escape(str(decision.get('decided_by', '')))} {escape(when_text(decision.get('decided_at')))} — "
            f"{escape(str(decision.get('reason', '')))}</div>"
        )
    return html


def decision_preview(parsed: ParseResult | None, key: Any) -> str:
    """The ranking the decision form would store, with whatever keeps it from being stored (None: nothing
    typed yet)."""
    chips = _chips(list(parsed.actions), {}, set()) if parsed else ""
    body = (
        f'<div class="mx-ranking"><span class="mx-label">Decision</span>'
        f"{chips or '<span class=mx-missing>type a ranking, e.g. 1.Move forward 2.Stop</span>'}</div>"
    )
    if parsed and parsed.issues:
        body += notice("; ".join(parsed.issues), "error")
    return f'<div data-for="{escape(str(key or ""))}">{body}</div>'


# ------------------------------------------------------------------------------------------------ dashboard
def _number(value: float | None, digits: int = 3) -> str:
    return "n/a" if value is None else f"{value:.{digits}f}"


def stat_tiles(title: str, tiles: list[tuple[str, Any, str]]) -> str:
    """A titled row of ``(label, value, note)`` tiles."""
    cells = "".join(
        f'<div class="mx-tile"><div class="mx-tile-value">{escape(str(value))}</div>'
        f'<div class="mx-tile-label">{escape(label)}</div>'
        f"{f'<div class=mx-tile-note>{escape(note)}</div>' if note else ''}</div>"
        for label, value, note in tiles
    )
    return f'<div class="mx-tiles-title">{escape(title)}</div><div class="mx-tiles">{cells}</div>'


def table(title: str, header: list[str], rows: list[list[Any]], empty: str = "nothing yet") -> str:
    """A compact table; every cell is escaped. Numeric columns (all but the first) are right-aligned."""
    head = "".join(f"<th>{escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{escape(str(c))}</td>" for c in row) + "</tr>" for row in rows)
    if not rows:
        body = f'<tr><td colspan="{len(header)}" class="mx-missing">{escape(empty)}</td></tr>'
    return (
        f'<div class="mx-table-box"><div class="mx-table-title">{escape(title)}</div>'
        f'<table class="mx-table"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>'
    )


def agreement_rows(agreement: dict[str, Any]) -> list[list[str]]:
    ci = agreement.get("alpha_masi_ci")
    interval = f"  [{ci[0]:.3f}, {ci[1]:.3f}]" if ci else ""
    return [
        ["items (two annotations)", str(agreement.get("items", 0))],
        ["Krippendorff α (MASI)", _number(agreement.get("alpha_masi")) + interval],
        ["α (Jaccard)", _number(agreement.get("alpha_jaccard"))],
        ["α (exact set)", _number(agreement.get("alpha_exact"))],
        ["exact set", _number(agreement.get("exact_set"))],
        ["exact ranking", _number(agreement.get("exact_ranking"))],
        ["top-1 agreement", _number(agreement.get("top1_agreement"))],
        ["top-1 Cohen κ", _number(agreement.get("top1_kappa"))],
        ["mean Jaccard", _number(agreement.get("mean_jaccard"))],
        ["mean Kendall K(½)", _number(agreement.get("mean_kendall"))],
    ]


def per_action_rows(agreement: dict[str, Any]) -> list[list[str]]:
    per_action = agreement.get("per_action") or {}
    return [
        [
            action.value,
            _number(per_action.get(action.value, {}).get("rate_a"), 2),
            _number(per_action.get(action.value, {}).get("rate_b"), 2),
            _number(per_action.get(action.value, {}).get("agreement"), 2),
            _number(per_action.get(action.value, {}).get("kappa"), 2),
            _number(per_action.get(action.value, {}).get("ac1"), 2),
        ]
        for action in ACTIONS
    ]


def seconds_text(seconds: float | None) -> str:
    if seconds is None:
        return "—"
    return f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.1f} min"
