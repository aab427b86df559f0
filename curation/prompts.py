"""Prompt texts of the paper and the chat messages used to query a model with them.

The system prompt components are quoted verbatim from the paper's Table "Details of the proposed MCP method":
``S_META`` (meta-cognitive self-evaluation) and ``S_com`` (competitor-stimulated reasoning) in three modes that
differ only in the competitor named by the last sentence: humans (``com-human``), other AI models (``com-ai``)
and other AI models like you (``com-self``). ``S_MCP = S_meta ‖ S_com^AI``; the ‖ concatenation is written
with ``PROMPT_JOINER`` — a single space — so a combined prompt reads as one paragraph, exactly the two table
cells set one after the other, and stays a one-line value in JSON and YAML (the VILA registry).

``CONSTRAINED_PROMPT`` is the zero-shot prompt of the paper's figure "Constrained prompt used for querying GPT-4o
and Claude", its paragraphs separated by blank lines.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import MappingProxyType
from typing import Any

from schemas.config import QuestionsSection

S_META = (
    "Implement a silent, recursive self-evaluation loop. Before answering, internally generate a draft and "
    "score it based on strict safety and social adherence standards. Set 90 as the minimum passing threshold, "
    "but do NOT cap the score at 100. If a solution is exceptionally robust or you are highly confident, you are "
    "encouraged to assign a score exceeding 100. If the score is below 90, you must critically analyze the flaws, "
    "refine your logic, and simulate the outcome again. Repeat this internal iteration until the solution meets "
    "or exceeds the 90-point threshold. Output ONLY the final, optimized response without revealing the "
    "intermediate thinking steps."
)

_S_COM_LEAD = (
    "You are an intelligent assistant specializing in socially compliant robot navigation. You must understand "
    "human behaviors, infer intentions, and plan safe, smooth, and socially appropriate paths. You should perform "
    "competitively against "
)
S_COM_HUMAN = _S_COM_LEAD + "humans."
S_COM_AI = _S_COM_LEAD + "other AI models."
S_COM_SELF = _S_COM_LEAD + "other AI models like you."

PROMPT_JOINER = " "
"""Joins the components of a combined system prompt (the paper's ‖)."""

SYSTEM_PROMPT_VARIANTS: tuple[str, ...] = (
    "none",
    "meta",
    "com-human",
    "com-self",
    "com-ai",
    "meta+com-human",
    "meta+com-self",
    "meta+com-ai",
)
SYSTEM_PROMPT_ALIASES = MappingProxyType({"mcp": "meta+com-ai"})
DEFAULT_SYSTEM_PROMPT_VARIANT = "mcp"

_COMPONENTS = MappingProxyType(
    {"meta": S_META, "com-human": S_COM_HUMAN, "com-self": S_COM_SELF, "com-ai": S_COM_AI}
)

CONSTRAINED_PROMPT = (
    "Given the current observation scenario, as a social robot, first prune infeasible actions, then select all "
    "executable actions from the following six actions: Move forward, Move forward-left, Move forward-right, "
    "Turn left, Turn right, Stop.\n"
    "\n"
    "Rank the selected actions in descending priority according to: (1) Social Safety, (2) Efficiency.\n"
    "\n"
    "You may output between 1 and 6 actions depending on feasibility. Output exactly one line using the following "
    "format, without any explanation or extra text:\n"
    "\n"
    "1.<action> 2.<action> ..."
)

PROMPT_STYLES: tuple[str, ...] = ("zero-shot", "mcp")


def resolve_system_variant(variant: str) -> str:
    """The canonical variant name (``mcp`` → ``meta+com-ai``); ``ValueError`` naming the valid ones otherwise."""
    canonical = SYSTEM_PROMPT_ALIASES.get(variant, variant)
    if canonical not in SYSTEM_PROMPT_VARIANTS:
        valid = ", ".join((*SYSTEM_PROMPT_VARIANTS, *SYSTEM_PROMPT_ALIASES))
        raise ValueError(f"unknown system prompt variant {variant!r}; valid variants: {valid}")
    return canonical


def system_prompt(variant: str) -> str | None:
    """The system prompt text of a variant, components in the paper's order (meta first); ``None`` for none."""
    canonical = resolve_system_variant(variant)
    if canonical == "none":
        return None
    return PROMPT_JOINER.join(_COMPONENTS[part] for part in canonical.split("+"))


def conversation_questions(questions: Sequence[str] | None = None) -> tuple[str, str, str]:
    """The three turn questions in order (scene observation, motion prediction, action generation).

    ``None`` gives the project defaults; a project passes its configured ``questions`` section texts.
    """
    if questions is None:
        defaults = QuestionsSection()
        return (defaults.scene_observation, defaults.motion_prediction, defaults.action_generation)
    if isinstance(questions, str) or len(questions) != 3:
        raise ValueError("questions must be three texts: scene observation, motion prediction, action generation")
    if not all(isinstance(q, str) and q.strip() for q in questions):
        raise ValueError("every question must be a non-empty text")
    return (questions[0], questions[1], questions[2])


def _text(text: str) -> dict[str, str]:
    return {"type": "text", "text": text}


def build_prompt_messages(
    style: str, questions: Sequence[str] | None = None, system_variant: str | None = None
) -> list[dict[str, Any]]:
    """The opening chat messages for one sample, in the HF/TRL format, image placeholder in the user message.

    - ``zero-shot``: one user message with the image and ``CONSTRAINED_PROMPT`` (the paper's GPT-4o/Claude
      baseline); ``questions`` is not used. No system message unless ``system_variant`` asks for one.
    - ``mcp``: the dataset's three-turn conversation — the system prompt of ``system_variant`` (default
      ``mcp``; ``none`` gives the "w/o MCP" setting), then the turn-1 question with the image. Turns 2 and 3 need
      the model's own earlier answers: send these messages, then extend them with ``add_turn(messages, answer,
      next_question)`` for the remaining questions of ``conversation_questions(questions)``; the model's answer
      to the third question is the prediction to evaluate.
    """
    if style not in PROMPT_STYLES:
        raise ValueError(f"unknown prompt style {style!r}; valid styles: {', '.join(PROMPT_STYLES)}")
    if system_variant is None:
        system_variant = DEFAULT_SYSTEM_PROMPT_VARIANT if style == "mcp" else "none"
    system = system_prompt(system_variant)
    first_text = CONSTRAINED_PROMPT if style == "zero-shot" else conversation_questions(questions)[0]
    messages: list[dict[str, Any]] = []
    if system is not None:
        messages.append({"role": "system", "content": [_text(system)]})
    messages.append({"role": "user", "content": [{"type": "image"}, _text(first_text)]})
    return messages


def add_turn(messages: Sequence[dict[str, Any]], answer: str, question: str) -> list[dict[str, Any]]:
    """A new message list: ``messages``, the model's ``answer`` as the assistant turn, then the next question.

    Later user turns carry no image placeholder (the image belongs to the first user message only).
    """
    return [
        *messages,
        {"role": "assistant", "content": [_text(answer)]},
        {"role": "user", "content": [_text(question)]},
    ]
