"""Curation results: consensus, human decisions (append-only), difficulty tags, splits.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-13
"""

import sqlalchemy as sa
from alembic import op

revision = "0002"
down_revision = "0001"
branch_labels = None
depends_on = None


def _item_fk(table: str) -> sa.Column:
    return sa.Column(
        "item_id", sa.String(64), sa.ForeignKey("items.id", name=f"fk_{table}_item_id_items"), nullable=False
    )


def upgrade() -> None:
    op.create_table(
        "consensus_results",
        _item_fk("consensus_results"),
        sa.Column("tier", sa.String(16), nullable=False),
        sa.Column("ranking_json", sa.Text),
        sa.Column("reasons_json", sa.Text, nullable=False),
        sa.Column("scene_description", sa.Text, nullable=False),
        sa.Column("motion_prediction", sa.Text, nullable=False),
        sa.Column("attributes_json", sa.Text, nullable=False),
        sa.Column("provenance_json", sa.Text, nullable=False),
        sa.Column("sources_json", sa.Text, nullable=False),
        sa.Column("computed_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("item_id", name="pk_consensus_results"),
    )
    op.create_table(
        "decisions",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        _item_fk("decisions"),
        sa.Column("kind", sa.String(32), nullable=False),
        sa.Column("ranking_json", sa.Text, nullable=False),
        sa.Column("scene_description", sa.Text, nullable=False),
        sa.Column("motion_prediction", sa.Text, nullable=False),
        sa.Column("attributes_json", sa.Text, nullable=False),
        sa.Column("reason", sa.Text, nullable=False),
        sa.Column("decided_by", sa.String(128), nullable=False),
        sa.Column("decided_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("id", name="pk_decisions"),
    )
    op.create_index("ix_decisions_item_id", "decisions", ["item_id"])
    op.create_table(
        "difficulty_tags",
        _item_fk("difficulty_tags"),
        sa.Column("level", sa.String(16), nullable=False),
        sa.Column("factors_json", sa.Text, nullable=False),
        sa.Column("origin", sa.String(16), nullable=False),
        sa.Column("set_by", sa.String(128)),
        sa.Column("reason", sa.Text, nullable=False),
        sa.Column("set_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("item_id", name="pk_difficulty_tags"),
    )
    op.create_table(
        "splits",
        _item_fk("splits"),
        sa.Column("split", sa.String(16), nullable=False),
        sa.Column("seed", sa.Integer, nullable=False),
        sa.Column("assigned_at", sa.DateTime(timezone=True), nullable=False),
        sa.PrimaryKeyConstraint("item_id", name="pk_splits"),
    )


def downgrade() -> None:
    for table in ("splits", "difficulty_tags", "decisions", "consensus_results"):
        op.drop_table(table)
