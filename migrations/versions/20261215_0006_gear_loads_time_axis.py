"""The time axis of stored axle loads: first sample time and sample rate.

Rows stored before (observer-1.0) keep a null start time; their rate is the observer's output
rate, which the service never changed (1000 Hz).

Revision ID: 0006
Revises: 0005
Create Date: 2026-12-15 17:00:00.000000
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0006"
down_revision: str | None = "0005"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("observed_gear_loads", schema=None) as batch_op:
        batch_op.add_column(sa.Column("start_time_s", sa.Double(), nullable=True))
        batch_op.add_column(sa.Column("sample_rate_hz", sa.Double(), nullable=False, server_default="1000.0"))
    with op.batch_alter_table("observed_gear_loads", schema=None) as batch_op:
        batch_op.alter_column("sample_rate_hz", server_default=None)


def downgrade() -> None:
    with op.batch_alter_table("observed_gear_loads", schema=None) as batch_op:
        batch_op.drop_column("sample_rate_hz")
        batch_op.drop_column("start_time_s")
