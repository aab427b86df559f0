"""Table definitions. Changes here need a migration in ``curation/migrations/versions``."""

from sqlalchemy import (
    Boolean,
    Column,
    DateTime,
    Float,
    ForeignKey,
    Index,
    Integer,
    MetaData,
    String,
    Table,
    Text,
    UniqueConstraint,
)

metadata = MetaData(
    naming_convention={
        "ix": "ix_%(column_0_label)s",
        "uq": "uq_%(table_name)s_%(column_0_name)s",
        "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
        "pk": "pk_%(table_name)s",
    }
)

items = Table(
    "items",
    metadata,
    Column("id", String(64), primary_key=True),
    Column("sha256", String(64), nullable=False, unique=True),
    Column("file_name", Text, nullable=False),
    Column("media_path", Text, nullable=False),
    Column("width", Integer, nullable=False),
    Column("height", Integer, nullable=False),
    Column("source", Text),
    Column("sequence_id", Text),
    Column("frame_index", Integer),
    Column("environment", String(16)),
    Column("metadata_json", Text, nullable=False, default="{}"),
    Column("ingested_at", DateTime(timezone=True), nullable=False),
    Column("position", Integer, nullable=False, unique=True),
)
Index("ix_items_file_name", items.c.file_name)

users = Table(
    "users",
    metadata,
    Column("name", String(128), primary_key=True),
    Column("roles", Text, nullable=False),
    Column("password_hash", Text),
    Column("active", Boolean, nullable=False, default=True),
    Column("created_at", DateTime(timezone=True), nullable=False),
)

_payload_columns = (
    "scene_description",
    "motion_prediction",
    "judgements_json",
    "tie_order_json",
    "ranking_json",
    "environment",
    "crowd_density",
    "route_options",
    "influential_pedestrians",
    "static_obstacles",
    "unsure",
    "comment",
    "override_reason",
)

annotations = Table(
    "annotations",
    metadata,
    Column("id", Integer, primary_key=True, autoincrement=True),
    Column("item_id", String(64), ForeignKey("items.id"), nullable=False),
    Column("annotator", String(128), ForeignKey("users.name"), nullable=False),
    Column("status", String(16), nullable=False),
    Column("revision", Integer, nullable=False, default=0),
    Column("scene_description", Text, nullable=False, default=""),
    Column("motion_prediction", Text, nullable=False, default=""),
    Column("judgements_json", Text),
    Column("tie_order_json", Text),
    Column("ranking_json", Text),
    Column("environment", String(16)),
    Column("crowd_density", String(16)),
    Column("route_options", Integer),
    Column("influential_pedestrians", Integer),
    Column("static_obstacles", String(16)),
    Column("unsure", Boolean, nullable=False, default=False),
    Column("comment", Text, nullable=False, default=""),
    Column("override_reason", Text, nullable=False, default=""),
    Column("skip_reason", Text, nullable=False, default=""),
    Column(
        "draft_json", Text, doc="unsaved form state; kept apart so editing a submitted item never un-submits it"
    ),
    Column("active_seconds", Float),
    Column("started_at", DateTime(timezone=True)),
    Column("submitted_at", DateTime(timezone=True)),
    Column("updated_at", DateTime(timezone=True), nullable=False),
    Column("protocol_version", String(16), nullable=False),
    Column("origin", String(16), nullable=False, default="app"),
    UniqueConstraint("item_id", "annotator", name="uq_annotations_item_annotator"),
)
Index("ix_annotations_item_status", annotations.c.item_id, annotations.c.status)
Index("ix_annotations_annotator_status", annotations.c.annotator, annotations.c.status)

annotation_revisions = Table(
    "annotation_revisions",
    metadata,
    Column("id", Integer, primary_key=True, autoincrement=True),
    Column("annotation_id", Integer, ForeignKey("annotations.id"), nullable=False),
    Column("revision", Integer, nullable=False),
    Column("status", String(16), nullable=False),
    Column("snapshot_json", Text, nullable=False),
    Column("recorded_at", DateTime(timezone=True), nullable=False),
    UniqueConstraint("annotation_id", "revision", name="uq_annotation_revisions_annotation_revision"),
)

leases = Table(
    "leases",
    metadata,
    Column("item_id", String(64), ForeignKey("items.id"), primary_key=True),
    Column("annotator", String(128), ForeignKey("users.name"), primary_key=True),
    Column("expires_at", DateTime(timezone=True), nullable=False),
)
Index("ix_leases_item_expires", leases.c.item_id, leases.c.expires_at)

PAYLOAD_COLUMNS = _payload_columns

consensus_results = Table(
    "consensus_results",
    metadata,
    Column("item_id", String(64), ForeignKey("items.id"), primary_key=True),
    Column("tier", String(16), nullable=False),
    Column("ranking_json", Text),
    Column("reasons_json", Text, nullable=False),
    Column("scene_description", Text, nullable=False),
    Column("motion_prediction", Text, nullable=False),
    Column("attributes_json", Text, nullable=False),
    Column("provenance_json", Text, nullable=False),
    Column("sources_json", Text, nullable=False),  # [[annotation id, revision], ...] the result was built from
    Column("computed_at", DateTime(timezone=True), nullable=False),
)

decisions = Table(
    "decisions",
    metadata,
    Column("id", Integer, primary_key=True, autoincrement=True),
    Column("item_id", String(64), ForeignKey("items.id"), nullable=False),
    Column("kind", String(32), nullable=False),
    Column("ranking_json", Text, nullable=False),
    Column("scene_description", Text, nullable=False),
    Column("motion_prediction", Text, nullable=False),
    Column("attributes_json", Text, nullable=False),
    Column("reason", Text, nullable=False),
    Column("decided_by", String(128), nullable=False),
    Column("decided_at", DateTime(timezone=True), nullable=False),
)
Index("ix_decisions_item_id", decisions.c.item_id)

difficulty_tags = Table(
    "difficulty_tags",
    metadata,
    Column("item_id", String(64), ForeignKey("items.id"), primary_key=True),
    Column("level", String(16), nullable=False),
    Column("factors_json", Text, nullable=False),
    Column("origin", String(16), nullable=False),  # rules | override
    Column("set_by", String(128)),
    Column("reason", Text, nullable=False, default=""),
    Column("set_at", DateTime(timezone=True), nullable=False),
)

splits = Table(
    "splits",
    metadata,
    Column("item_id", String(64), ForeignKey("items.id"), primary_key=True),
    Column("split", String(16), nullable=False),
    Column("seed", Integer, nullable=False),
    Column("assigned_at", DateTime(timezone=True), nullable=False),
)
