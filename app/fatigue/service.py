"""Reading fatigue results: per component, per gear position, the fleet summary and FI history.

Everything is read from rows the processing pipeline keeps current (one state row per component
and model version pointing at its latest assessment), so a request costs a few indexed queries
whatever the number of flights stored.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from sqlalchemy import Select, and_, case, func, select
from sqlalchemy.orm import Session, defer

from app.config import get_settings
from app.db import utcnow
from app.fatigue.schemas import ComponentFatigue, Fatigue, FatigueHistoryPoint, GearFatigue, Installation
from app.fatigue.tables import ComponentFatigueState, DamageContribution, FatigueResult
from app.fleet.service import get_aircraft, get_component, get_log_card
from app.fleet.tables import Aircraft, Component, GearPosition, LogCardEntry
from app.processing.engine import current_versions
from app.processing.tables import ObservedLanding
from app.tenancy import where_equal
from app.vocabulary import LogCardEvent

#: fleet-summary sort keys -> column
SortKey = Literal[
    "fatigue_index",
    "remaining_cycles",
    "remaining_flight_cycles",
    "certified_life_remaining",
    "flight_cycles",
    "registration",
]


#: the state row's streaming residue and damage arrays (large JSON) are never needed to answer a read
WITHOUT_STREAMING_STATE = (defer(ComponentFatigueState.rainflow_state), defer(ComponentFatigueState.damage))


def model_version() -> str:
    """The model version whose results the API shows."""
    return current_versions().model_version


def fatigue_of(state: ComponentFatigueState | None, result: FatigueResult | None) -> Fatigue:
    """The API view of a state row and its assessment (all null before the first landing)."""
    counted = result if state is not None and result is not None and result.flight_cycles > 0 else None
    return Fatigue(
        fatigue_index=counted.fatigue_index if counted is not None else None,
        d_lg=counted.d_lg if counted is not None else None,
        governing_hot_spot=counted.governing_hot_spot if counted is not None else None,
        governing_plane_deg=counted.governing_plane_deg if counted is not None else None,
        flight_cycles=result.flight_cycles if result is not None else 0,
        scatter_factor=result.scatter_factor if result is not None else None,
        damage_rate=counted.damage_rate if counted is not None else None,
        remaining_useful_life=counted.remaining_useful_life if counted is not None else None,
        remaining_flight_cycles=counted.remaining_flight_cycles if counted is not None else None,
        remaining_reason=result.remaining_reason if result is not None else "no landing processed yet",
        cycles_since_new=state.cycles_since_new if state is not None else None,
        certified_life_remaining=state.certified_life_remaining if state is not None else None,
        remaining_cycles=state.remaining_cycles if state is not None else None,
        governing_limit=state.governing_limit if state is not None else None,
        coverage=result.coverage if result is not None else None,
        provenance=result.provenance if result is not None else None,
        computed_at=result.computed_at if result is not None else None,
    )


def _state_and_result(session: Session, component_id: int) -> tuple[ComponentFatigueState | None, FatigueResult | None]:
    row = session.execute(
        select(ComponentFatigueState, FatigueResult)
        .outerjoin(FatigueResult, FatigueResult.id == ComponentFatigueState.result_id)
        .where(
            ComponentFatigueState.component_id == component_id, ComponentFatigueState.model_version == model_version()
        )
        .options(*WITHOUT_STREAMING_STATE)
    ).one_or_none()
    return (row[0], row[1]) if row is not None else (None, None)


def fitted_positions(operator_id: int) -> Select[Any]:
    """(gear_position_id, component_id) of the component fitted at each of the operator's positions now
    (the latest effective entry there is an installation; at a swap instant the incoming one)."""
    superseded = select(LogCardEntry.supersedes_id).where(LogCardEntry.supersedes_id.is_not(None))
    installs_first = case((LogCardEntry.event == LogCardEvent.INSTALL, 0), else_=1)
    ranked = (
        select(
            LogCardEntry.gear_position_id,
            LogCardEntry.component_id,
            LogCardEntry.event,
            func.row_number()
            .over(
                partition_by=LogCardEntry.gear_position_id,
                order_by=(LogCardEntry.performed_at.desc(), installs_first),
            )
            .label("rank"),
        )
        .where(
            LogCardEntry.aircraft_id.in_(select(Aircraft.id).where(Aircraft.operator_id == operator_id)),
            LogCardEntry.id.not_in(superseded),
            LogCardEntry.performed_at <= utcnow(),
        )
        .subquery()
    )
    return select(ranked.c.gear_position_id, ranked.c.component_id).where(
        ranked.c.rank == 1, ranked.c.event == LogCardEvent.INSTALL
    )


#: the most recent landings of the part number the imputed damage percentile is taken over
IMPUTATION_SAMPLE = 5000


def imputed_coverage(session: Session, component: Component, fatigue: Fatigue) -> dict[str, Any] | None:
    """Coverage with the landings the log card counts but no flight file covers, charged a conservative
    damage each (the configured percentile of the part number's observed per-landing damage over its
    latest :data:`IMPUTATION_SAMPLE` landings)."""
    if fatigue.coverage is None:
        return None
    card = get_log_card(session, component.operator_id, component.id)
    before_monitoring = component.cycles_since_new_at_induction
    log_card_cycles = card.cycles_since_new - before_monitoring
    counted = select(func.count()).where(
        DamageContribution.component_id == component.id, DamageContribution.model_version == model_version()
    )
    if card.cycles_as_of is not None:
        counted = counted.where(DamageContribution.touchdown_at <= card.cycles_as_of)
    missing = max(0, log_card_cycles - (session.scalar(counted) or 0))
    unobserved = missing + before_monitoring  # every cycle of the component's life without flight data
    increments = (
        []
        if unobserved == 0
        else session.scalars(
            select(DamageContribution.damage_increment)
            .join(Component, Component.id == DamageContribution.component_id)
            .where(
                Component.operator_id == component.operator_id,
                Component.part_number == component.part_number,
                DamageContribution.model_version == model_version(),
            )
            .order_by(DamageContribution.id.desc())
            .limit(IMPUTATION_SAMPLE)
        ).all()
    )
    percentile = get_settings().imputed_damage_percentile
    per_landing = float(np.percentile(np.maximum(increments, 0.0), percentile)) if increments else None
    imputed = unobserved * per_landing if per_landing is not None else None
    whole_life = None if imputed is None or fatigue.d_lg is None else fatigue.d_lg + imputed
    return {
        **fatigue.coverage,
        "log_card_cycles": log_card_cycles,
        "landings_without_data": missing,
        "cycles_before_monitoring": before_monitoring,
        "imputed_damage_per_landing": per_landing,
        "imputed_damage": imputed,
        "imputation": f"P{percentile:g} of {len(increments)} observed landings of P/N {component.part_number}"
        if unobserved
        else None,
        "fatigue_index_with_imputed": None
        if whole_life is None or fatigue.scatter_factor is None
        else fatigue.scatter_factor * whole_life,
        "remaining_flight_cycles_with_imputed": _remaining_flight_cycles(
            whole_life, fatigue, fatigue.flight_cycles + unobserved
        ),
    }


def _remaining_flight_cycles(damage: float | None, fatigue: Fatigue, flight_cycles: int) -> float | None:
    """Eq. 8, ``(1 - SF D) / (SF d) * n_FC / D``, for a damage ``D`` over ``flight_cycles``; 0 once FI >= 1."""
    if damage is None or not damage > 0 or fatigue.scatter_factor is None or not fatigue.damage_rate:
        return None
    sf, rate = fatigue.scatter_factor, fatigue.damage_rate
    return max(0.0, (1.0 - sf * damage) / (sf * rate) * flight_cycles / damage)


def with_imputation(session: Session, component: Component, fatigue: Fatigue) -> Fatigue:
    """``fatigue`` with :func:`imputed_coverage`."""
    return fatigue.model_copy(update={"coverage": imputed_coverage(session, component, fatigue)})


def component_fatigue(session: Session, operator_id: int, component_id: int) -> ComponentFatigue:
    """One of the operator's components with its fatigue (404 otherwise)."""
    component = get_component(session, operator_id, component_id)
    fitted = fitted_positions(operator_id).subquery()
    where = session.execute(
        select(Aircraft.id, Aircraft.registration, GearPosition.position)
        .join(GearPosition, GearPosition.aircraft_id == Aircraft.id)
        .join(fitted, fitted.c.gear_position_id == GearPosition.id)
        .where(fitted.c.component_id == component.id)
    ).one_or_none()
    state, result = _state_and_result(session, component.id)
    return ComponentFatigue(
        component_id=component.id,
        part_number=component.part_number,
        serial_number=component.serial_number,
        life_limit_cycles=component.life_limit_cycles,
        installed=None
        if where is None
        else Installation(aircraft_id=where[0], registration=where[1], position=where[2]),
        fatigue=with_imputation(session, component, fatigue_of(state, result)),
    )


def gear_query(
    operator_id: int,
    *,
    aircraft_id: int | None = None,
    registration: str | None = None,
    aircraft_type: str | None = None,
    position: str | None = None,
    governing_limit: str | None = None,
    min_fatigue_index: float | None = None,
    sort: SortKey = "fatigue_index",
    descending: bool = True,
) -> Select[Any]:
    """Every gear position of the operator's aircraft with the component fitted now, its state and result."""
    fitted = fitted_positions(operator_id).subquery()
    hard_landings = (
        select(func.count())
        .select_from(DamageContribution)
        .join(ObservedLanding, ObservedLanding.id == DamageContribution.landing_id)
        .where(
            DamageContribution.component_id == Component.id,
            DamageContribution.model_version == model_version(),
            ObservedLanding.hard_landing.is_(True),
        )
        .correlate(Component)
        .scalar_subquery()
    )
    stmt = (
        select(GearPosition, Aircraft, Component, ComponentFatigueState, FatigueResult, hard_landings)
        .join(Aircraft, GearPosition.aircraft_id == Aircraft.id)
        .outerjoin(fitted, fitted.c.gear_position_id == GearPosition.id)
        .outerjoin(Component, Component.id == fitted.c.component_id)
        .outerjoin(
            ComponentFatigueState,
            and_(
                ComponentFatigueState.component_id == Component.id,
                ComponentFatigueState.model_version == model_version(),
            ),
        )
        .outerjoin(FatigueResult, FatigueResult.id == ComponentFatigueState.result_id)
        .where(Aircraft.operator_id == operator_id)
        .options(*WITHOUT_STREAMING_STATE)
    )
    stmt = where_equal(
        stmt,
        (Aircraft.id, aircraft_id),
        (Aircraft.registration, registration),
        (Aircraft.aircraft_type, aircraft_type),
        (GearPosition.position, position),
        (ComponentFatigueState.governing_limit, governing_limit),
    )
    if min_fatigue_index is not None:
        stmt = stmt.where(FatigueResult.fatigue_index >= min_fatigue_index)
    column = {
        "fatigue_index": FatigueResult.fatigue_index,
        "remaining_cycles": ComponentFatigueState.remaining_cycles,
        "remaining_flight_cycles": FatigueResult.remaining_flight_cycles,
        "certified_life_remaining": ComponentFatigueState.certified_life_remaining,
        "flight_cycles": FatigueResult.flight_cycles,
        "registration": Aircraft.registration,
    }[sort]
    ordered = column.desc() if descending else column.asc()
    return stmt.order_by(ordered.nulls_last(), Aircraft.id, GearPosition.id)


def gear_of(row: Any) -> GearFatigue:
    """The API view of a :func:`gear_query` row."""
    position, aircraft, component, state, result, hard_landings = row
    return GearFatigue(
        aircraft_id=aircraft.id,
        registration=aircraft.registration,
        aircraft_type=aircraft.aircraft_type,
        position=position.position,
        component_id=component.id if component is not None else None,
        part_number=component.part_number if component is not None else None,
        serial_number=component.serial_number if component is not None else None,
        life_limit_cycles=component.life_limit_cycles if component is not None else None,
        fatigue=fatigue_of(state, result) if component is not None else None,
        hard_landings=hard_landings or 0,
    )


def gear_fatigue(session: Session, operator_id: int, aircraft_id: int, position: str) -> GearFatigue:
    """One gear position of one of the operator's aircraft (404 for an unknown aircraft)."""
    get_aircraft(session, operator_id, aircraft_id)
    row = session.execute(gear_query(operator_id, aircraft_id=aircraft_id, position=position)).one()
    gear = gear_of(row)
    if gear.fatigue is None:
        return gear
    return gear.model_copy(update={"fatigue": with_imputation(session, row[2], gear.fatigue)})


def history_query(session: Session, operator_id: int, component_id: int) -> Select[DamageContribution, int, bool]:
    """The assessment after each counted landing of a component, in flight-cycle order."""
    component = get_component(session, operator_id, component_id)
    contribution = DamageContribution
    return (
        select(contribution, ObservedLanding.aircraft_id, ObservedLanding.hard_landing)
        .join(ObservedLanding, ObservedLanding.id == contribution.landing_id)
        .where(contribution.component_id == component.id, contribution.model_version == model_version())
        .options(defer(contribution.checkpoint))
        .order_by(contribution.sequence)
    )


def history_point(row: Any) -> FatigueHistoryPoint:
    contribution, aircraft_id, hard_landing = row
    return FatigueHistoryPoint(
        flight_cycles=contribution.sequence + 1,
        touchdown_at=contribution.touchdown_at,
        flight_id=contribution.flight_id,
        aircraft_id=aircraft_id,
        position=contribution.position,
        fatigue_index=contribution.fatigue_index,
        d_lg=contribution.d_lg,
        damage_increment=contribution.damage_increment,
        hard_landing=hard_landing,
    )
