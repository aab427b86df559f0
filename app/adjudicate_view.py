"""The components of the Adjudicate view (SPEC §4, §9): the image and both annotations side by side, the
suggestion pre-filled into an editable decision form, and the buttons that record a decision.

Only layout lives here; what the components show comes from :mod:`app.adjudicate`. The ``mx-adj-…`` element ids
are the contract with ``keyboard.js``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import gradio as gr

from app.form import CROWD_CHOICES, ENVIRONMENT_CHOICES, MAX_TEXT, OBSTACLE_CHOICES
from app.guidelines import guidelines_markdown
from curation.project import Project

DECISION_FIELDS: tuple[str, ...] = (
    "ranking",
    "scene_description",
    "motion_prediction",
    "environment",
    "crowd_density",
    "static_obstacles",
    "route_options",
    "influential_pedestrians",
    "reason",
)
"""The decision form's inputs, in the order the handlers receive them (after the hidden item key)."""

KEY_LEGEND = """\
<div class="mx-keys" id="mx-adj-keys">
<span><kbd>a</kbd> accept A</span><span><kbd>b</kbd> accept B</span><span><kbd>s</kbd> accept suggestion</span>
<span><kbd>Ctrl</kbd>+<kbd>Enter</kbd> save edit</span>
<span><kbd>e</kbd> edit ranking</span><span><kbd>r</kbd> reason</span>
<span><kbd>d</kbd> describe</span><span><kbd>m</kbd> motion</span>
<span><kbd>j</kbd>/<kbd>n</kbd> next</span><span><kbd>k</kbd>/<kbd>p</kbd> previous</span>
<span><kbd>g</kbd> guidelines</span><span><kbd>Esc</kbd> leave text box</span>
</div>
"""

CHIP_LEGEND = """\
<div class="mx-chip-legend"><span class="mx-chip mx-ok">comfortable</span>
<span class="mx-chip mx-meh">uncomfortable</span><span class="mx-chip mx-out">excluded</span>
<span class="mx-chip mx-plain mx-only">not in the other set</span><span class="mx-diff">attribute differs</span></div>
"""


@dataclass
class AdjudicateView:
    """Handles on the Adjudicate view's components, for wiring events and for tests."""

    item_key: gr.Textbox
    item: gr.HTML
    position: gr.HTML
    message: gr.HTML
    queue: gr.Dropdown
    previous_button: gr.Button
    next_button: gr.Button
    work_area: gr.Column
    done_panel: gr.HTML
    image: gr.Image
    notice: gr.HTML
    suggestion: gr.HTML
    card_a: gr.HTML
    card_b: gr.HTML
    preview: gr.HTML
    accept_a_button: gr.Button
    accept_b_button: gr.Button
    accept_suggestion_button: gr.Button
    save_button: gr.Button
    fields: dict[str, Any] = field(default_factory=dict)

    @property
    def inputs(self) -> list[Any]:
        """The decision form's input components in ``DECISION_FIELDS`` order."""
        return [self.fields[name] for name in DECISION_FIELDS]

    def outputs(self) -> list[Any]:
        """Every component a handler of this view may update."""
        return [
            self.item_key,
            self.item,
            self.position,
            self.message,
            self.queue,
            self.work_area,
            self.done_panel,
            self.image,
            self.notice,
            self.suggestion,
            self.card_a,
            self.card_b,
            self.preview,
            self.accept_suggestion_button,
            *self.inputs,
        ]


def _row_radio(choices: list[str], label: str, elem_id: str) -> gr.Radio:
    return gr.Radio(choices, label=label, elem_id=elem_id, elem_classes=["mx-row"])


def build_adjudicate_view(project: Project) -> AdjudicateView:
    """Create the view's components inside the current Blocks context."""
    questions = project.config.questions
    fields: dict[str, Any] = {}
    item_key = gr.Textbox(visible=False, elem_id="mx-adj-key")
    with gr.Row(elem_classes=["mx-toolbar"], elem_id="mx-adj-toolbar"):
        item = gr.HTML("", elem_id="mx-adj-item", elem_classes=["mx-item-box"])
        message = gr.HTML("", elem_id="mx-adj-message")
        position = gr.HTML("", elem_id="mx-adj-position")
        queue = gr.Dropdown(
            choices=[],
            value=None,
            show_label=False,
            container=False,
            filterable=True,
            elem_id="mx-adj-queue",
            scale=0,
            min_width=300,
        )
        previous_button = gr.Button("‹ Prev (k)", size="sm", elem_id="mx-adj-prev", scale=0, min_width=80)
        next_button = gr.Button("Next (j) ›", size="sm", elem_id="mx-adj-next", scale=0, min_width=80)
    done_panel = gr.HTML("", visible=False, elem_id="mx-adj-done")
    with gr.Column(elem_id="mx-adj-work", elem_classes=["mx-adj-work"]) as work_area:
        with gr.Row(equal_height=False, elem_classes=["mx-adj-compare"]):
            with gr.Column(scale=4, min_width=360, elem_classes=["mx-adj-left"]):
                image = gr.Image(
                    type="filepath",
                    interactive=False,
                    show_label=False,
                    buttons=["fullscreen"],
                    elem_id="mx-adj-image",
                    height="36vh",
                    container=False,
                )
                notice = gr.HTML("", elem_id="mx-adj-notice")
                suggestion = gr.HTML("", elem_id="mx-adj-suggestion")
                gr.HTML(CHIP_LEGEND, elem_classes=["mx-legend"])
            with gr.Column(scale=4, min_width=300):
                card_a = gr.HTML("", elem_id="mx-adj-a", elem_classes=["mx-card-box"])
            with gr.Column(scale=4, min_width=300):
                card_b = gr.HTML("", elem_id="mx-adj-b", elem_classes=["mx-card-box"])
        with gr.Row(equal_height=False, elem_classes=["mx-adj-decision"]):
            with gr.Column(scale=4, min_width=360, elem_classes=["mx-form"]):
                fields["ranking"] = gr.Textbox(
                    label="Decided ranking (e)",
                    placeholder="1.Move forward 2.Move forward-left 3.Stop",
                    max_length=500,
                    elem_id="mx-adj-ranking",
                )
                preview = gr.HTML("", elem_id="mx-adj-preview")
                fields["reason"] = gr.Textbox(
                    label="Reason for the decision (r) — required",
                    lines=2,
                    max_length=MAX_TEXT,
                    elem_id="mx-adj-reason",
                )
                with gr.Row(elem_classes=["mx-buttons"]):
                    accept_a_button = gr.Button("Accept A (a)", size="md", elem_id="mx-adj-accept-a", min_width=90)
                    accept_b_button = gr.Button("Accept B (b)", size="md", elem_id="mx-adj-accept-b", min_width=90)
                    accept_suggestion_button = gr.Button(
                        "Accept suggestion (s)", size="md", elem_id="mx-adj-accept-s", min_width=140
                    )
                    save_button = gr.Button(
                        "Save edit (Ctrl+Enter)",
                        variant="primary",
                        size="md",
                        elem_id="mx-adj-save",
                        min_width=150,
                    )
                gr.HTML(KEY_LEGEND, elem_classes=["mx-legend"])
            with gr.Column(scale=6, min_width=420, elem_classes=["mx-form"]):
                fields["scene_description"] = gr.Textbox(
                    label=f"1. {questions.scene_observation}  (d)",
                    lines=2,
                    max_lines=6,
                    max_length=MAX_TEXT,
                    elem_id="mx-adj-desc",
                )
                fields["motion_prediction"] = gr.Textbox(
                    label=f"2. {questions.motion_prediction}  (m)",
                    lines=2,
                    max_lines=6,
                    max_length=MAX_TEXT,
                    elem_id="mx-adj-motion",
                )
                with gr.Group(elem_classes=["mx-attributes"]):
                    fields["environment"] = _row_radio(ENVIRONMENT_CHOICES, "Environment", "mx-adj-env")
                    fields["crowd_density"] = _row_radio(CROWD_CHOICES, "Crowd density", "mx-adj-crowd")
                    fields["static_obstacles"] = _row_radio(
                        OBSTACLE_CHOICES, "Static obstacles", "mx-adj-obstacles"
                    )
                    with gr.Row(elem_classes=["mx-numbers"]):
                        fields["route_options"] = gr.Number(
                            label="Route options",
                            minimum=1,
                            precision=0,
                            elem_id="mx-adj-routes",
                            elem_classes=["mx-row"],
                        )
                        fields["influential_pedestrians"] = gr.Number(
                            label="Influential pedestrians",
                            minimum=0,
                            precision=0,
                            elem_id="mx-adj-peds",
                            elem_classes=["mx-row"],
                        )
        with gr.Accordion("Guidelines (protocol) — g", open=False, elem_id="mx-adj-guidelines"):
            gr.Markdown(guidelines_markdown(project.config.protocol.traffic_side))
    return AdjudicateView(
        item_key=item_key,
        item=item,
        position=position,
        message=message,
        queue=queue,
        previous_button=previous_button,
        next_button=next_button,
        work_area=work_area,
        done_panel=done_panel,
        image=image,
        notice=notice,
        suggestion=suggestion,
        card_a=card_a,
        card_b=card_b,
        preview=preview,
        accept_a_button=accept_a_button,
        accept_b_button=accept_b_button,
        accept_suggestion_button=accept_suggestion_button,
        save_button=save_button,
        fields=fields,
    )
