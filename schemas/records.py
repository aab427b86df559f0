"""Curated records: what consensus, difficulty and split produce, and what exports consume."""

from __future__ import annotations

from enum import StrEnum

from pydantic import BaseModel, ConfigDict, Field

from schemas.annotation import Item, SceneAttributes
from schemas.ranking import Ranking


class ConsensusTier(StrEnum):
    AUTO = "auto"
    REVIEW = "review"
    ADJUDICATE = "adjudicate"


class DifficultyLevel(StrEnum):
    EASY = "easy"
    MEDIUM = "medium"
    DIFFICULT = "difficult"


DIFFICULTY_LEVELS: tuple[str, ...] = tuple(level.value for level in DifficultyLevel)


class SplitName(StrEnum):
    TRAIN = "train"
    TEST = "test"


class DecisionKind(StrEnum):
    """How a final label came about (provenance)."""

    AUTO = "auto"  # consensus accepted without a person (tier auto)
    ACCEPT_A = "accept_a"
    ACCEPT_B = "accept_b"
    ACCEPT_SUGGESTION = "accept_suggestion"
    EDIT = "edit"
    BULK_REVIEW = "bulk_review"  # `maction consensus --accept-review`
    OFFLINE = "offline"  # `maction adjudicate --from FILE`


class ResolvedRecord(BaseModel):
    """One item's final label, ready for export: the ground truth the dataset publishes."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    item: Item
    ranking: Ranking
    scene_description: str
    motion_prediction: str
    attributes: SceneAttributes = Field(default_factory=SceneAttributes)
    tier: ConsensusTier
    decision: DecisionKind
    decided_by: str | None = Field(None, description="adjudicator name, None for auto consensus")
    annotators: tuple[str, ...] = Field((), description="real annotator names (pseudonymised on export)")
    difficulty: DifficultyLevel | None = None
    difficulty_factors: tuple[str, ...] = ()
    split: SplitName | None = None
