"""Initial schema: items, users, annotations with revision history, leases.

Revision ID: 0001
Revises:
Create Date: 2026-12-13
"""

import sqlalchemy as sa
from alembic import op

revision = "0001"
down_revision = None
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "items",
        sa.Column("id", sa.String(64), primary_key=True),
        sa.Column("sha256", sa.String(64), nullable=False),
        sa.Column("file_name", sa.Text, nullable=False),
        sa.Column("media_path", sa.Text, nullable=False),
        sa.Column("width", sa.Integer, nullable=False),
        sa.Column("height", sa.Integer, nullable=False),
        sa.Column("source", sa.Text),
        sa.Column("sequence_id", sa.Text),
        sa.Column("frame_index", sa.Integer),
        sa.Column("environment", sa.String(16)),
        sa.Column("metadata_json", sa.Text, nullable=False),
        sa.Column("ingested_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("position", sa.Integer, nullable=False),
        sa.PrimaryKeyConstraint("id", name="pk_items"),
        sa.UniqueConstraint("sha256", name="uq_items_sha256"),
        sa.UniqueConstraint("position", name="uq_items_position"),
    )
    op.create_index("ix_items_file_name", "items", ["file_name"])
    op.create_table(
        "users",
        sa.Column("name", sa.String(128), primary_key=True),
        sa.Column("roles", sa.Text, nullable=False),
        sa.Column("password_hash", sa.Text),
        sa.Column("active", sa.Boolean, nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("name", name="pk_users"),
    )
    op.create_table(
        "annotations",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column(
            "item_id",
            sa.String(64),
            sa.ForeignKey("items.id", name="fk_annotations_item_id_items"),
            nullable=False,
        ),
        sa.Column(
            "annotator",
            sa.String(128),
            sa.ForeignKey("users.name", name="fk_annotations_annotator_users"),
            nullable=False,
        ),
        sa.Column("status", sa.String(16), nullable=False),
        sa.Column("revision", sa.Integer, nullable=False),
        sa.Column("scene_description", sa.Text, nullable=False),
        sa.Column("motion_prediction", sa.Text, nullable=False),
        sa.Column("judgements_json", sa.Text),
        sa.Column("tie_order_json", sa.Text),
        sa.Column("ranking_json", sa.Text),
        sa.Column("environment", sa.String(16)),
        sa.Column("crowd_density", sa.String(16)),
        sa.Column("route_options", sa.Integer),
        sa.Column("influential_pedestrians", sa.Integer),
        sa.Column("static_obstacles", sa.String(16)),
        sa.Column("unsure", sa.Boolean, nullable=False),
        sa.Column("comment", sa.Text, nullable=False),
        sa.Column("override_reason", sa.Text, nullable=False),
        sa.Column("skip_reason", sa.Text, nullable=False),
        sa.Column("draft_json", sa.Text),
        sa.Column("active_seconds", sa.Float),
        sa.Column("started_at", sa.DateTime(timezone=True)),
        sa.Column("submitted_at", sa.DateTime(timezone=True)),
        sa.Column("updated_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("protocol_version", sa.String(16), nullable=False),
        sa.Column("origin", sa.String(16), nullable=False),
        sa.PrimaryKeyConstraint("id", name="pk_annotations"),
        sa.UniqueConstraint("item_id", "annotator", name="uq_annotations_item_annotator"),
    )
    op.create_index("ix_annotations_item_status", "annotations", ["item_id", "status"])
    op.create_index("ix_annotations_annotator_status", "annotations", ["annotator", "status"])
    op.create_table(
        "annotation_revisions",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column(
            "annotation_id",
            sa.Integer,
            sa.ForeignKey("annotations.id", name="fk_annotation_revisions_annotation_id_annotations"),
            nullable=False,
        ),
        sa.Column("revision", sa.Integer, nullable=False),
        sa.Column("status", sa.String(16), nullable=False),
        sa.Column("snapshot_json", sa.Text, nullable=False),
        sa.Column("recorded_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("id", name="pk_annotation_revisions"),
        sa.UniqueConstraint("annotation_id", "revision", name="uq_annotation_revisions_annotation_revision"),
    )
    op.create_table(
        "leases",
        sa.Column(
            "item_id", sa.String(64), sa.ForeignKey("items.id", name="fk_leases_item_id_items"), nullable=False
        ),
        sa.Column(
            "annotator",
            sa.String(128),
            sa.ForeignKey("users.name", name="fk_leases_annotator_users"),
            nullable=False,
        ),
        sa.Column("expires_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("item_id", "annotator", name="pk_leases"),
    )
    op.create_index("ix_leases_item_expires", "leases", ["item_id", "expires_at"])


def downgrade() -> None:
    op.drop_table("leases")
    op.drop_table("annotation_revisions")
    op.drop_table("annotations")
    op.drop_table("users")
    op.drop_table("items")
