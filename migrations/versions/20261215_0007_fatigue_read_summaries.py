"""Fatigue read summaries kept at damage commit, so reads scan no damage rows: per component state the
hard-landing count, the log card's cycles since induction and the landings without flight data; per operator,
part number and model version the imputed damage per landing.

Existing states get them at their next sync (a flight, a log-card entry or an admin recompute).

Revision ID: 0007
Revises: 0006
Create Date: 2026-12-15 17:00:00
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0007"
down_revision: str | None = "0006"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

SUMMARY_COLUMNS = ("hard_landings", "log_card_cycles", "landings_without_data")


def upgrade() -> None:
    op.create_table(
        "imputed_damage_rates",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("operator_id", sa.Integer(), nullable=False),
        sa.Column("part_number", sa.String(length=64), nullable=False),
        sa.Column("model_version", sa.String(length=128), nullable=False),
        sa.Column("percentile", sa.Double(), nullable=False),
        sa.Column("landings", sa.Integer(), nullable=False),
        sa.Column("damage_per_landing", sa.Double(), nullable=True),
        sa.Column("updated_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["operator_id"],
            ["operators.id"],
            name=op.f("fk_imputed_damage_rates_operator_id_operators"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_imputed_damage_rates")),
        sa.UniqueConstraint(
            "operator_id",
            "part_number",
            "model_version",
            name=op.f("uq_imputed_damage_rates_operator_id_part_number_model_version"),
        ),
    )
    with op.batch_alter_table("component_fatigue_states") as batch:
        for name in SUMMARY_COLUMNS:
            batch.add_column(sa.Column(name, sa.Integer(), server_default="0", nullable=False))


def downgrade() -> None:
    with op.batch_alter_table("component_fatigue_states") as batch:
        for name in reversed(SUMMARY_COLUMNS):
            batch.drop_column(name)
    op.drop_table("imputed_damage_rates")
