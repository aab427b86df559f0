"""Pydantic models and enums of maction-curation. Imports nothing from the other packages."""

from schemas.actions import ACTION_NAMES, ACTIONS, Action, Judgement, TrafficSide, default_tie_order
from schemas.ranking import (
    ParseResult,
    Ranking,
    RankingError,
    derive_ranking,
    format_ranking,
    full_tie_order,
    parse_ranking,
    protocol_deviations,
)

__all__ = [
    "ACTIONS",
    "ACTION_NAMES",
    "Action",
    "Judgement",
    "ParseResult",
    "Ranking",
    "RankingError",
    "TrafficSide",
    "default_tie_order",
    "derive_ranking",
    "format_ranking",
    "full_tie_order",
    "parse_ranking",
    "protocol_deviations",
]

from schemas.annotation import (
    PROTOCOL_VERSION,
    SCENE_ATTRIBUTE_NAMES,
    Annotation,
    AnnotationInput,
    AnnotationStatus,
    CrowdDensity,
    Environment,
    Item,
    Role,
    SceneAttributes,
    StaticObstacles,
    Submission,
    User,
)
from schemas.config import ProjectConfig, iter_settings

__all__ += [
    "PROTOCOL_VERSION",
    "SCENE_ATTRIBUTE_NAMES",
    "Annotation",
    "AnnotationInput",
    "AnnotationStatus",
    "CrowdDensity",
    "Environment",
    "Item",
    "ProjectConfig",
    "Role",
    "SceneAttributes",
    "StaticObstacles",
    "Submission",
    "User",
    "iter_settings",
]

from schemas.records import (  # noqa: E402
    DIFFICULTY_LEVELS,
    ConsensusTier,
    DecisionKind,
    DifficultyLevel,
    ResolvedRecord,
    SplitName,
)

__all__ += ["DIFFICULTY_LEVELS", "ConsensusTier", "DecisionKind", "DifficultyLevel", "ResolvedRecord", "SplitName"]
