"""Prompt texts quoted from the paper, the system prompt variants and the chat messages built from them."""

from __future__ import annotations

import json

import pytest

from curation.prompts import (
    CONSTRAINED_PROMPT,
    PROMPT_JOINER,
    S_COM_AI,
    S_COM_HUMAN,
    S_COM_SELF,
    S_META,
    SYSTEM_PROMPT_VARIANTS,
    add_turn,
    build_prompt_messages,
    conversation_questions,
    resolve_system_variant,
    system_prompt,
)
from schemas import ACTION_NAMES
from schemas.config import QuestionsSection

# Transcribed independently from the paper's Table "Details of the proposed MCP method".
PAPER_META = " ".join(
    [
        "Implement a silent, recursive self-evaluation loop.",
        "Before answering, internally generate a draft and score it based on strict safety and social adherence"
        " standards.",
        "Set 90 as the minimum passing threshold, but do NOT cap the score at 100.",
        "If a solution is exceptionally robust or you are highly confident, you are encouraged to assign a score"
        " exceeding 100.",
        "If the score is below 90, you must critically analyze the flaws, refine your logic, and simulate the"
        " outcome again.",
        "Repeat this internal iteration until the solution meets or exceeds the 90-point threshold.",
        "Output ONLY the final, optimized response without revealing the intermediate thinking steps.",
    ]
)
PAPER_COM = (
    "You are an intelligent assistant specializing in socially compliant robot navigation. You must understand "
    "human behaviors, infer intentions, and plan safe, smooth, and socially appropriate paths. "
)
COMPETITOR_SENTENCES = {
    "com-human": "You should perform competitively against humans.",
    "com-ai": "You should perform competitively against other AI models.",
    "com-self": "You should perform competitively against other AI models like you.",
}


def test_meta_is_verbatim() -> None:
    assert S_META == PAPER_META


@pytest.mark.parametrize(("variant", "sentence"), COMPETITOR_SENTENCES.items())
def test_competitor_prompts_are_verbatim(variant: str, sentence: str) -> None:
    assert system_prompt(variant) == PAPER_COM + sentence


def test_the_ai_and_self_modes_are_not_swapped() -> None:
    assert S_COM_AI.endswith("against other AI models.")
    assert S_COM_SELF.endswith("against other AI models like you.")
    assert S_COM_HUMAN.endswith("against humans.")
    assert "like you" not in S_COM_AI


def test_none_has_no_system_prompt() -> None:
    assert system_prompt("none") is None


def test_meta_alone() -> None:
    assert system_prompt("meta") == PAPER_META
    assert "competitively" not in PAPER_META


@pytest.mark.parametrize("mode", ["com-human", "com-self", "com-ai"])
def test_combined_variants_are_meta_then_competitor(mode: str) -> None:
    combined = system_prompt(f"meta+{mode}")
    assert combined == PAPER_META + PROMPT_JOINER + PAPER_COM + COMPETITOR_SENTENCES[mode]
    assert combined.startswith(PAPER_META)
    assert combined.count("You should perform competitively against") == 1


def test_joiner_is_a_single_space() -> None:
    assert PROMPT_JOINER == " "
    assert "\n" not in system_prompt("mcp")


def test_mcp_is_meta_plus_com_ai() -> None:
    assert system_prompt("mcp") == system_prompt("meta+com-ai")
    assert resolve_system_variant("mcp") == "meta+com-ai"


def test_every_listed_variant_resolves() -> None:
    assert len(SYSTEM_PROMPT_VARIANTS) == 8
    texts = {v: system_prompt(v) for v in SYSTEM_PROMPT_VARIANTS}
    assert len(set(texts.values())) == 8  # all distinct


def test_unknown_variant_lists_the_valid_ones() -> None:
    with pytest.raises(ValueError, match="unknown system prompt variant 'com-robot'") as info:
        system_prompt("com-robot")
    for variant in (*SYSTEM_PROMPT_VARIANTS, "mcp"):
        assert variant in str(info.value)


# --------------------------------------------------------------------------------------- constrained prompt

PAPER_CONSTRAINED = "\n\n".join(
    [
        "Given the current observation scenario, as a social robot, first prune infeasible actions, then select"
        " all executable actions from the following six actions: Move forward, Move forward-left,"
        " Move forward-right, Turn left, Turn right, Stop.",
        "Rank the selected actions in descending priority according to: (1) Social Safety, (2) Efficiency.",
        "You may output between 1 and 6 actions depending on feasibility. Output exactly one line using the"
        " following format, without any explanation or extra text:",
        "1.<action> 2.<action> ...",
    ]
)


def test_constrained_prompt_is_verbatim() -> None:
    assert CONSTRAINED_PROMPT == PAPER_CONSTRAINED


def test_constrained_prompt_lists_the_canonical_actions_in_order() -> None:
    assert ", ".join(ACTION_NAMES) + "." in CONSTRAINED_PROMPT
    assert CONSTRAINED_PROMPT.splitlines()[-1] == "1.<action> 2.<action> ..."


# ----------------------------------------------------------------------------------------------- messages


def test_zero_shot_messages() -> None:
    messages = build_prompt_messages("zero-shot", None)
    assert messages == [
        {"role": "user", "content": [{"type": "image"}, {"type": "text", "text": CONSTRAINED_PROMPT}]}
    ]


def test_zero_shot_with_an_explicit_system_prompt() -> None:
    messages = build_prompt_messages("zero-shot", None, system_variant="meta")
    assert messages[0] == {"role": "system", "content": [{"type": "text", "text": PAPER_META}]}
    assert messages[1]["content"][1]["text"] == CONSTRAINED_PROMPT


def test_mcp_messages_default_to_the_mcp_system_prompt_and_default_questions() -> None:
    messages = build_prompt_messages("mcp", None)
    assert [m["role"] for m in messages] == ["system", "user"]
    assert messages[0]["content"] == [{"type": "text", "text": system_prompt("mcp")}]
    assert messages[1]["content"] == [
        {"type": "image"},
        {"type": "text", "text": QuestionsSection().scene_observation},
    ]


def test_mcp_messages_with_project_questions_and_variant() -> None:
    questions = ("What do you see?", "Where will people go?", "Rank the actions.")
    messages = build_prompt_messages("mcp", questions, system_variant="com-self")
    assert messages[0]["content"][0]["text"] == system_prompt("com-self")
    assert messages[1]["content"][1]["text"] == "What do you see?"


def test_mcp_without_system_prompt() -> None:
    messages = build_prompt_messages("mcp", None, system_variant="none")
    assert [m["role"] for m in messages] == ["user"]


def test_multi_turn_conversation() -> None:
    questions = conversation_questions(("Q1?", "Q2?", "Q3?"))
    messages = build_prompt_messages("mcp", questions)
    opening = json.dumps(messages)
    messages = add_turn(messages, "Two people on the left.", questions[1])
    messages = add_turn(messages, "They keep walking left.", questions[2])
    assert json.dumps(messages[:2]) == opening  # earlier turns untouched
    assert [m["role"] for m in messages] == ["system", "user", "assistant", "user", "assistant", "user"]
    assert [m["content"][-1]["text"] for m in messages if m["role"] == "user"] == ["Q1?", "Q2?", "Q3?"]
    images = [part for m in messages for part in m["content"] if part["type"] == "image"]
    assert len(images) == 1
    assert messages[1]["content"][0] == {"type": "image"}
    assert messages[2]["content"] == [{"type": "text", "text": "Two people on the left."}]


def test_add_turn_does_not_mutate_its_input() -> None:
    messages = build_prompt_messages("mcp", None)
    add_turn(messages, "answer", "next?")
    assert len(messages) == 2


def test_calls_return_independent_messages() -> None:
    first = build_prompt_messages("zero-shot", None)
    first[0]["content"][1]["text"] = "changed"
    assert build_prompt_messages("zero-shot", None)[0]["content"][1]["text"] == CONSTRAINED_PROMPT


def test_default_questions_follow_the_project_config() -> None:
    defaults = QuestionsSection()
    assert conversation_questions() == (
        defaults.scene_observation,
        defaults.motion_prediction,
        defaults.action_generation,
    )


@pytest.mark.parametrize("questions", [("only one",), ("a", "b"), ("a", "b", "c", "d"), ("a", "", "c"), "abc"])
def test_questions_must_be_three_texts(questions: tuple[str, ...]) -> None:
    with pytest.raises(ValueError, match="question"):
        build_prompt_messages("mcp", questions)


def test_unknown_style() -> None:
    with pytest.raises(ValueError, match="zero-shot, mcp"):
        build_prompt_messages("few-shot", None)


def test_unknown_variant_in_messages() -> None:
    with pytest.raises(ValueError, match="valid variants"):
        build_prompt_messages("mcp", None, system_variant="meta+com-robot")
