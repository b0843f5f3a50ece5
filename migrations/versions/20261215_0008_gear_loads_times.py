"""Stored axle loads keep their sample times as a file: the observer's output is not evenly spaced (its
step changes between simulation phases), so a start and a rate (0006) cannot describe it.

Rows stored before (observer-1.0) have no times file.

Revision ID: 0008
Revises: 0007
Create Date: 2026-12-15 17:00:00.000000
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0008"
down_revision: str | None = "0007"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("observed_gear_loads", schema=None) as batch_op:
        batch_op.add_column(sa.Column("time_path", sa.String(length=500), nullable=True))
        batch_op.drop_column("sample_rate_hz")
        batch_op.drop_column("start_time_s")


def downgrade() -> None:
    with op.batch_alter_table("observed_gear_loads", schema=None) as batch_op:
        batch_op.add_column(sa.Column("start_time_s", sa.Double(), nullable=True))
        batch_op.add_column(sa.Column("sample_rate_hz", sa.Double(), nullable=False, server_default="1000.0"))
        batch_op.drop_column("time_path")
