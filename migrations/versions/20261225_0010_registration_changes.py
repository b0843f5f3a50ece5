"""Aircraft registration changes: an aircraft re-registered keeps its flights, and a file recorded before the
change is checked against the registration in force then.

Revision ID: 0010
Revises: 0009
Create Date: 2026-12-25 06:00:00
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0010"
down_revision: str | None = "0009"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.create_table(
        "aircraft_registration_changes",
        sa.Column("id", sa.Integer(), nullable=False),
        sa.Column("aircraft_id", sa.Integer(), nullable=False),
        sa.Column("previous_registration", sa.String(length=16), nullable=False),
        sa.Column("registration", sa.String(length=16), nullable=False),
        sa.Column("effective_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("recorded_by_key_id", sa.Integer(), nullable=True),
        sa.Column("recorded_at", sa.DateTime(timezone=True), nullable=False),
        sa.ForeignKeyConstraint(
            ["aircraft_id"],
            ["aircraft.id"],
            name=op.f("fk_aircraft_registration_changes_aircraft_id_aircraft"),
            ondelete="CASCADE",
        ),
        sa.ForeignKeyConstraint(
            ["recorded_by_key_id"],
            ["api_keys.id"],
            name=op.f("fk_aircraft_registration_changes_recorded_by_key_id_api_keys"),
            ondelete="SET NULL",
        ),
        sa.PrimaryKeyConstraint("id", name=op.f("pk_aircraft_registration_changes")),
        sa.UniqueConstraint(
            "aircraft_id", "effective_at", name=op.f("uq_aircraft_registration_changes_aircraft_id_effective_at")
        ),
    )
    with op.batch_alter_table("aircraft_registration_changes", schema=None) as batch_op:
        batch_op.create_index(batch_op.f("ix_aircraft_registration_changes_aircraft_id"), ["aircraft_id"])


def downgrade() -> None:
    with op.batch_alter_table("aircraft_registration_changes", schema=None) as batch_op:
        batch_op.drop_index(batch_op.f("ix_aircraft_registration_changes_aircraft_id"))
    op.drop_table("aircraft_registration_changes")
