"""The components of the Annotate view (SPEC §9): image left, the form right, every input keyboard-reachable.

Only layout lives here; what the components show comes from :mod:`app.annotate`. The ``mx-…`` element ids are
the contract with ``keyboard.js``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from html import escape
from typing import Any

import gradio as gr

from app.form import CROWD_CHOICES, ENVIRONMENT_CHOICES, FIELD_NAMES, JUDGEMENT_CHOICES, MAX_TEXT, OBSTACLE_CHOICES
from app.guidelines import guidelines_markdown
from curation.project import Project
from schemas import ACTIONS

KEY_LEGEND = """\
<div class="mx-keys" id="mx-keys">
<span><kbd>1</kbd>–<kbd>6</kbd> action</span>
<span><kbd>↑</kbd><kbd>↓</kbd> row</span>
<span><kbd>e</kbd> excluded</span><span><kbd>u</kbd> uncomfortable</span><span><kbd>c</kbd> comfortable</span>
<span><kbd>←</kbd><kbd>→</kbd> change attribute</span>
<span><kbd>f</kbd> swap forward L/R</span><span><kbd>t</kbd> swap turn L/R</span>
<span><kbd>d</kbd> describe</span><span><kbd>m</kbd> motion</span><span><kbd>o</kbd> comment</span>
<span><kbd>s</kbd> unsure</span><span><kbd>v</kbd> override order</span><span><kbd>g</kbd> guidelines</span>
<span><kbd>Esc</kbd> leave text box</span>
<span><kbd>Ctrl</kbd>+<kbd>Enter</kbd> submit &amp; next</span>
<span><kbd>k</kbd> skip (reason, <kbd>Enter</kbd>)</span><span><kbd>b</kbd> back</span>
<span><kbd>n</kbd> return to current item</span>
</div>
"""

SIDE_CHOICES = {
    "forward": [("forward-right first", "right"), ("forward-left first", "left")],
    "turn": [("right first", "right"), ("left first", "left")],
}


@dataclass
class AnnotateView:
    """Handles on the Annotate view's components, for wiring events and for tests."""

    item_key: gr.Textbox
    autosave_button: gr.Button
    item: gr.HTML
    progress: gr.HTML
    save_state: gr.HTML
    image: gr.Image
    notice: gr.HTML
    work_area: gr.Row
    done_panel: gr.HTML
    ranking: gr.HTML
    message: gr.HTML
    skip_reason: gr.Textbox
    submit_button: gr.Button
    skip_button: gr.Button
    back_button: gr.Button
    resume_button: gr.Button
    fields: dict[str, Any] = field(default_factory=dict)

    @property
    def inputs(self) -> list[Any]:
        """The form's input components in ``FIELD_NAMES`` order."""
        return [self.fields[name] for name in FIELD_NAMES]

    def outputs(self) -> list[Any]:
        """Every component a handler of this view may update."""
        return [
            self.item_key,
            self.item,
            self.progress,
            self.save_state,
            self.image,
            self.notice,
            self.work_area,
            self.done_panel,
            self.ranking,
            self.message,
            self.skip_reason,
            self.skip_button,
            self.resume_button,
            *self.inputs,
        ]


def _judgement_row(index: int) -> gr.Radio:
    action = ACTIONS[index]
    return gr.Radio(
        JUDGEMENT_CHOICES,
        value=None,
        label=f"{index + 1} · {action.value}",
        elem_id=f"mx-j-{index}",
        elem_classes=["mx-row", "mx-judgement"],
    )


def build_annotate_view(project: Project) -> AnnotateView:
    """Create the view's components inside the current Blocks context."""
    questions = project.config.questions
    fields: dict[str, Any] = {}
    item_key = gr.Textbox(visible=False, elem_id="mx-item-key")
    # Clicked by autosave.js (debounced, one save in flight): the values and the item key are gathered together.
    autosave_button = gr.Button("autosave", elem_id="mx-autosave", elem_classes=["mx-hidden"])
    with gr.Row(elem_classes=["mx-toolbar"], elem_id="mx-toolbar"):
        item = gr.HTML("", elem_id="mx-item", elem_classes=["mx-item-box"])
        message = gr.HTML("", elem_id="mx-message")
        save_state = gr.HTML("", elem_id="mx-save")
        progress = gr.HTML("", elem_id="mx-progress")
    done_panel = gr.HTML("", visible=False, elem_id="mx-done")
    with gr.Row(equal_height=False, elem_id="mx-work", elem_classes=["mx-work"]) as work_area:
        with gr.Column(scale=6, min_width=420, elem_id="mx-left", elem_classes=["mx-left"]):
            image = gr.Image(
                type="filepath",
                interactive=False,
                show_label=False,
                buttons=["fullscreen"],
                elem_id="mx-image",
                height="50vh",
                container=False,
            )
            notice = gr.HTML("", elem_id="mx-notice")
            fields["scene_description"] = gr.Textbox(
                label=f"1. {questions.scene_observation}  (d)",
                lines=3,
                max_lines=8,
                max_length=MAX_TEXT,
                elem_id="mx-desc",
            )
            fields["motion_prediction"] = gr.Textbox(
                label=f"2. {questions.motion_prediction}  (m)",
                lines=2,
                max_lines=8,
                max_length=MAX_TEXT,
                elem_id="mx-motion",
            )
            gr.HTML(KEY_LEGEND, elem_classes=["mx-legend"])
            with gr.Accordion("Guidelines (protocol) — g", open=False, elem_id="mx-guidelines"):
                gr.Markdown(guidelines_markdown(project.config.protocol.traffic_side))
        with gr.Column(scale=5, min_width=400, elem_id="mx-form", elem_classes=["mx-form"]):
            with gr.Group(elem_classes=["mx-actions"]):
                gr.HTML(f'<div class="mx-question">3. {escape(questions.action_generation)}</div>')
                for index in range(len(ACTIONS)):
                    fields[f"judgement_{index}"] = _judgement_row(index)
            ranking = gr.HTML("", elem_id="mx-ranking")
            with gr.Group(elem_classes=["mx-ties"]):
                fields["forward_first"] = gr.Radio(
                    SIDE_CHOICES["forward"], label="Forward tie (f)", elem_id="mx-forward", elem_classes=["mx-row"]
                )
                fields["turn_first"] = gr.Radio(
                    SIDE_CHOICES["turn"], label="Turn tie (t)", elem_id="mx-turn", elem_classes=["mx-row"]
                )
            with gr.Accordion("Override the derived order (v)", open=False, elem_id="mx-override-box"):
                fields["override"] = gr.Checkbox(label="Use my own order", elem_id="mx-override")
                fields["override_ranking"] = gr.Textbox(
                    label="Ranked actions",
                    placeholder="1.Move forward 2.Stop",
                    max_length=500,
                    elem_id="mx-ranked",
                )
                fields["override_reason"] = gr.Textbox(
                    label="Reason (required when the order deviates)", max_length=MAX_TEXT, elem_id="mx-reason"
                )
            with gr.Group(elem_classes=["mx-attributes"]):
                fields["environment"] = gr.Radio(
                    ENVIRONMENT_CHOICES, label="Environment", elem_id="mx-env", elem_classes=["mx-row"]
                )
                fields["crowd_density"] = gr.Radio(
                    CROWD_CHOICES, label="Crowd density", elem_id="mx-crowd", elem_classes=["mx-row"]
                )
                fields["static_obstacles"] = gr.Radio(
                    OBSTACLE_CHOICES, label="Static obstacles", elem_id="mx-obstacles", elem_classes=["mx-row"]
                )
                with gr.Row(elem_classes=["mx-numbers"]):
                    fields["route_options"] = gr.Number(
                        label="Route options", minimum=1, precision=0, elem_id="mx-routes", elem_classes=["mx-row"]
                    )
                    fields["influential_pedestrians"] = gr.Number(
                        label="Influential pedestrians",
                        minimum=0,
                        precision=0,
                        elem_id="mx-peds",
                        elem_classes=["mx-row"],
                    )
            with gr.Row(elem_classes=["mx-notes"]):
                fields["unsure"] = gr.Checkbox(label="Unsure (s)", elem_id="mx-unsure", scale=1, min_width=110)
                fields["comment"] = gr.Textbox(
                    label="Comment (o)", lines=1, max_length=MAX_TEXT, elem_id="mx-comment", scale=4
                )
            with gr.Row(elem_classes=["mx-buttons"]):
                back_button = gr.Button("‹ Back (b)", size="md", elem_id="mx-back", scale=1, min_width=90)
                resume_button = gr.Button(
                    "Return to current item (n)", size="md", visible=False, elem_id="mx-resume", scale=2
                )
                skip_reason = gr.Textbox(
                    placeholder="Skip reason (k) + Enter",
                    show_label=False,
                    max_length=500,
                    elem_id="mx-skip-reason",
                    container=False,
                    scale=3,
                    min_width=150,
                )
                skip_button = gr.Button("Skip", size="md", elem_id="mx-skip", scale=1, min_width=70)
                submit_button = gr.Button(
                    "Submit & next (Ctrl+Enter)", variant="primary", size="md", elem_id="mx-submit", scale=3
                )
    return AnnotateView(
        item_key=item_key,
        autosave_button=autosave_button,
        item=item,
        progress=progress,
        save_state=save_state,
        image=image,
        notice=notice,
        work_area=work_area,
        done_panel=done_panel,
        ranking=ranking,
        message=message,
        skip_reason=skip_reason,
        submit_button=submit_button,
        skip_button=skip_button,
        back_button=back_button,
        resume_button=resume_button,
        fields=fields,
    )
