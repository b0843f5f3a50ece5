"""Existing fatigue states get their read summaries (0007) without waiting for their next sync.

``hard_landings`` is counted here in SQL (counted landings flagged hard, per state and model version). The
log-card figures and the imputed damage rates need the app's log-card logic, so every operator with fatigue
states gets one queued ``recompute_fatigue`` job for all its components (``dispatched_at`` null: a worker's
re-dispatch sweep sends it), unless an operator-wide one is queued already. Downgrade leaves both in place.

Revision ID: 0009
Revises: 0008
Create Date: 2026-12-15 18:00:00
"""

from __future__ import annotations

from collections.abc import Sequence
from datetime import UTC, datetime

import sqlalchemy as sa
from alembic import op

revision: str = "0009"
down_revision: str | None = "0008"
branch_labels: str | Sequence[str] | None = None
depends_on: str | Sequence[str] | None = None


def upgrade() -> None:
    op.execute(
        "UPDATE component_fatigue_states SET hard_landings = ("
        "SELECT count(*) FROM damage_contributions AS d "
        "JOIN observed_landings AS l ON l.id = d.landing_id "
        "WHERE d.component_id = component_fatigue_states.component_id "
        "AND d.model_version = component_fatigue_states.model_version AND l.hard_landing)"
    )
    # naive UTC on SQLite, as the app's UTCDateTime stores it; aware elsewhere
    now = datetime.now(UTC)
    created_at = now.replace(tzinfo=None) if op.get_bind().dialect.name == "sqlite" else now
    op.get_bind().execute(
        sa.text(
            "INSERT INTO processing_jobs (kind, status, attempts, operator_id, created_at) "
            "SELECT DISTINCT 'recompute_fatigue', 'queued', 0, c.operator_id, :created_at "
            "FROM components AS c JOIN component_fatigue_states AS s ON s.component_id = c.id "
            "WHERE NOT EXISTS (SELECT 1 FROM processing_jobs AS j WHERE j.kind = 'recompute_fatigue' "
            "AND j.status = 'queued' AND j.operator_id = c.operator_id AND j.component_id IS NULL)"
        ).bindparams(sa.bindparam("created_at", created_at, type_=sa.DateTime(timezone=True)))
    )


def downgrade() -> None:
    """Nothing to undo: the counts are 0007's columns, a queued recompute is harmless."""
