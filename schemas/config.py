"""Project configuration (``maction.toml``). Every setting has a description; the README documents each."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from schemas.actions import TrafficSide


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class ProjectSection(_Section):
    name: str = Field("maction-dataset", description="Dataset name used in exports and the dataset card.")
    license: str = Field("cc-by-nc-4.0", description="License identifier written into the dataset card.")


class DatabaseSection(_Section):
    url: str = Field(
        "",
        description="SQLAlchemy database URL. Empty means the embedded SQLite file maction.db in the project.",
    )
    busy_timeout_ms: int = Field(30000, ge=0, description="How long a SQLite writer waits for a lock (ms).")


class AssignmentSection(_Section):
    overlap: int = Field(
        2, ge=1, le=10, description="Submitted annotations needed per item, from distinct people."
    )
    lease_minutes: float = Field(30, gt=0, description="How long an opened item stays reserved for its annotator.")


class ProtocolSection(_Section):
    traffic_side: TrafficSide = Field(
        TrafficSide.KEEP_RIGHT,
        description="keep_right ranks right before left in ties; keep_left the reverse.",
    )


class QuestionsSection(_Section):
    scene_observation: str = Field(
        "Describe the scene: where are the pedestrians and obstacles relative to the robot, "
        "and which areas are drivable?",
        description="Turn-1 question (scene observation).",
    )
    motion_prediction: str = Field(
        "Predict how the pedestrians will move in the next few seconds and whether they will "
        "cross the robot's path.",
        description="Turn-2 question (pedestrian motion prediction).",
    )
    action_generation: str = Field(
        "Which actions can the robot take now? Rank all executable actions from: Move forward, "
        "Move forward-left, Move forward-right, Turn left, Turn right, Stop.",
        description="Turn-3 question (ranked action generation).",
    )


class ConsensusSection(_Section):
    min_jaccard: float = Field(
        0.5, ge=0, le=1, description="Below this Jaccard of A and B an item is adjudicated."
    )
    max_kendall: float = Field(0.2, ge=0, le=1, description="Above this normalised K^(1/2) an item is reviewed.")
    max_symmetric_difference: int = Field(
        2, ge=1, description="At or above this many actions in A xor B an item is reviewed."
    )


class DifficultySection(_Section):
    min_route_options: int = Field(2, ge=1, description="route_options at or above this fires the road factor.")
    min_influential_pedestrians: int = Field(
        3, ge=0, description="influential_pedestrians at or above this fires the pedestrian factor."
    )
    obstacle_levels: list[str] = Field(
        ["some", "cluttered"], description="static_obstacles values that fire the environment factor."
    )


class ImagesSection(_Section):
    max_pixels: int = Field(
        40_000_000, ge=1, description="Images with more pixels are rejected at ingest (decompression bombs)."
    )
    display_max_side: int = Field(1280, ge=64, description="Longest side of the display copy served to the app.")


class ServerSection(_Section):
    host: str = Field("127.0.0.1", description="Address the app binds to.")
    port: int = Field(7860, ge=1, le=65535, description="Port the app listens on.")
    max_failed_logins: int = Field(5, ge=1, description="Failed logins per user before a pause.")
    login_pause_seconds: float = Field(60, ge=0, description="Length of that pause.")
    concurrency: int = Field(8, ge=1, description="Requests handled in parallel.")


class ProjectConfig(_Section):
    """All settings of a project. Environment variables ``MACTION_<SECTION>_<KEY>`` override the file."""

    project: ProjectSection = Field(default_factory=ProjectSection)
    database: DatabaseSection = Field(default_factory=DatabaseSection)
    assignment: AssignmentSection = Field(default_factory=AssignmentSection)
    protocol: ProtocolSection = Field(default_factory=ProtocolSection)
    questions: QuestionsSection = Field(default_factory=QuestionsSection)
    consensus: ConsensusSection = Field(default_factory=ConsensusSection)
    difficulty: DifficultySection = Field(default_factory=DifficultySection)
    images: ImagesSection = Field(default_factory=ImagesSection)
    server: ServerSection = Field(default_factory=ServerSection)


def iter_settings() -> list[tuple[str, str, object, str]]:
    """(section, key, default, description) for every setting — the documented registry."""
    rows = []
    for section, field in ProjectConfig.model_fields.items():
        model = field.annotation
        assert isinstance(model, type) and issubclass(model, BaseModel)
        for key, info in model.model_fields.items():
            default = info.get_default(call_default_factory=True)
            rows.append((section, key, getattr(default, "value", default), info.description or ""))
    return rows
