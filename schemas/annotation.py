"""Items, users, scene attributes and annotations (SPEC §2)."""

from __future__ import annotations

from datetime import datetime
from enum import StrEnum
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, StringConstraints, field_validator, model_validator

from schemas.actions import Action, Judgement
from schemas.ranking import Ranking, derive_ranking, protocol_deviations

PROTOCOL_VERSION = "1"
"""Version of the annotation protocol an annotation was made under (stored with each annotation)."""


class Environment(StrEnum):
    INDOOR = "indoor"
    OUTDOOR = "outdoor"


class CrowdDensity(StrEnum):
    NONE = "none"
    SPARSE = "sparse"
    MODERATE = "moderate"
    DENSE = "dense"


class StaticObstacles(StrEnum):
    NONE = "none"
    SOME = "some"
    CLUTTERED = "cluttered"


class Role(StrEnum):
    ANNOTATOR = "annotator"
    ADJUDICATOR = "adjudicator"
    MAINTAINER = "maintainer"


class AnnotationStatus(StrEnum):
    DRAFT = "draft"
    SUBMITTED = "submitted"
    SKIPPED = "skipped"


class SceneAttributes(BaseModel):
    """What the annotator observed about the scene; drives difficulty tags. Every field may be unknown."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    environment: Environment | None = Field(None, description="indoor or outdoor")
    crowd_density: CrowdDensity | None = Field(None, description="none, sparse, moderate or dense")
    route_options: int | None = Field(None, ge=1, description="distinct traversable routes visible")
    influential_pedestrians: int | None = Field(None, ge=0, description="pedestrians that influence the action")
    static_obstacles: StaticObstacles | None = Field(None, description="none, some or cluttered")

    def missing(self) -> list[str]:
        return [name for name, value in self if value is None]


SCENE_ATTRIBUTE_NAMES: tuple[str, ...] = tuple(SceneAttributes.model_fields)

NonBlank = Annotated[str, StringConstraints(strip_whitespace=True, min_length=1)]


class Item(BaseModel):
    """One ingested image and its source metadata."""

    model_config = ConfigDict(extra="forbid")

    id: str = Field(description="content hash (sha256 prefix)")
    sha256: str
    file_name: str = Field(description="original file name")
    media_path: str = Field(description="path inside the project's media/ folder")
    width: int
    height: int
    source: str | None = None
    sequence_id: str | None = None
    frame_index: int | None = None
    environment: Environment | None = None
    metadata: dict[str, Any] = Field(default_factory=dict, description="other metadata columns, verbatim")
    ingested_at: datetime | None = None
    position: int = Field(0, description="ingest order")

    def prefill(self) -> SceneAttributes:
        """Scene attributes known from metadata, for prefilling the annotation form."""
        known = {k: self.metadata.get(k) for k in SCENE_ATTRIBUTE_NAMES if self.metadata.get(k) not in (None, "")}
        if self.environment is not None:
            known["environment"] = self.environment
        try:
            return SceneAttributes.model_validate(known)
        except ValueError:
            return SceneAttributes(environment=self.environment)


class User(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: NonBlank
    roles: frozenset[Role]
    has_password: bool = False

    def has(self, role: Role) -> bool:
        return role in self.roles


class AnnotationInput(BaseModel):
    """What an annotator hands in for one item, from the app or an import. Validated the same way."""

    model_config = ConfigDict(extra="forbid")

    scene_description: str = ""
    motion_prediction: str = ""
    judgements: dict[Action, Judgement] | None = None
    tie_order: tuple[Action, ...] | None = None
    ranking: Ranking | None = None
    attributes: SceneAttributes = Field(default_factory=SceneAttributes)
    unsure: bool = False
    comment: str = ""
    override_reason: str = ""
    active_seconds: float | None = Field(None, ge=0)

    @field_validator("scene_description", "motion_prediction", "comment", "override_reason")
    @classmethod
    def _strip(cls, value: str) -> str:
        return value.strip()


class Submission(AnnotationInput):
    """A complete annotation: both texts, a ranking, and — when judgements are given — protocol compliance.

    If judgements are given and no ranking, the ranking is derived. If both are given and the ranking
    deviates from the protocol, an ``override_reason`` is required (the deviation is recorded).
    """

    scene_description: NonBlank
    motion_prediction: NonBlank

    @model_validator(mode="after")
    def _complete(self) -> Submission:
        if self.judgements is not None:
            derived = derive_ranking(self.judgements, self.tie_order)
            if self.ranking is None:
                object.__setattr__(self, "ranking", derived)
            else:
                if set(self.ranking) != set(derived):
                    raise ValueError(
                        "the ranking must contain exactly the actions not judged excluded: "
                        + "; ".join(protocol_deviations(self.ranking, self.judgements))
                    )
                if self.deviations() and not self.override_reason:
                    raise ValueError(
                        "the order deviates from the protocol ("
                        + "; ".join(self.deviations())
                        + "): give an override reason"
                    )
        if self.ranking is None:
            raise ValueError("a ranking (or judgements for every action) is required")
        return self

    def deviations(self) -> list[str]:
        if self.judgements is None or self.ranking is None:
            return []
        return protocol_deviations(self.ranking, self.judgements)


class Annotation(AnnotationInput):
    """One annotator's annotation of one item, as stored."""

    id: int
    item_id: str
    annotator: str
    status: AnnotationStatus
    revision: int = 0
    skip_reason: str = ""
    started_at: datetime | None = None
    submitted_at: datetime | None = None
    updated_at: datetime | None = None
    protocol_version: str = PROTOCOL_VERSION
    origin: str = Field("app", description="app or import")
