"""The streaming state of a component (rainflow residues and closed-cycle damage, rewritten at every flight) is
stored as compact little-endian bytes (``models.fatigue.pack_streaming_state``, layout 1; ~180 kB on the bench
fleet) instead of two JSON columns (~400 kB of text); the damage rows' checkpoints (``.npz`` until now) take the
same form.
Existing rows are converted exactly (every float kept bit for bit); downgrade converts them back.

Revision ID: 0012
Revises: 0011
Create Date: 2026-12-25 06:00:00
"""

from __future__ import annotations

import io
import json
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np
import sqlalchemy as sa
from alembic import op

from models.fatigue import RainflowState, pack_streaming_state, unpack_streaming_state

revision: str = "0012"
down_revision: str | None = "0011"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None

STATES = "component_fatigue_states"
CONTRIBUTIONS = "damage_contributions"


def _json(value: Any) -> Any:
    """A JSON column's value as the driver gave it (psycopg parses ``json``, sqlite3 gives text)."""
    return json.loads(value) if isinstance(value, str | bytes) else value


def _rows(table: sa.TableClause, *columns: str) -> Iterator[sa.Row[Any]]:
    """``id`` and ``columns`` of every row of ``table`` with a non-null first column, one row in memory at a
    time (a row holds a few hundred kB)."""
    bind = op.get_bind()
    ids = bind.execute(sa.select(table.c.id).where(table.c[columns[0]].is_not(None)).order_by(table.c.id)).scalars()
    for row_id in ids.all():
        yield bind.execute(sa.select(table.c.id, *(table.c[c] for c in columns)).where(table.c.id == row_id)).one()


def _npz(blob: bytes) -> tuple[RainflowState, np.ndarray]:
    """A checkpoint as 0005 to 0009 stored it: ``np.savez`` of residue_values, offsets, closed."""
    with np.load(io.BytesIO(blob), allow_pickle=False) as data:
        return RainflowState(data["residue_values"], data["offsets"]), data["closed"].copy()


def _to_npz(state: RainflowState, closed: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.savez(buffer, residue_values=state.residue_values, offsets=state.offsets, closed=closed)
    return buffer.getvalue()


def upgrade() -> None:
    with op.batch_alter_table(STATES) as batch_op:
        batch_op.add_column(sa.Column("streaming_state", sa.LargeBinary(), nullable=True))
    states = sa.table(
        STATES, sa.column("id"), sa.column("rainflow_state"), sa.column("damage"), sa.column("streaming_state")
    )
    bind = op.get_bind()
    for row in _rows(states, "rainflow_state", "damage"):
        state = RainflowState.from_json(_json(row.rainflow_state))
        packed = pack_streaming_state(state, np.asarray(_json(row.damage), dtype=np.float64))
        bind.execute(sa.update(states).where(states.c.id == row.id).values(streaming_state=packed))
    with op.batch_alter_table(STATES) as batch_op:
        batch_op.alter_column("streaming_state", existing_type=sa.LargeBinary(), nullable=False)
        batch_op.drop_column("rainflow_state")
        batch_op.drop_column("damage")
    contributions = sa.table(CONTRIBUTIONS, sa.column("id"), sa.column("checkpoint"))
    for row in _rows(contributions, "checkpoint"):
        packed = pack_streaming_state(*_npz(row.checkpoint))
        bind.execute(sa.update(contributions).where(contributions.c.id == row.id).values(checkpoint=packed))


def downgrade() -> None:
    with op.batch_alter_table(STATES) as batch_op:
        batch_op.add_column(sa.Column("rainflow_state", sa.JSON(), nullable=True))
        batch_op.add_column(sa.Column("damage", sa.JSON(), nullable=True))
    states = sa.table(
        STATES,
        sa.column("id"),
        sa.column("streaming_state"),
        sa.column("rainflow_state", sa.JSON()),
        sa.column("damage", sa.JSON()),
    )
    bind = op.get_bind()
    for row in _rows(states, "streaming_state"):
        state, closed = unpack_streaming_state(row.streaming_state)
        bind.execute(
            sa.update(states)
            .where(states.c.id == row.id)
            .values(rainflow_state=state.to_json(), damage=closed.tolist())
        )
    with op.batch_alter_table(STATES) as batch_op:
        batch_op.alter_column("rainflow_state", existing_type=sa.JSON(), nullable=False)
        batch_op.alter_column("damage", existing_type=sa.JSON(), nullable=False)
        batch_op.drop_column("streaming_state")
    contributions = sa.table(CONTRIBUTIONS, sa.column("id"), sa.column("checkpoint"))
    for row in _rows(contributions, "checkpoint"):
        blob = _to_npz(*unpack_streaming_state(row.checkpoint))
        bind.execute(sa.update(contributions).where(contributions.c.id == row.id).values(checkpoint=blob))
