"""Monte Carlo bands: per landing and main gear the per-sample damage and peak loads (``landing_bands``), per
component the band of its accumulated damage (``component_bands``), and the ``uncertainty_band`` job kind.

Existing flights get bands once ``GEARLIFE_UNCERTAINTY_SAMPLES`` is set and an admin recompute queues their band
jobs (or they are processed again). Downgrade drops the bands and their jobs.

Revision ID: 0011
Revises: 0010
Create Date: 2026-12-25 06:00:00
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0011"
down_revision: str | None = "0010"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.create_table(
        "landing_bands",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("landing_id", sa.Integer(), nullable=False),
        sa.Column("flight_id", sa.Integer(), nullable=False),
        sa.Column("position", sa.String(length=8), nullable=False),
        sa.Column("model_version", sa.String(length=128), nullable=False),
        sa.Column("band_version", sa.String(length=128), nullable=False),
        sa.Column("samples", sa.Integer(), nullable=False),
        sa.Column("failed_samples", sa.Integer(), nullable=False),
        sa.Column("nominal_damage", sa.Double(), nullable=False),
        sa.Column("damage", sa.JSON(), nullable=False),
        sa.Column("peaks", sa.JSON(), nullable=False),
        sa.Column("peak_bands", sa.JSON(), nullable=False),
        sa.Column("damage_ratio_band", sa.JSON(), nullable=False),
        sa.Column("cpu_s", sa.Double(), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["flight_id"], ["flights.id"], name=op.f("fk_landing_bands_flight_id_flights"), ondelete="CASCADE"
        ),
        sa.ForeignKeyConstraint(
            ["landing_id"],
            ["observed_landings.id"],
            name=op.f("fk_landing_bands_landing_id_observed_landings"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_landing_bands")),
        sa.UniqueConstraint(
            "landing_id",
            "position",
            "model_version",
            "band_version",
            name=op.f("uq_landing_bands_landing_id_position_model_version_band_version"),
        ),
    )
    op.create_index(op.f("ix_landing_bands_flight_id"), "landing_bands", ["flight_id"], unique=False)
    op.create_table(
        "component_bands",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("component_id", sa.Integer(), nullable=False),
        sa.Column("model_version", sa.String(length=128), nullable=False),
        sa.Column("band_version", sa.String(length=128), nullable=False),
        sa.Column("samples", sa.Integer(), nullable=False),
        sa.Column("landings_covered", sa.Integer(), nullable=False),
        sa.Column("landings_counted", sa.Integer(), nullable=False),
        sa.Column("damage_ratios", sa.JSON(), nullable=False),
        sa.Column("ratio_p5", sa.Double(), nullable=True),
        sa.Column("ratio_p50", sa.Double(), nullable=True),
        sa.Column("ratio_p95", sa.Double(), nullable=True),
        sa.Column("nominal_coverage", sa.Double(), nullable=False),
        sa.Column("provenance", sa.JSON(), nullable=False),
        sa.Column("updated_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["component_id"],
            ["components.id"],
            name=op.f("fk_component_bands_component_id_components"),
            ondelete="CASCADE",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_component_bands")),
        sa.UniqueConstraint(
            "component_id",
            "model_version",
            "band_version",
            name=op.f("uq_component_bands_component_id_model_version_band_version"),
        ),
    )
    with op.batch_alter_table("processing_jobs") as batch:
        batch.drop_constraint(batch.f("ck_processing_jobs_kind"), type_="check")
        batch.create_check_constraint("kind", "kind IN ('process_flight', 'recompute_fatigue', 'uncertainty_band')")


def downgrade() -> None:
    op.execute("DELETE FROM processing_jobs WHERE kind = 'uncertainty_band'")
    with op.batch_alter_table("processing_jobs") as batch:
        batch.drop_constraint(batch.f("ck_processing_jobs_kind"), type_="check")
        batch.create_check_constraint("kind", "kind IN ('process_flight', 'recompute_fatigue')")
    op.drop_table("component_bands")
    op.drop_index(op.f("ix_landing_bands_flight_id"), table_name="landing_bands")
    op.drop_table("landing_bands")
