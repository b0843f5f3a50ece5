"""Reading fatigue results: per component, per gear position, the fleet summary and FI history.

Everything is read from rows the processing pipeline keeps current (one state row per component
and model version pointing at its latest assessment, with the summaries of
:func:`refresh_read_summaries`; one imputed damage rate per part number), so a request costs a few
indexed queries whatever the number of flights stored; only the FI history pages through damage rows.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, Literal

import numpy as np
from sqlalchemy import ColumnElement, Select, and_, case, false, func, or_, select, true
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.orm import Session, defer

from app.config import get_settings
from app.db import utcnow
from app.fatigue.schemas import ComponentFatigue, Fatigue, FatigueHistoryPoint, GearFatigue, Installation
from app.fatigue.tables import ComponentFatigueState, DamageContribution, FatigueResult, ImputedDamageRate
from app.fleet.service import get_component
from app.fleet.tables import Aircraft, Component, GearPosition, LogCardEntry
from app.processing.engine import current_versions
from app.processing.tables import ObservedLanding
from app.tenancy import not_found, where_equal
from app.uncertainty.service import current_band_version, fatigue_band
from app.uncertainty.tables import ComponentBand
from app.vocabulary import LogCardEvent

#: fleet-summary sort keys
SortKey = Literal[
    "fatigue_index",
    "fatigue_index_with_imputed",
    "remaining_cycles",
    "remaining_flight_cycles",
    "remaining_flight_cycles_with_imputed",
    "certified_life_remaining",
    "flight_cycles",
    "registration",
]
#: a gear's status, as the dashboard shows it: ``exceeded`` (FI >= 1, or no certified life or remaining
#: cycles left; no certified life left also before any landing), ``coming_due`` (FI or remaining cycles past a
#: threshold), ``ok``, ``no_data`` (no landing, certified life left)
GearStatus = Literal["ok", "coming_due", "exceeded", "no_data"]


#: the state row's streaming state (residues and damage, ~180 kB) is never needed to answer a read
WITHOUT_STREAMING_STATE = (defer(ComponentFatigueState.streaming_state),)


def model_version() -> str:
    """The model version whose results the API shows."""
    return current_versions().model_version


def fatigue_of(
    state: ComponentFatigueState | None,
    result: FatigueResult | None,
    coverage: dict[str, Any] | None,
    band: ComponentBand | None,
) -> Fatigue:
    """The API view of a state row, its assessment and coverage (all null before the first landing)."""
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
        coverage=coverage,
        provenance=result.provenance if result is not None else None,
        computed_at=result.computed_at if result is not None else None,
        band=fatigue_band(result, band) if state is not None else None,
    )


def fitted_positions(operator_id: int, positions: Select[int] | None = None) -> Select[int, int]:
    """(gear_position_id, component_id) of the component fitted at each of the operator's positions now
    (the latest effective entry there is an installation; at a swap instant the incoming one), or at the
    ``positions`` (a select of gear position ids) only."""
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
            LogCardEntry.gear_position_id.in_(positions) if positions is not None else true(),
        )
        .subquery()
    )
    return select(ranked.c.gear_position_id, ranked.c.component_id).where(
        ranked.c.rank == 1, ranked.c.event == LogCardEvent.INSTALL
    )


#: the most recent landings of the part number the imputed damage percentile is taken over
IMPUTATION_SAMPLE = 5000


def refresh_read_summaries(session: Session, component_ids: Iterable[int], model_version: str) -> None:
    """At damage commit (:func:`app.processing.service.sync`, after the components are synced and locked):
    the components' hard-landing counts and the imputed damage rate of their part numbers, so reads scan no
    damage rows (log-card cycles and landings without flight data are kept with the life counters,
    :func:`app.processing.fatigue.refresh_life_counters`).

    The rates are refreshed in (operator, part number) order, each under its row lock, after every component
    lock: concurrent commits of one part number serialise here and the last one sees all their landings.
    """
    ids = sorted(set(component_ids))
    states = session.scalars(
        select(ComponentFatigueState)
        .where(ComponentFatigueState.component_id.in_(ids), ComponentFatigueState.model_version == model_version)
        .options(*WITHOUT_STREAMING_STATE)
    ).all()
    for state in states:
        state.hard_landings = (
            session.scalar(
                select(func.count(DamageContribution.id))
                .where(
                    DamageContribution.component_id == state.component_id,
                    DamageContribution.model_version == model_version,
                )
                .join(ObservedLanding, ObservedLanding.id == DamageContribution.landing_id)
                .where(ObservedLanding.hard_landing.is_(True))
            )
            or 0
        )
    parts = session.execute(
        select(Component.operator_id, Component.part_number).where(Component.id.in_(ids)).distinct()
    ).all()
    for operator_id, part_number in sorted(parts):
        _refresh_imputed_damage_rate(session, operator_id, part_number, model_version)
    session.flush()


def _refresh_imputed_damage_rate(session: Session, operator_id: int, part_number: str, model_version: str) -> None:
    """The configured percentile of the part number's observed per-landing damage over its latest
    :data:`IMPUTATION_SAMPLE` landings, stored under the rate row's lock."""
    key = (
        ImputedDamageRate.operator_id == operator_id,
        ImputedDamageRate.part_number == part_number,
        ImputedDamageRate.model_version == model_version,
    )
    dialect_insert = postgresql.insert if session.get_bind().dialect.name == "postgresql" else sqlite.insert
    session.execute(
        dialect_insert(ImputedDamageRate)
        .values(
            operator_id=operator_id,
            part_number=part_number,
            model_version=model_version,
            percentile=0.0,
            landings=0,
            updated_at=utcnow(),
        )
        .on_conflict_do_nothing(index_elements=["operator_id", "part_number", "model_version"])
    )
    rate = session.scalars(select(ImputedDamageRate).where(*key).with_for_update()).one()
    increments = session.scalars(
        select(DamageContribution.damage_increment)
        .join(Component, Component.id == DamageContribution.component_id)
        .where(
            Component.operator_id == operator_id,
            Component.part_number == part_number,
            DamageContribution.model_version == model_version,
        )
        .order_by(DamageContribution.id.desc())
        .limit(IMPUTATION_SAMPLE)
    ).all()
    rate.percentile = get_settings().imputed_damage_percentile
    rate.landings = len(increments)
    rate.damage_per_landing = float(np.percentile(np.maximum(increments, 0.0), rate.percentile)) if increments else None


def _positive(value: ColumnElement[Any]) -> ColumnElement[Any]:
    """``max(0, value)`` in SQL (null stays null)."""
    return case((value < 0, 0), else_=value)


#: cycles of the component's life without flight data: the log card's landings no file covers and every
#: cycle before monitoring began
UNOBSERVED = ComponentFatigueState.landings_without_data + Component.cycles_since_new_at_induction
#: the damage imputed to them (0 when there are none; null when the part number has no observed landing yet)
IMPUTED_DAMAGE = case((UNOBSERVED == 0, 0.0), else_=UNOBSERVED * ImputedDamageRate.damage_per_landing)
#: D over the whole life: observed plus imputed (null before the first landing counted)
WHOLE_LIFE_DAMAGE = case((FatigueResult.flight_cycles > 0, FatigueResult.d_lg + IMPUTED_DAMAGE), else_=None)
FATIGUE_INDEX_WITH_IMPUTED = (FatigueResult.scatter_factor * WHOLE_LIFE_DAMAGE).label("fatigue_index_with_imputed")
#: eq. 8, ``(1 - SF D) / (SF d) * n_FC / D``, over the whole life's damage and flight cycles; 0 once FI >= 1.
#: SQL, so the fleet can be sorted by it.
REMAINING_FLIGHT_CYCLES_WITH_IMPUTED = case(
    (
        and_(WHOLE_LIFE_DAMAGE > 0, FatigueResult.damage_rate != 0),
        _positive(
            (1.0 - FatigueResult.scatter_factor * WHOLE_LIFE_DAMAGE)
            / (FatigueResult.scatter_factor * FatigueResult.damage_rate)
            * (FatigueResult.flight_cycles + UNOBSERVED)
            / WHOLE_LIFE_DAMAGE
        ),
    ),
    else_=None,
).label("remaining_flight_cycles_with_imputed")


def imputed_coverage(
    coverage: dict[str, Any] | None,
    component: Component,
    state: ComponentFatigueState,
    rate: ImputedDamageRate | None,
    with_imputed: tuple[float | None, float | None],
) -> dict[str, Any] | None:
    """Coverage with the cycles the log card counts but no flight file covers (and those before monitoring),
    charged a conservative damage each (the part number's rate); ``with_imputed`` is the row's
    (:data:`FATIGUE_INDEX_WITH_IMPUTED`, :data:`REMAINING_FLIGHT_CYCLES_WITH_IMPUTED`)."""
    if coverage is None:
        return None
    unobserved = state.landings_without_data + component.cycles_since_new_at_induction
    per_landing = rate.damage_per_landing if rate is not None else None
    imputed = 0.0 if unobserved == 0 else None if per_landing is None else unobserved * per_landing
    return {
        **coverage,
        "log_card_cycles": state.log_card_cycles,
        "landings_without_data": state.landings_without_data,
        "cycles_before_monitoring": component.cycles_since_new_at_induction,
        "imputed_damage_per_landing": per_landing,
        "imputed_damage": imputed,
        "imputation": f"P{rate.percentile:g} of {rate.landings} observed landings of P/N {component.part_number}"
        if unobserved and rate is not None
        else None,
        "fatigue_index_with_imputed": with_imputed[0],
        "remaining_flight_cycles_with_imputed": with_imputed[1],
    }


def with_fatigue(stmt: Select[*tuple[Any, ...]]) -> Select[*tuple[Any, ...]]:
    """``stmt`` (joining :class:`Component`) outer-joined to the component's state, assessment and part-number
    rate under the model version in force, the imputed figures and the band under the bands in force: the
    columns :func:`fatigue_of_row` reads."""
    version = model_version()
    band_version = current_band_version()
    return (
        stmt.add_columns(
            ComponentFatigueState,
            FatigueResult,
            ImputedDamageRate,
            FATIGUE_INDEX_WITH_IMPUTED,
            REMAINING_FLIGHT_CYCLES_WITH_IMPUTED,
            ComponentBand,
        )
        .outerjoin(
            ComponentFatigueState,
            and_(ComponentFatigueState.component_id == Component.id, ComponentFatigueState.model_version == version),
        )
        .outerjoin(FatigueResult, FatigueResult.id == ComponentFatigueState.result_id)
        .outerjoin(
            ImputedDamageRate,
            and_(
                ImputedDamageRate.operator_id == Component.operator_id,
                ImputedDamageRate.part_number == Component.part_number,
                ImputedDamageRate.model_version == version,
            ),
        )
        .outerjoin(
            ComponentBand,
            and_(
                ComponentBand.component_id == Component.id,
                ComponentBand.model_version == version,
                ComponentBand.band_version == band_version if band_version is not None else false(),
            ),
        )
        .options(*WITHOUT_STREAMING_STATE, defer(ComponentBand.damage_ratios))
    )


def fatigue_of_row(component: Component, row: Any) -> Fatigue:
    """The fatigue of ``component`` from the last six columns of a :func:`with_fatigue` row."""
    state, result, rate, *with_imputed, band = row[-6:]
    coverage = (
        None
        if state is None or result is None
        else imputed_coverage(result.coverage, component, state, rate, tuple(with_imputed))
    )
    return fatigue_of(state, result, coverage, band)


def component_fatigue(session: Session, operator_id: int, component_id: int) -> ComponentFatigue:
    """One of the operator's components with its fatigue (404 otherwise)."""
    row = session.execute(
        with_fatigue(select(Component).where(Component.id == component_id, Component.operator_id == operator_id))
    ).one_or_none()
    if row is None:
        raise not_found("component", component_id)
    component = row[0]
    ever_fitted = select(LogCardEntry.gear_position_id).where(LogCardEntry.component_id == component.id)
    fitted = fitted_positions(operator_id, ever_fitted).subquery()
    where = session.execute(
        select(Aircraft.id, Aircraft.registration, GearPosition.position)
        .join(GearPosition, GearPosition.aircraft_id == Aircraft.id)
        .join(fitted, fitted.c.gear_position_id == GearPosition.id)
        .where(fitted.c.component_id == component.id)
    ).one_or_none()
    return ComponentFatigue(
        component_id=component.id,
        part_number=component.part_number,
        serial_number=component.serial_number,
        life_limit_cycles=component.life_limit_cycles,
        installed=None
        if where is None
        else Installation(aircraft_id=where[0], registration=where[1], position=where[2]),
        fatigue=fatigue_of_row(component, row),
    )


def status_condition(
    status: GearStatus, coming_due_fatigue_index: float, coming_due_cycles: float
) -> ColumnElement[bool]:
    """SQL: a :func:`gear_query` row has ``status`` (the dashboard's rule, see :data:`GearStatus`)."""
    fatigue_index = FatigueResult.fatigue_index
    remaining = func.coalesce(ComponentFatigueState.remaining_cycles, FatigueResult.remaining_flight_cycles)
    counted = and_(Component.id.is_not(None), FatigueResult.flight_cycles > 0)
    # certified life needs no flight data: spent, the gear is exceeded whether a landing is counted or not
    life_spent = and_(Component.id.is_not(None), ComponentFatigueState.certified_life_remaining <= 0)
    exceeded = or_(life_spent, and_(counted, or_(fatigue_index >= 1, and_(remaining.is_not(None), remaining == 0))))
    due = or_(fatigue_index >= coming_due_fatigue_index, and_(remaining.is_not(None), remaining <= coming_due_cycles))
    return {
        "no_data": ~func.coalesce(or_(counted, life_spent), False),
        "exceeded": exceeded,
        "coming_due": and_(counted, ~exceeded, due),
        "ok": and_(counted, ~exceeded, ~due),
    }[status]


def gear_query(
    operator_id: int,
    *,
    aircraft_id: int | None = None,
    registration: str | None = None,
    aircraft_type: str | None = None,
    position: str | None = None,
    governing_limit: str | None = None,
    min_fatigue_index: float | None = None,
    status: ColumnElement[bool] | None = None,
    sort: SortKey = "fatigue_index",
    descending: bool = True,
) -> Select[*tuple[Any, ...]]:
    """Every gear position of the operator's aircraft with the component fitted now and its fatigue
    (:func:`with_fatigue`), filtered (``status``: a :func:`status_condition`) and sorted, nulls last."""
    aircraft = select(Aircraft.id).where(Aircraft.operator_id == operator_id)
    positions = select(GearPosition.id).where(
        GearPosition.aircraft_id.in_(where_equal(aircraft, (Aircraft.id, aircraft_id)))
    )
    fitted = fitted_positions(operator_id, positions if aircraft_id is not None else None).subquery()
    stmt = with_fatigue(
        select(GearPosition, Aircraft, Component)
        .join(Aircraft, GearPosition.aircraft_id == Aircraft.id)
        .outerjoin(fitted, fitted.c.gear_position_id == GearPosition.id)
        .outerjoin(Component, Component.id == fitted.c.component_id)
        .where(Aircraft.operator_id == operator_id)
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
    if status is not None:
        stmt = stmt.where(status)
    column = {
        "fatigue_index": FatigueResult.fatigue_index,
        "fatigue_index_with_imputed": FATIGUE_INDEX_WITH_IMPUTED,
        "remaining_cycles": ComponentFatigueState.remaining_cycles,
        "remaining_flight_cycles": FatigueResult.remaining_flight_cycles,
        "remaining_flight_cycles_with_imputed": REMAINING_FLIGHT_CYCLES_WITH_IMPUTED,
        "certified_life_remaining": ComponentFatigueState.certified_life_remaining,
        "flight_cycles": FatigueResult.flight_cycles,
        "registration": Aircraft.registration,
    }[sort]
    ordered = column.desc() if descending else column.asc()
    return stmt.order_by(ordered.nulls_last(), Aircraft.id, GearPosition.id)


def gear_of(row: Any) -> GearFatigue:
    """The API view of a :func:`gear_query` row."""
    position, aircraft, component, state = row[:4]
    return GearFatigue(
        aircraft_id=aircraft.id,
        registration=aircraft.registration,
        aircraft_type=aircraft.aircraft_type,
        position=position.position,
        component_id=component.id if component is not None else None,
        part_number=component.part_number if component is not None else None,
        serial_number=component.serial_number if component is not None else None,
        life_limit_cycles=component.life_limit_cycles if component is not None else None,
        fatigue=fatigue_of_row(component, row) if component is not None else None,
        hard_landings=state.hard_landings if state is not None else 0,
    )


def gear_fatigue(session: Session, operator_id: int, aircraft_id: int, position: str) -> GearFatigue:
    """One gear position of one of the operator's aircraft (404 for an unknown aircraft)."""
    row = session.execute(gear_query(operator_id, aircraft_id=aircraft_id, position=position)).one_or_none()
    if row is None:
        raise not_found("aircraft", aircraft_id)
    return gear_of(row)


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
