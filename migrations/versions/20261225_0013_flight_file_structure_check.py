"""Flight files record the version of the upload's structure check they passed, so the worker does not walk an
accepted HDF5 file's objects a second time (null for files stored before: the worker still checks those).

Revision ID: 0013
Revises: 0012
Create Date: 2026-12-25 06:10:00
"""

from __future__ import annotations

from collections.abc import Sequence

import sqlalchemy as sa
from alembic import op

revision: str = "0013"
down_revision: str | None = "0012"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    with op.batch_alter_table("flight_files", schema=None) as batch_op:
        batch_op.add_column(sa.Column("structure_check_version", sa.Integer(), nullable=True))


def downgrade() -> None:
    # in place (SQLite >= 3.35 drops a column natively): rebuilding flight_files would drop it first, and its
    # flights with it (ON DELETE CASCADE)
    with op.batch_alter_table("flight_files", schema=None, recreate="never") as batch_op:
        batch_op.drop_column("structure_check_version")
