"""Per-component fatigue: streaming state, damage per landing (in flight-time order) and assessments.

A component's fatigue under one model version is a pure function of the landings the log card
attributes to it, taken in touchdown order: :mod:`app.processing.fatigue` keeps these rows equal
to that function. :class:`DamageContribution` is unique per (component, landing, model version),
so a landing (and so a file) is counted at most once per component and model.
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import JSON, CheckConstraint, ForeignKey, Index, LargeBinary, String, Text, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, UTCDateTime, utcnow


class ComponentFatigueState(Base):
    """Where a component's accumulation stands under one model version (one row per pair).

    ``streaming_state`` is the streaming rainflow residue and the closed-cycle Miner damage per hot
    spot and plane after the last counted landing (:func:`models.fatigue.pack_streaming_state`, as the
    checkpoints); ``result_id`` the current assessment. The life counters are refreshed at every sync (a
    log-card reading changes them without changing the damage): ``cycles_since_new`` (log card
    plus landings processed since its latest reading), ``certified_life_remaining`` (life limit
    minus CSN), ``remaining_cycles`` the lesser of it and the fatigue remaining flight cycles,
    ``governing_limit`` which one that is (``fatigue`` or ``certified_life``). What reads need
    besides, kept at every damage commit (:func:`app.fatigue.service.refresh_read_summaries`) so a
    read scans no damage rows: ``hard_landings`` (counted landings flagged hard), ``log_card_cycles``
    (cycles the log card counts since induction) and ``landings_without_data`` (of those, the ones no
    flight file covers).
    """

    __tablename__ = "component_fatigue_states"
    __table_args__ = (
        UniqueConstraint("component_id", "model_version"),
        CheckConstraint("flights_counted >= 0", name="flights_counted_non_negative"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    component_id: Mapped[int] = mapped_column(ForeignKey("components.id", ondelete="CASCADE"))
    model_version: Mapped[str] = mapped_column(String(128))
    streaming_state: Mapped[bytes] = mapped_column(LargeBinary)
    flights_counted: Mapped[int] = mapped_column(default=0)
    last_touchdown_at: Mapped[datetime | None] = mapped_column(UTCDateTime)
    result_id: Mapped[int | None] = mapped_column(ForeignKey("fatigue_results.id", ondelete="SET NULL"))
    cycles_since_new: Mapped[int] = mapped_column(default=0)
    certified_life_remaining: Mapped[int] = mapped_column(default=0)
    remaining_cycles: Mapped[float | None]
    governing_limit: Mapped[str | None] = mapped_column(String(16))
    hard_landings: Mapped[int] = mapped_column(default=0, server_default="0")
    log_card_cycles: Mapped[int] = mapped_column(default=0, server_default="0")
    landings_without_data: Mapped[int] = mapped_column(default=0, server_default="0")
    updated_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow, onupdate=utcnow)


class DamageContribution(Base):
    """One landing counted on one component: its place in the component's order and the result after it.

    ``damage_increment`` is the rise of D_LG (closed cycles + residue) this landing caused,
    ``d_lg``/``fatigue_index`` the assessment after it (the FI history). ``checkpoint`` (every
    few landings and on the latest few) holds the streaming state after this landing, in the state row's
    form, so a late landing is merged in by replaying from the checkpoint before it instead of from the
    first flight.
    """

    __tablename__ = "damage_contributions"
    __table_args__ = (
        UniqueConstraint("component_id", "landing_id", "model_version"),
        UniqueConstraint("component_id", "model_version", "sequence"),
        Index("ix_damage_contributions_flight", "flight_id"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    component_id: Mapped[int] = mapped_column(ForeignKey("components.id", ondelete="CASCADE"))
    model_version: Mapped[str] = mapped_column(String(128))
    sequence: Mapped[int]
    landing_id: Mapped[int] = mapped_column(ForeignKey("observed_landings.id", ondelete="CASCADE"))
    flight_id: Mapped[int] = mapped_column(ForeignKey("flights.id", ondelete="CASCADE"))
    log_card_entry_id: Mapped[int] = mapped_column(ForeignKey("log_card_entries.id"))
    position: Mapped[str] = mapped_column(String(8))
    touchdown_at: Mapped[datetime] = mapped_column(UTCDateTime)
    closed_damage_max: Mapped[float]
    damage_increment: Mapped[float]
    d_lg: Mapped[float]
    fatigue_index: Mapped[float]
    checkpoint: Mapped[bytes | None] = mapped_column(LargeBinary)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class FatigueResult(Base):
    """A fatigue assessment of a component (paper eqs. 5-8) with its provenance.

    ``d_lg`` is the gear damage D_LG (eq. 5), ``fatigue_index`` FI = SF * D_LG (eq. 6),
    ``damage_rate`` the predicted relative damage rate d; ``remaining_useful_life`` (eq. 7) and
    ``remaining_flight_cycles`` (eq. 8) are null when they cannot be given, with
    ``remaining_reason`` saying why. ``coverage`` states what the damage rests on.
    """

    __tablename__ = "fatigue_results"
    __table_args__ = (
        CheckConstraint("d_lg >= 0", name="d_lg_non_negative"),
        CheckConstraint("scatter_factor >= 1", name="scatter_factor_at_least_one"),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    component_id: Mapped[int] = mapped_column(ForeignKey("components.id", ondelete="CASCADE"), index=True)
    model_version: Mapped[str] = mapped_column(String(128))
    computed_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)
    flight_cycles: Mapped[int]
    d_lg: Mapped[float]
    fatigue_index: Mapped[float]
    scatter_factor: Mapped[float]
    damage_rate: Mapped[float]
    remaining_useful_life: Mapped[float | None]
    remaining_flight_cycles: Mapped[float | None]
    remaining_reason: Mapped[str | None] = mapped_column(Text)
    governing_hot_spot: Mapped[str | None] = mapped_column(String(64))
    governing_plane_deg: Mapped[float | None]
    coverage: Mapped[dict[str, Any]] = mapped_column(JSON)
    provenance: Mapped[dict[str, Any]] = mapped_column(JSON)


class ImputedDamageRate(Base):
    """The damage charged to each flight cycle without flight data of a part number, per operator and model
    version: the ``percentile`` of the observed per-landing damage over its latest ``landings`` counted
    (null before the first). Refreshed whenever damage of a component of that part number is committed.
    """

    __tablename__ = "imputed_damage_rates"
    __table_args__ = (UniqueConstraint("operator_id", "part_number", "model_version"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    operator_id: Mapped[int] = mapped_column(ForeignKey("operators.id", ondelete="CASCADE"))
    part_number: Mapped[str] = mapped_column(String(64))
    model_version: Mapped[str] = mapped_column(String(128))
    percentile: Mapped[float]
    landings: Mapped[int]
    damage_per_landing: Mapped[float | None]
    updated_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow, onupdate=utcnow)
