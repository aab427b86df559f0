"""From resolved records to export samples: checks, pseudonyms and the three-turn conversation.

Everything here is pure (no files), so both writers and the card see exactly the same samples: the same order,
the same pseudonyms and the same conversation texts.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from curation.export.model import ExportError
from schemas.config import QuestionsSection
from schemas.records import DifficultyLevel, ResolvedRecord, SplitName

SPLIT_ORDER: tuple[str, ...] = tuple(split.value for split in SplitName)
IMAGE_TOKEN = "<image>"
"""What VILA/LLaVA expects in front of the first human turn."""


@dataclass(frozen=True)
class Conversation:
    """The system prompt (``None`` for the ``none`` variant), the three questions and the three answers."""

    system: str | None
    questions: tuple[str, str, str]
    answers: tuple[str, str, str]

    def messages(self) -> list[dict[str, Any]]:
        """HF/TRL chat messages: content is a list of ``{"type", "text"}`` parts, ``text`` None for the image.

        One struct type for every part keeps the Arrow schema fixed; the image placeholder only opens the first
        user message, like the model sees it at inference.
        """
        messages: list[dict[str, Any]] = []
        if self.system is not None:
            messages.append({"role": "system", "content": [_text(self.system)]})
        for turn, (question, answer) in enumerate(zip(self.questions, self.answers, strict=True)):
            user = [_text(question)] if turn else [{"type": "image", "text": None}, _text(question)]
            messages.append({"role": "user", "content": user})
            messages.append({"role": "assistant", "content": [_text(answer)]})
        return messages

    def vila_turns(self) -> list[dict[str, str]]:
        """LLaVA-style turns without a system turn (VILA takes the system prompt from its registry YAML)."""
        turns: list[dict[str, str]] = []
        for turn, (question, answer) in enumerate(zip(self.questions, self.answers, strict=True)):
            turns.append({"from": "human", "value": question if turn else f"{IMAGE_TOKEN}\n{question}"})
            turns.append({"from": "gpt", "value": answer})
        return turns


def _text(text: str) -> dict[str, Any]:
    return {"type": "text", "text": text}


@dataclass(frozen=True)
class Sample:
    """One exported sample: the record, its split and conversation, and its annotators' pseudonyms."""

    record: ResolvedRecord
    split: str
    conversation: Conversation
    annotators: tuple[str, ...]

    @property
    def id(self) -> str:
        return self.record.item.id

    @property
    def answer(self) -> str:
        return self.conversation.answers[2]

    @property
    def difficulty(self) -> DifficultyLevel:
        assert self.record.difficulty is not None  # checked by build_samples
        return self.record.difficulty

    @property
    def environment(self) -> str | None:
        """The consensus attribute, else what the item's metadata said."""
        env = self.record.attributes.environment or self.record.item.environment
        return env.value if env is not None else None


def questions_of(section: QuestionsSection) -> tuple[str, str, str]:
    return (section.scene_observation, section.motion_prediction, section.action_generation)


def pseudonyms(records: Sequence[ResolvedRecord]) -> dict[str, str]:
    """Real annotator name -> ``annotator_01``…, numbered by sorted real name, so stable within an export."""
    names = sorted({name for record in records for name in record.annotators})
    width = max(2, len(str(len(names))))
    return {name: f"annotator_{index:0{width}d}" for index, name in enumerate(names, start=1)}


def build_samples(
    records: Sequence[ResolvedRecord],
    questions: tuple[str, str, str],
    system: str | None,
    *,
    project_hint: str = "PROJECT",
) -> list[Sample]:
    """Check that the records can be published and turn them into samples, ordered by split then ingest order.

    Refuses (``ExportError``, one line) an empty list, records without a split or a difficulty tag (naming the
    command that assigns them) and duplicate items.
    """
    if not records:
        raise ExportError(
            f"nothing to export: no resolved records with a split; run `maction consensus {project_hint}`, "
            f"`maction difficulty {project_hint}` and `maction split {project_hint}` first"
        )
    unsplit = [r.item.id for r in records if r.split is None]
    if unsplit:
        raise ExportError(
            f"no split for {_count(unsplit, 'record')} (e.g. {unsplit[0]}): run `maction split {project_hint}` first"
        )
    untagged = [r.item.id for r in records if r.difficulty is None]
    if untagged:
        raise ExportError(
            f"no difficulty tag for {_count(untagged, 'record')} (e.g. {untagged[0]}): "
            f"run `maction difficulty {project_hint}` first"
        )
    duplicates = [item for item, n in Counter(r.item.id for r in records).items() if n > 1]
    if duplicates:
        raise ExportError(f"item {duplicates[0]} appears in more than one record; export one record per item")
    names = pseudonyms(records)
    ordered = sorted(records, key=lambda r: (SPLIT_ORDER.index(_split(r)), r.item.position, r.item.id))
    return [
        Sample(
            record=r,
            split=_split(r),
            conversation=Conversation(
                system=system,
                questions=questions,
                answers=(r.scene_description, r.motion_prediction, r.ranking.format()),
            ),
            annotators=tuple(names[name] for name in r.annotators),
        )
        for r in ordered
    ]


def _split(record: ResolvedRecord) -> str:
    assert record.split is not None
    return record.split.value


def _count(values: Sequence[Any], noun: str) -> str:
    return f"{len(values)} {noun}{'' if len(values) == 1 else 's'}"


def split_counts(samples: Sequence[Sample]) -> dict[str, int]:
    """Samples per split, every split named (zero when empty), in the canonical split order."""
    counts = Counter(s.split for s in samples)
    return {split: counts.get(split, 0) for split in SPLIT_ORDER}
