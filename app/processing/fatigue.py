"""Damage per component in flight-time order, exactly once, whatever order the flights arrive in.

Under one model version a component's fatigue is a pure function of the landings the log card
attributes to it (observed at the gear position it was fitted to, between its installation and
removal, half-open as :func:`app.fleet.service.installation_in_force`), taken in touchdown order
and streamed through :meth:`FatigueModel.flight`. :func:`sync_component` makes the stored rows
equal that function: it compares the attributed landings with the stored contributions, keeps
the common prefix, and replays the rest from the last checkpoint inside the prefix: a flight in
order replays one landing; a flight a few places late (two workers finishing out of order)
replays from its place, the most recent landings keeping checkpoints; a later one from the
periodic checkpoint before its place; a log-card correction from the first landing it moves.
It runs under the component's row lock, so two workers never race on a component, and
re-running it changes nothing: a retried, duplicated or reordered delivery leaves exactly the
in-order result.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from datetime import datetime, timedelta
from pathlib import Path
from typing import Any

import numpy as np
from sqlalchemy import delete, func, select, update
from sqlalchemy.orm import Session

from app.fatigue.tables import ComponentFatigueState, DamageContribution, FatigueResult
from app.fleet.log_card import Stint
from app.fleet.service import component_cycles, component_stints, lock_rows
from app.fleet.tables import Component, LogCardEntry
from app.flights.tables import Flight, FlightFile
from app.processing.engine import Versions, fatigue_model, read_loads
from app.processing.tables import FlightObservation, ObservedGearLoads, ObservedLanding
from models.fatigue import (
    damage_rate,
    landing_load_history,
    pack_streaming_state,
    remaining_flight_cycles,
    static_axle_load,
    unpack_streaming_state,
)

#: a contribution every this many landings keeps the streaming state, to replay a late landing from
CHECKPOINT_EVERY = 16
#: the component's most recent contributions keep it too (dropped once older), so a landing that arrives
#: a few places late replays only the landings after it
RECENT_CHECKPOINTS = 4

#: touchdowns of one aircraft closer than this are one physical landing recorded in two files (the same
#: recording sent again compressed or in another format): an aircraft cannot land twice within a minute
#: (a touch-and-go circuit takes several), while two copies of one recording agree to a sample period
SAME_LANDING_WINDOW = timedelta(seconds=60)


@dataclass(frozen=True)
class AttributedLanding:
    """A landing the log card gives to a component, with what its load history needs."""

    landing_id: int
    flight_id: int
    touchdown_at: datetime
    position: str
    log_card_entry_id: int
    loads_path: str
    gross_weight: float


@dataclass(frozen=True)
class SyncOutcome:
    """What :func:`sync_component` did: landings kept as they were, landings (re)computed, total."""

    component_id: int
    kept: int
    replayed: int
    flight_cycles: int
    fatigue_index: float | None


def lock_components(session: Session, component_ids: list[int]) -> None:
    """Row-lock the components (PostgreSQL) or take the write lock (SQLite), in id order (no deadlock)."""
    lock_rows(session, Component, component_ids)


def attributed_landings(
    session: Session, stints: Sequence[Stint[LogCardEntry]], versions: Versions
) -> list[AttributedLanding]:
    """A component's landings in touchdown order: per log-card stint (:func:`component_stints`), the observed
    landings of that aircraft in [installation, removal) with loads at its gear position (current observer
    version), a landing recorded in several files counted once (:data:`SAME_LANDING_WINDOW`), whatever their
    arrival order."""
    landings: list[AttributedLanding] = []
    for stint in stints:
        install = stint.install
        position = install.position
        stmt = (
            select(
                ObservedLanding.id,
                ObservedLanding.flight_id,
                ObservedLanding.touchdown_at,
                ObservedLanding.gross_weight,
                ObservedGearLoads.storage_path,
                FlightFile.sha256,
            )
            .join(FlightObservation, ObservedLanding.observation_id == FlightObservation.id)
            .join(ObservedGearLoads, ObservedGearLoads.landing_id == ObservedLanding.id)
            .join(Flight, Flight.id == ObservedLanding.flight_id)
            .join(FlightFile, FlightFile.id == Flight.flight_file_id)
            .where(
                FlightObservation.observer_version == versions.observer_version,
                FlightObservation.aircraft_sha256 == versions.aircraft_sha256,
                ObservedLanding.aircraft_id == install.aircraft_id,
                ObservedGearLoads.position == position,
                ObservedLanding.touchdown_at >= install.performed_at,
            )
        )
        if stint.removal is not None:
            stmt = stmt.where(ObservedLanding.touchdown_at < stint.removal.performed_at)
        rows = sorted(session.execute(stmt), key=lambda row: (row.touchdown_at, row.sha256, row.id))
        kept_at: datetime | None = None
        for row in rows:  # one landing per physical landing: the earliest touchdown, then the least file hash
            if kept_at is not None and row.touchdown_at - kept_at < SAME_LANDING_WINDOW:
                continue
            kept_at = row.touchdown_at
            landings.append(
                AttributedLanding(
                    row.id, row.flight_id, row.touchdown_at, position, install.id, row.storage_path, row.gross_weight
                )
            )
    return sorted(landings, key=lambda a: (a.touchdown_at, a.landing_id))


def sync_component(
    session: Session,
    component_id: int,
    versions: Versions,
    storage_dir: Path,
    scatter_factor: float,
    window: int,
    checkpoint_every: int = CHECKPOINT_EVERY,
    recent_checkpoints: int = RECENT_CHECKPOINTS,
) -> SyncOutcome:
    """Bring the component's damage rows under ``versions`` in line with its attributed landings (see module);
    every ``checkpoint_every``-th landing and the ``recent_checkpoints`` latest keep a checkpoint."""
    lock_components(session, [component_id])
    model_version = versions.model_version
    stints = component_stints(session, component_id)
    desired = attributed_landings(session, stints, versions)
    contribution = DamageContribution
    existing = session.execute(
        select(
            contribution.sequence,
            contribution.landing_id,
            contribution.log_card_entry_id,
            contribution.checkpoint.is_not(None).label("has_checkpoint"),
            contribution.d_lg,
            contribution.damage_increment,
        )
        .where(contribution.component_id == component_id, contribution.model_version == model_version)
        .order_by(contribution.sequence)
    ).all()
    state_row = session.scalars(
        select(ComponentFatigueState).where(
            ComponentFatigueState.component_id == component_id, ComponentFatigueState.model_version == model_version
        )
    ).one_or_none()
    common = 0
    for row, landing in zip(existing, desired):
        if (row.landing_id, row.log_card_entry_id) != (landing.landing_id, landing.log_card_entry_id):
            break
        common += 1
    if common == len(existing) == len(desired) and state_row is not None:
        result = session.get_one(FatigueResult, state_row.result_id)
        refresh_life_counters(session, state_row, result, stints)
        return SyncOutcome(component_id, common, 0, common, result.fatigue_index)

    model = fatigue_model()
    if state_row is not None and common == len(existing):  # landings appended: continue from the stored state
        start = common
        state, closed = unpack_streaming_state(state_row.streaming_state)
    else:  # from the last checkpoint before the first change
        start = next((i + 1 for i in range(common - 1, -1, -1) if existing[i].has_checkpoint), 0)
        state, closed = model.new_state(), np.zeros(model.shape)
        if start:
            blob = session.scalar(
                select(contribution.checkpoint).where(
                    contribution.component_id == component_id,
                    contribution.model_version == model_version,
                    contribution.sequence == start - 1,
                )
            )
            if blob is None:
                raise RuntimeError(f"checkpoint {start - 1} of component {component_id} vanished")
            state, closed = unpack_streaming_state(blob)
    if existing and existing[-1].sequence >= start:  # rows to replace (existing is in sequence order)
        session.execute(
            delete(contribution).where(
                contribution.component_id == component_id,
                contribution.model_version == model_version,
                contribution.sequence >= start,
            )
        )
    n = len(desired)
    recent_from = n - recent_checkpoints
    # checkpoints kept as recent that are no longer among the latest (periodic ones stay)
    session.execute(
        update(contribution)
        .where(
            contribution.component_id == component_id,
            contribution.model_version == model_version,
            contribution.sequence < min(start, recent_from),
            contribution.sequence >= len(existing) - recent_checkpoints,
            (contribution.sequence + 1) % checkpoint_every != 0,
        )
        .values(checkpoint=None)
    )
    increments = [row.damage_increment for row in existing[:start]]
    previous = existing[start - 1].d_lg if start else 0.0
    packed: bytes | None = None  # the state after the last landing replayed, when it keeps a checkpoint
    for sequence, landing in enumerate(desired[start:], start):
        loads = read_loads(storage_dir, landing.loads_path)
        history = landing_load_history(loads, static_axle_load(landing.position, landing.gross_weight))
        step = model.flight(state, history)
        state, closed = step.state, closed + step.damage
        keep = (sequence + 1) % checkpoint_every == 0 or sequence >= recent_from
        packed = pack_streaming_state(state, closed) if keep else None
        assessment = model.assess(closed, state, flight_cycles=sequence + 1, scatter_factor=scatter_factor)
        increments.append(assessment.gear_damage - previous)
        previous = assessment.gear_damage
        session.add(
            DamageContribution(
                component_id=component_id,
                model_version=model_version,
                sequence=sequence,
                landing_id=landing.landing_id,
                flight_id=landing.flight_id,
                log_card_entry_id=landing.log_card_entry_id,
                position=landing.position,
                touchdown_at=landing.touchdown_at,
                closed_damage_max=float(step.damage.max()),
                damage_increment=increments[-1],
                d_lg=assessment.gear_damage,
                fatigue_index=assessment.remaining.fatigue_index,
                checkpoint=packed,
            )
        )
    rate = damage_rate(np.maximum(increments, 0.0), window) if n else 1.0
    if n == start:  # nothing replayed (landings only went away)
        assessment = model.assess(closed, state, flight_cycles=n, scatter_factor=scatter_factor)
    # the last landing's assessment is the component's; only the damage rate is new
    remaining = remaining_flight_cycles(assessment.gear_damage, n, scatter_factor, rate)
    result = FatigueResult(
        component_id=component_id,
        model_version=model_version,
        flight_cycles=n,
        d_lg=assessment.gear_damage,
        fatigue_index=remaining.fatigue_index,
        scatter_factor=scatter_factor,
        damage_rate=rate,
        remaining_useful_life=remaining.remaining_useful_life,
        remaining_flight_cycles=remaining.remaining_flight_cycles,
        remaining_reason=remaining.reason,
        governing_hot_spot=assessment.governing_hot_spot if n else None,
        governing_plane_deg=assessment.governing_plane_deg if n else None,
        coverage=coverage(n),
        provenance=versions.as_json(),
    )
    session.add(result)
    session.flush()
    if state_row is None:
        state_row = ComponentFatigueState(component_id=component_id, model_version=model_version)
        session.add(state_row)
    state_row.streaming_state = packed if packed is not None else pack_streaming_state(state, closed)
    state_row.flights_counted = n
    state_row.last_touchdown_at = desired[-1].touchdown_at if desired else None
    state_row.result_id = result.id
    refresh_life_counters(session, state_row, result, stints)
    return SyncOutcome(component_id, start, n - start, n, result.fatigue_index)


def refresh_life_counters(
    session: Session, state_row: ComponentFatigueState, result: FatigueResult, stints: Sequence[Stint[LogCardEntry]]
) -> None:
    """Cycles since new (log card + landings counted after its latest reading), certified life
    remaining, and which of it and the fatigue remaining flight cycles governs; the cycles the log card
    counts since induction and, of those, the landings no counted file covers (read summaries).
    ``stints``: the component's (:func:`app.fleet.service.component_stints`). The component's damage rows must
    be flushed; the state row's new values are left to the session's next flush, so a sync that has just set
    its streaming state writes the row with one UPDATE."""
    with session.no_autoflush:  # reads the log card and the flushed damage rows only
        component = session.get_one(Component, state_row.component_id)
        card = component_cycles(session, component, stints)
        mine = (
            DamageContribution.component_id == component.id,
            DamageContribution.model_version == state_row.model_version,
        )
        if card.as_of is None:
            after_reading = up_to_reading = session.scalar(select(func.count()).where(*mine)) or 0
        else:
            after = func.count().filter(DamageContribution.touchdown_at > card.as_of)
            counted, after_reading = session.execute(select(func.count(), after).where(*mine)).one()
            up_to_reading = counted - after_reading
    state_row.log_card_cycles = card.cycles_since_new - component.cycles_since_new_at_induction
    state_row.landings_without_data = max(0, state_row.log_card_cycles - up_to_reading)
    csn = card.cycles_since_new + after_reading
    certified = component.life_limit_cycles - csn
    fatigue = result.remaining_flight_cycles
    state_row.cycles_since_new = csn
    state_row.certified_life_remaining = certified
    if fatigue is not None and fatigue < certified:
        state_row.remaining_cycles, state_row.governing_limit = fatigue, "fatigue"
    else:
        state_row.remaining_cycles, state_row.governing_limit = float(certified), "certified_life"


def coverage(landings: int) -> dict[str, Any]:
    """What the damage rests on: observed touchdowns; the airborne and ground phases are assumed."""
    return {
        "landings_observed": landings,
        "phases": {
            "touchdown": "observed (loads observer)",
            "airborne": "assumed: zero axle load",
            "ground": "assumed: static share of the landing gross weight",
        },
    }
