"""Handlers of the Annotate view: who is asking (from the request), one library call, render.

Every handler re-derives the user from the authenticated request and re-checks, through the library, that the
item it is told about is the caller's own (an item they hold a lease on or have an annotation of). The item
travels with the form as a hidden value (``item_id:revision``), so the values and the item they belong to are
always captured together by the browser; a client can send anything there, so nothing in it is trusted. The
library only ever returns the caller's own annotation, so no handler can show anyone else's work.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from datetime import datetime
from typing import Any

import gradio as gr

from app.activity import ActiveTime
from app.annotate_view import AnnotateView
from app.auth import current_user, has_role
from app.display import try_display_copy
from app.form import FormError, FormValues
from app.render import clock_time, item_header, notice, progress_line, ranking_panel, save_state
from curation import assignment
from curation.errors import CurationError
from curation.project import Project
from schemas.annotation import Annotation, AnnotationStatus, Item, Role, User

Outputs = dict[Any, Any]


def item_key(item_id: str, revision: int) -> str:
    """The hidden value that ties the form to its item (and to the revision a draft starts from)."""
    return f"{item_id}:{revision}"


def parse_item_key(key: Any) -> tuple[str | None, int]:
    if not isinstance(key, str) or ":" not in key or len(key) > 100:
        return None, 0
    item_id, _, revision = key.rpartition(":")
    return (item_id or None), int(revision) if revision.isdigit() else 0


@dataclass(frozen=True)
class Claim:
    """Whether the caller may work on an item, with their annotation of it or, for an untouched item, the item."""

    held: bool
    own: Annotation | None = None
    fresh: Item | None = None


def _confirmation(what: str, stored: Annotation) -> str:
    """Shown only after the library's commit returned the stored annotation."""
    return f"Saved: {what} {clock_time(stored.updated_at)}".strip()


class AnnotateHandlers:
    """The event handlers of one Annotate view over one project."""

    def __init__(self, project: Project, view: AnnotateView) -> None:
        self.project = project
        self.view = view
        self.side = project.config.protocol.traffic_side
        self.clock = ActiveTime()

    # ------------------------------------------------------------------------------------------ identity
    def annotator(self, request: Any) -> User | None:
        """The caller, if they are an active annotator (else None: they get nothing)."""
        user = current_user(self.project, request)
        return user if has_role(user, Role.ANNOTATOR) else None

    def _claim(self, name: str, item_id: str | None) -> Claim:
        """Whether ``item_id`` is the caller's to work on: annotated by them before (``own``), or the item they
        hold a lease on and have not written anything on yet (``fresh``)."""
        if not item_id:
            return Claim(False)
        try:  # read-only first: an id the caller does not hold never causes a write
            if not assignment.holds(self.project, name, item_id):
                return Claim(False)
            own = assignment.my_annotation(self.project, name, item_id)
            if own is not None:
                return Claim(True, own=own)
            work = assignment.next_item_for(self.project, name)  # renews the lease of the held item
        except CurationError:
            return Claim(False)
        if work is None or work.item.id != item_id:
            return Claim(False)
        return Claim(True, fresh=work.item)

    def _holds(self, name: str, item_id: str | None) -> bool:
        return self._claim(name, item_id).held

    def _denied(self) -> Outputs:
        v = self.view
        return {
            v.item_key: "",
            v.item: "",
            v.progress: "",
            v.work_area: gr.update(visible=False),
            v.done_panel: gr.update(visible=True, value=notice("Annotating needs the annotator role.", "error")),
            v.save_state: "",
        }

    def _failure(self, text: str) -> Outputs:
        """An error line that keeps everything the annotator typed."""
        return {self.view.message: notice(text, "error")}

    # ------------------------------------------------------------------------------------------ screens
    def _screen(self, user: User, work: assignment.WorkItem, done: str = "") -> Outputs:
        """Show one of the caller's items: their draft, else their stored annotation, else a blank form."""
        v = self.view
        annotation = work.annotation
        status = annotation.status if annotation is not None else AnnotationStatus.DRAFT
        finished = status is not AnnotationStatus.DRAFT
        if annotation is not None and status is AnnotationStatus.SUBMITTED:
            form = FormValues.from_annotation(annotation, self.side)
        else:
            form = FormValues.blank(work.item.prefill(), self.side)
        revision = annotation.revision if annotation is not None else 0
        draft = work.draft if isinstance(work.draft, dict) else {}
        restored = bool(draft) and draft.get("base_revision", 0) == revision
        if restored:
            form = FormValues.from_draft(draft, form)
        image, problem = try_display_copy(self.project, work.item)
        notes = [problem] if problem else []
        if annotation is not None and status is AnnotationStatus.SKIPPED:
            notes.append(f"You skipped this item ({annotation.skip_reason}). Submitting it now un-skips it.")
        already = draft.get("active_seconds") if restored else 0.0
        self.clock.start(user.name, work.item.id, float(already) if isinstance(already, int | float) else 0.0)
        key = item_key(work.item.id, revision)
        outputs: Outputs = {
            v.item_key: key,
            v.item: item_header(work.item, annotation, finished, key),
            v.progress: progress_line(assignment.progress_for(self.project, user.name)),
            v.save_state: save_state(key, "info", "Draft restored" if restored else ""),
            v.image: str(image) if image else None,
            v.notice: notice(" ".join(notes), "error" if problem else "info"),
            v.work_area: gr.update(visible=True),
            v.done_panel: gr.update(visible=False, value=""),
            v.ranking: ranking_panel(form.preview(self.side), key),
            v.message: notice(done, "saved"),
            v.skip_reason: "",
            v.skip_button: gr.update(visible=status is not AnnotationStatus.SUBMITTED),
            v.resume_button: gr.update(visible=finished),
        }
        outputs.update(zip(v.inputs, form.as_inputs(), strict=True))
        return outputs

    def _next_screen(self, user: User, done: str = "") -> Outputs:
        work = assignment.next_item_for(self.project, user.name)
        if work is not None:
            return self._screen(user, work, done)
        v = self.view
        return {
            v.item_key: "",
            v.item: "",
            v.progress: progress_line(assignment.progress_for(self.project, user.name)),
            v.save_state: save_state("", "info", ""),
            v.work_area: gr.update(visible=False),
            v.done_panel: gr.update(
                visible=True, value=notice("Nothing left for you to annotate right now. Thank you!", "info")
            ),
            v.message: notice(done, "saved"),
        }

    # ------------------------------------------------------------------------------------------ events
    def load(self, request: gr.Request) -> Outputs:
        """The caller's current item (a reload comes back to the same item and draft)."""
        user = self.annotator(request)
        if user is None:
            return self._denied()
        return self._next_screen(user)

    def autosave(self, request: gr.Request, key: Any, *values: Any) -> Outputs:
        """Keep what was typed (server-side draft) and refresh the live ranking.

        A form rendered from an earlier state of the item (it has been submitted or skipped since) is not
        saved: that is a late reply from a page that has moved on, and saving it would re-lease a finished item.
        """
        v = self.view

        def reply(kind: str, text: str, when: datetime | None = None) -> Outputs:
            return {v.save_state: save_state(key, kind, text, when, reply=True)}

        user = self.annotator(request)
        if user is None:
            return reply("error", "Not saved: not signed in as an annotator")
        try:
            form = FormValues.from_inputs(values)
        except FormError as e:
            return reply("error", f"Not saved: {e}")
        ranking = {v.ranking: ranking_panel(form.preview(self.side), key)}
        item_id, revision = parse_item_key(key)
        if item_id is None:
            return reply("info", "") | ranking
        claim = self._claim(user.name, item_id)
        if not claim.held:
            return reply("error", "Not saved: this item is not open for you — reload the page") | ranking
        if (
            claim.own is not None
            and claim.own.status is not AnnotationStatus.DRAFT
            and claim.own.revision != revision
        ):
            return reply("info", "")  # the page has moved on since this form was shown
        if claim.fresh is not None and form == FormValues.blank(claim.fresh.prefill(), self.side):
            return reply("info", "") | ranking  # nothing typed yet: no draft to keep
        active = self.clock.touch(user.name, item_id)
        try:
            when = assignment.save_draft(
                self.project, user.name, item_id, form.to_draft(base_revision=revision, active_seconds=active)
            )
        except CurationError as e:
            return reply("error", f"Not saved: {e}") | ranking
        return reply("saved", "Draft saved", when) | ranking

    def submit(self, request: gr.Request, key: Any, *values: Any) -> Outputs:
        """Validate and store the annotation (a new revision when editing), then show the next item."""
        user = self.annotator(request)
        if user is None:
            return self._failure("Not saved: not signed in as an annotator")
        item_id, _revision = parse_item_key(key)
        if item_id is None or not self._holds(user.name, item_id):
            return self._failure("Not saved: this item is not open for you — reload the page")
        try:
            form = FormValues.from_inputs(values)
            active = self.clock.touch(user.name, item_id)
            submission = assignment.build_submission(form.submission_data(self.side, active))
            stored = assignment.submit(self.project, user.name, item_id, submission)
        except (FormError, CurationError) as e:
            return self._failure(f"Not submitted: {e}")
        self.clock.finish(user.name, item_id)
        return self._next_screen(user, _confirmation(f"submitted {item_id} (revision {stored.revision})", stored))

    def skip(self, request: gr.Request, key: Any, reason: Any) -> Outputs:
        """Skip the current item with a reason (e.g. a bad image) and show the next one."""
        user = self.annotator(request)
        if user is None:
            return self._failure("Not skipped: not signed in as an annotator")
        item_id, _revision = parse_item_key(key)
        if item_id is None or not self._holds(user.name, item_id):
            return self._failure("Not skipped: this item is not open for you — reload the page")
        try:
            stored = assignment.skip(self.project, user.name, item_id, reason if isinstance(reason, str) else "")
        except CurationError as e:
            return self._failure(f"Not skipped: {e}")
        return self._next_screen(user, _confirmation(f"skipped {item_id}", stored))

    def back(self, request: gr.Request, key: Any) -> Outputs:
        """Reopen the caller's own previous item (what they typed on the current one is already saved)."""
        user = self.annotator(request)
        if user is None:
            return self._failure("Not signed in as an annotator")
        try:
            previous = assignment.previous_item_for(self.project, user.name, parse_item_key(key)[0])
            if previous is None:
                return {self.view.message: notice("No earlier item of yours.", "info")}
            work = assignment.open_item(self.project, user.name, previous)
        except CurationError as e:
            return self._failure(str(e))
        return self._screen(user, work)

    def resume(self, request: gr.Request, key: Any) -> Outputs:
        """Leave an earlier item without resubmitting it and return to the current one."""
        user = self.annotator(request)
        if user is None:
            return self._failure("Not signed in as an annotator")
        return self._next_screen(user)

    def release(self, request: gr.Request, key: Any) -> Outputs:
        """On logout: give the open item back (its draft stays)."""
        user = self.annotator(request)
        item_id, _revision = parse_item_key(key)
        if user is not None and item_id is not None:
            with contextlib.suppress(CurationError):  # only ever drops the caller's own lease
                assignment.release(self.project, user.name, item_id)
        return {}
