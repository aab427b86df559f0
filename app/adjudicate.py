"""Handlers of the Adjudicate view: who is asking (from the request), one library call, render.

Every handler re-derives the user from the authenticated request; the library (``adjudication_queue``,
``adjudication_case``, ``record_decision``) checks the adjudicator role itself, so a caller without it gets
nothing but a refusal. The case on screen travels with the form as a hidden key
(``item_id:decisions:revision_a:revision_b``); a decision is recorded only when the case is still what the
adjudicator saw, so a double click or a colleague's decision in the meantime is never silently overwritten.
What "accept A / B / suggestion" stores is always read again on the server, never taken from the browser.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

import gradio as gr

from app.adjudicate_view import DECISION_FIELDS, AdjudicateView
from app.auth import current_user, has_role
from app.display import try_display_copy
from app.form import (
    CROWD_CHOICES,
    ENVIRONMENT_CHOICES,
    OBSTACLE_CHOICES,
    FormError,
    form_choice,
    form_count,
    form_text,
)
from app.render import (
    annotation_card,
    case_header,
    clock_time,
    decision_preview,
    notice,
    queue_position,
    suggestion_panel,
)
from curation.errors import CurationError
from curation.project import Project
from curation.resolution import TIER_ORDER, adjudication_case, adjudication_queue, record_decision
from schemas import format_ranking, parse_ranking
from schemas.annotation import SCENE_ATTRIBUTE_NAMES, Annotation, Role, User
from schemas.records import DecisionKind

Outputs = dict[Any, Any]

KIND_LABELS = {
    DecisionKind.ACCEPT_A: "accepted A",
    DecisionKind.ACCEPT_B: "accepted B",
    DecisionKind.ACCEPT_SUGGESTION: "accepted the suggestion",
    DecisionKind.EDIT: "saved an edit",
}


@dataclass(frozen=True)
class CaseKey:
    """What the adjudicator saw: the item, how many decisions it had, and the two annotations' revisions."""

    item_id: str
    decisions: int
    revision_a: int
    revision_b: int

    def __str__(self) -> str:
        return f"{self.item_id}:{self.decisions}:{self.revision_a}:{self.revision_b}"

    @classmethod
    def of(cls, case: dict[str, Any]) -> CaseKey:
        return cls(case["item"].id, len(case["decisions"]), case["a"].revision, case["b"].revision)

    @classmethod
    def parse(cls, key: Any) -> CaseKey | None:
        if not isinstance(key, str) or len(key) > 120:
            return None
        item_id, *numbers = key.split(":")
        if len(numbers) != 3 or not item_id or not all(n.isdigit() for n in numbers):
            return None
        return cls(item_id, *(int(n) for n in numbers))


@dataclass(frozen=True)
class DecisionForm:
    """The decision form as sent by a browser (or anyone): coerced here, validated by the library."""

    ranking: str
    scene_description: str
    motion_prediction: str
    attributes: dict[str, Any]
    reason: str

    @classmethod
    def from_inputs(cls, values: tuple[Any, ...] | list[Any]) -> DecisionForm:
        if len(values) != len(DECISION_FIELDS):
            raise FormError(f"expected {len(DECISION_FIELDS)} form values, got {len(values)}")
        raw = dict(zip(DECISION_FIELDS, values, strict=True))
        attributes = {
            "environment": form_choice(raw["environment"], ENVIRONMENT_CHOICES),
            "crowd_density": form_choice(raw["crowd_density"], CROWD_CHOICES),
            "route_options": form_count(raw["route_options"], "route options"),
            "influential_pedestrians": form_count(raw["influential_pedestrians"], "influential pedestrians"),
            "static_obstacles": form_choice(raw["static_obstacles"], OBSTACLE_CHOICES),
        }
        return cls(
            ranking=form_text(raw["ranking"]),
            scene_description=form_text(raw["scene_description"]),
            motion_prediction=form_text(raw["motion_prediction"]),
            attributes=attributes,
            reason=form_text(raw["reason"]),
        )

    def decision_data(self) -> dict[str, Any]:
        """Plain data for ``record_decision`` (kind ``edit``)."""
        return {
            "ranking": self.ranking,
            "scene_description": self.scene_description,
            "motion_prediction": self.motion_prediction,
            "attributes": {k: v for k, v in self.attributes.items() if v is not None},
            "reason": self.reason,
        }


assert set(SCENE_ATTRIBUTE_NAMES) <= set(DECISION_FIELDS)


def _decision_data(kind: DecisionKind, case: dict[str, Any], form: DecisionForm) -> dict[str, Any]:
    """What a decision of ``kind`` stores: read again from the case on the server, or (an edit) the form."""
    if kind is DecisionKind.ACCEPT_A:
        return _annotation_data(case["a"])
    if kind is DecisionKind.ACCEPT_B:
        return _annotation_data(case["b"])
    if kind is DecisionKind.ACCEPT_SUGGESTION:
        return _suggestion_data(case["consensus"])
    return form.decision_data()


def _annotation_data(annotation: Annotation) -> dict[str, Any]:
    """Everything of one annotation that a decision stores (``accept A`` / ``accept B``)."""
    return {
        "ranking": list(annotation.ranking.names if annotation.ranking else []),
        "scene_description": annotation.scene_description,
        "motion_prediction": annotation.motion_prediction,
        "attributes": annotation.attributes.model_dump(mode="json"),
    }


def _suggestion_data(consensus: dict[str, Any] | None) -> dict[str, Any]:
    consensus = consensus or {}
    return {
        "ranking": list(consensus.get("ranking") or []),
        "scene_description": consensus.get("scene_description", ""),
        "motion_prediction": consensus.get("motion_prediction", ""),
        "attributes": dict(consensus.get("attributes") or {}),
    }


def _stale(case: dict[str, Any]) -> bool:
    """Whether the annotations changed after the suggestion was computed from them."""
    sources = (case["consensus"] or {}).get("sources") or []
    shown = [(case["a"].id, case["a"].revision), (case["b"].id, case["b"].revision)]
    return bool(sources) and [tuple(s) for s in sources] != shown


class AdjudicateHandlers:
    """The event handlers of one Adjudicate view over one project."""

    def __init__(self, project: Project, view: AdjudicateView) -> None:
        self.project = project
        self.view = view

    # ------------------------------------------------------------------------------------------ identity
    def adjudicator(self, request: Any) -> User | None:
        """The caller, if they are an active adjudicator (else None: they get nothing)."""
        user = current_user(self.project, request)
        return user if has_role(user, Role.ADJUDICATOR) else None

    def _denied(self) -> Outputs:
        v = self.view
        return {
            v.item_key: "",
            v.item: "",
            v.position: "",
            v.queue: gr.update(choices=[], value=None),
            v.work_area: gr.update(visible=False),
            v.done_panel: gr.update(
                visible=True, value=notice("Adjudicating needs the adjudicator role.", "error")
            ),
        }

    def _failure(self, text: str) -> Outputs:
        """An error line that keeps everything the adjudicator typed."""
        return {self.view.message: notice(text, "error")}

    # ------------------------------------------------------------------------------------------ screens
    def _screen(self, queue: list[dict[str, Any]], case: dict[str, Any], done: str = "") -> Outputs:
        v = self.view
        item = case["item"]
        consensus = case["consensus"] or {}
        key = str(CaseKey.of(case))
        ids = [entry["item"] for entry in queue]
        position = ids.index(item.id) + 1 if item.id in ids else None
        tiers = Counter(entry["tier"] for entry in queue)
        image, problem = try_display_copy(self.project, item)
        ranking = format_ranking(consensus.get("ranking") or [])
        attributes = consensus.get("attributes") or {}
        outputs: Outputs = {
            v.item_key: key,
            v.item: case_header(item, str(consensus.get("tier", "")), key),
            v.position: queue_position(position, {tier: tiers.get(tier, 0) for tier in TIER_ORDER}),
            v.message: notice(done, "saved"),
            v.queue: gr.update(choices=_queue_choices(queue), value=item.id if position else None),
            v.work_area: gr.update(visible=True),
            v.done_panel: gr.update(visible=False, value=""),
            v.image: str(image) if image else None,
            v.notice: notice(problem, "error"),
            v.suggestion: suggestion_panel(case["consensus"], case["decisions"], _stale(case)),
            v.card_a: annotation_card("A", case["a"], case["b"]),
            v.card_b: annotation_card("B", case["b"], case["a"]),
            v.preview: decision_preview(parse_ranking(ranking) if ranking else None, key),
            v.accept_suggestion_button: gr.update(interactive=bool(ranking)),
        }
        form = {
            "ranking": ranking,
            "scene_description": consensus.get("scene_description", ""),
            "motion_prediction": consensus.get("motion_prediction", ""),
            **{name: attributes.get(name) for name in SCENE_ATTRIBUTE_NAMES},
            "reason": "",
        }
        outputs.update(zip(v.inputs, [form[name] for name in DECISION_FIELDS], strict=True))
        return outputs

    def _empty(self, done: str = "") -> Outputs:
        v = self.view
        return {
            v.item_key: "",
            v.item: "",
            v.position: queue_position(None, dict.fromkeys(TIER_ORDER, 0)),
            v.message: notice(done, "saved"),
            v.queue: gr.update(choices=[], value=None),
            v.work_area: gr.update(visible=False),
            v.done_panel: gr.update(visible=True, value=notice("Nothing is waiting for adjudication.", "info")),
        }

    def _show(
        self, user: User, item_id: str | None = None, done: str = "", *, after: tuple[list[str], str] | None = None
    ) -> Outputs:
        """The case of ``item_id`` with the queue as it stands now. Without an id: the item that followed the
        one just decided (``after`` = the queue before the decision, the decided item), else the first one."""
        try:
            queue = adjudication_queue(self.project, user.name)
            if item_id is None:
                item_id = _following(queue, *(after or ([], None)))
            if item_id is None:
                return self._empty(done)
            case = adjudication_case(self.project, user.name, item_id)
        except CurationError as e:
            return self._failure(str(e))
        return self._screen(queue, case, done)

    # ------------------------------------------------------------------------------------------ events
    def load(self, request: gr.Request) -> Outputs:
        """The first item waiting (``adjudicate`` tier first, then ``review``)."""
        user = self.adjudicator(request)
        if user is None:
            return self._denied()
        return self._show(user, None)

    def jump(self, request: gr.Request, item_id: Any) -> Outputs:
        """Open the item chosen in the queue list."""
        user = self.adjudicator(request)
        if user is None:
            return self._denied()
        if not isinstance(item_id, str) or not item_id:
            return self._failure("Choose an item of the queue.")
        return self._show(user, item_id)

    def next(self, request: gr.Request, key: Any) -> Outputs:
        """The item after the shown one in the queue."""
        return self._step(request, key, 1)

    def previous(self, request: gr.Request, key: Any) -> Outputs:
        """The item before the shown one in the queue."""
        return self._step(request, key, -1)

    def _step(self, request: gr.Request, key: Any, delta: int) -> Outputs:
        user = self.adjudicator(request)
        if user is None:
            return self._denied()
        try:
            ids = [entry["item"] for entry in adjudication_queue(self.project, user.name)]
        except CurationError as e:
            return self._failure(str(e))
        if not ids:
            return self._empty()
        shown = CaseKey.parse(key)
        if shown is None or shown.item_id not in ids:
            return self._show(user, ids[0])
        index = ids.index(shown.item_id) + delta
        if not 0 <= index < len(ids):
            edge = "last" if delta > 0 else "first"
            return {self.view.message: notice(f"This is the {edge} item waiting.", "info")}
        return self._show(user, ids[index])

    def preview(self, request: gr.Request, key: Any, ranking: Any) -> Outputs:
        """The decision's ranking as it would be stored, with parse issues (live while typing)."""
        if self.adjudicator(request) is None:
            return {self.view.preview: ""}
        try:
            text = form_text(ranking)
        except FormError as e:
            return {self.view.preview: notice(str(e), "error")}
        return {self.view.preview: decision_preview(parse_ranking(text) if text.strip() else None, key)}

    def accept_a(self, request: gr.Request, key: Any, *values: Any) -> Outputs:
        """Store annotation A (ranking, texts, attributes) as the decision."""
        return self._decide(request, key, DecisionKind.ACCEPT_A, values)

    def accept_b(self, request: gr.Request, key: Any, *values: Any) -> Outputs:
        """Store annotation B as the decision."""
        return self._decide(request, key, DecisionKind.ACCEPT_B, values)

    def accept_suggestion(self, request: gr.Request, key: Any, *values: Any) -> Outputs:
        """Store the consensus suggestion as the decision."""
        return self._decide(request, key, DecisionKind.ACCEPT_SUGGESTION, values)

    def save_edit(self, request: gr.Request, key: Any, *values: Any) -> Outputs:
        """Store the edited form as the decision."""
        return self._decide(request, key, DecisionKind.EDIT, values)

    def _decide(self, request: gr.Request, key: Any, kind: DecisionKind, values: tuple[Any, ...]) -> Outputs:
        """Record the decision with the reason (the decider is the caller), then show the next waiting item."""
        user = self.adjudicator(request)
        if user is None:
            return self._failure("Not saved: not signed in as an adjudicator")
        shown = CaseKey.parse(key)
        if shown is None:
            return self._failure("Not saved: no item is open — reload the page")
        try:
            form = DecisionForm.from_inputs(values)
            case = adjudication_case(self.project, user.name, shown.item_id)
            if CaseKey.of(case) != shown:
                return self._failure("Not saved: this item changed since it was shown — open it again")
            before = [entry["item"] for entry in adjudication_queue(self.project, user.name)]
            data = _decision_data(kind, case, form)
            if not data["ranking"] and kind is DecisionKind.ACCEPT_SUGGESTION:
                return self._failure("Not saved: the suggestion has no action both annotators kept — edit it")
            record_decision(
                self.project,
                shown.item_id,
                data | {"reason": form.reason},
                kind=kind,
                by=user.name,
                expected_decisions=shown.decisions,
            )
        except (FormError, CurationError) as e:
            return self._failure(f"Not saved: {e}")
        done = f"Saved: {KIND_LABELS[kind]} for {case['item'].file_name} {clock_time(datetime.now(UTC))}"
        return self._show(user, None, done, after=(before, shown.item_id))


def _queue_choices(queue: list[dict[str, Any]]) -> list[tuple[str, str]]:
    return [
        (f"{n} · {entry['tier']} · {entry.get('file_name') or entry['item']}", entry["item"])
        for n, entry in enumerate(queue, start=1)
    ]


def _following(queue: list[dict[str, Any]], before: list[str], decided: str | None) -> str | None:
    """The first still-waiting item after ``decided`` in the order of ``before`` (the queue as it was when
    the decision was made), wrapping around; else the first item waiting."""
    waiting = [entry["item"] for entry in queue]
    if decided in before:
        start = before.index(decided) + 1
        for item in before[start:] + before[:start]:
            if item in waiting:
                return item
    return waiting[0] if waiting else None
