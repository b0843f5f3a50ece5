"""Reading fatigue results: per component, per gear position, the fleet summary and FI history.

Everything is read from rows the processing pipeline keeps current (one state row per component
and model version pointing at its latest assessment, with the summaries of
:func:`refresh_read_summaries`; one imputed damage rate per part number), so a request costs a few
indexed queries whatever the number of flights stored; only the FI history pages through damage rows.
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import lru_cache
from typing import Any, Literal

import numpy as np
from sqlalchemy import ColumnElement, Float, RowMapping, Select, String, and_, bindparam, case, func, or_, select, true
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.orm import Session, defer
from starlette.requests import Request
from starlette.responses import Response

from app.config import get_settings
from app.db import utcnow
from app.fatigue.tables import ComponentFatigueState, DamageContribution, FatigueResult, ImputedDamageRate
from app.fleet.service import OWNED_COMPONENT
from app.fleet.tables import Aircraft, Component, GearPosition, LogCardEntry
from app.pagination import PagedQuery, PageParams, page_response
from app.processing.engine import current_versions
from app.processing.tables import ObservedLanding
from app.tenancy import not_found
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


def fatigue_parameters(operator_id: int) -> dict[str, Any]:
    """The bind parameters every read statement of this module takes: the caller's operator, the model version and
    bands in force (``band_version`` null: bands off, no band row matches) and the time the log card is read at."""
    return {
        "operator_id": operator_id,
        "model_version": model_version(),
        "band_version": current_band_version(),
        "now": utcnow(),
    }


def fitted_positions(positions: Select[int] | None = None) -> Select[int, int]:
    """(gear_position_id, component_id) of the component fitted at each of the operator's (``:operator_id``)
    positions at ``:now`` (the latest effective entry there is an installation; at a swap instant the incoming
    one), or at the ``positions`` (a select of gear position ids) only."""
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
            LogCardEntry.aircraft_id.in_(select(Aircraft.id).where(Aircraft.operator_id == bindparam("operator_id"))),
            LogCardEntry.id.not_in(superseded),
            LogCardEntry.performed_at <= bindparam("now"),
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


#: a component's identity and fatigue figures as :func:`with_fatigue` adds them (labelled columns, no ORM objects:
#: the fleet page reads 50 rows of six tables; ``*_id`` null: no such row)
FATIGUE_COLUMNS = (
    Component.part_number,
    Component.serial_number,
    Component.life_limit_cycles,
    Component.cycles_since_new_at_induction,
    ComponentFatigueState.id.label("state_id"),
    ComponentFatigueState.cycles_since_new,
    ComponentFatigueState.certified_life_remaining,
    ComponentFatigueState.remaining_cycles,
    ComponentFatigueState.governing_limit,
    ComponentFatigueState.hard_landings,
    ComponentFatigueState.log_card_cycles,
    ComponentFatigueState.landings_without_data,
    FatigueResult.id.label("result_id"),
    FatigueResult.flight_cycles,
    FatigueResult.d_lg,
    FatigueResult.fatigue_index,
    FatigueResult.scatter_factor,
    FatigueResult.damage_rate,
    FatigueResult.remaining_useful_life,
    FatigueResult.remaining_flight_cycles,
    FatigueResult.remaining_reason,
    FatigueResult.governing_hot_spot,
    FatigueResult.governing_plane_deg,
    FatigueResult.coverage,
    FatigueResult.provenance,
    FatigueResult.computed_at,
    ImputedDamageRate.id.label("rate_id"),
    ImputedDamageRate.percentile.label("rate_percentile"),
    ImputedDamageRate.landings.label("rate_landings"),
    ImputedDamageRate.damage_per_landing,
    FATIGUE_INDEX_WITH_IMPUTED,
    REMAINING_FLIGHT_CYCLES_WITH_IMPUTED,
    ComponentBand.id.label("band_id"),
    ComponentBand.samples.label("band_samples"),
    ComponentBand.landings_covered.label("band_landings_covered"),
    ComponentBand.landings_counted.label("band_landings_counted"),
    ComponentBand.ratio_p5.label("band_ratio_p5"),
    ComponentBand.ratio_p50.label("band_ratio_p50"),
    ComponentBand.ratio_p95.label("band_ratio_p95"),
    ComponentBand.nominal_coverage.label("band_nominal_coverage"),
    ComponentBand.model_version.label("band_model_version"),
    ComponentBand.band_version.label("band_band_version"),
)


def with_fatigue(stmt: Select[*tuple[Any, ...]]) -> Select[*tuple[Any, ...]]:
    """``stmt`` (joining :class:`Component`) outer-joined to the component's state, assessment and part-number
    rate under the model version in force (``:model_version``), the imputed figures and the band under the bands in
    force (``:band_version``): the columns :data:`FATIGUE_COLUMNS` that :func:`fatigue_of` reads."""
    version = bindparam("model_version", type_=String())
    return (
        stmt.add_columns(*FATIGUE_COLUMNS)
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
                ComponentBand.band_version == bindparam("band_version"),  # null (bands off) matches no row
            ),
        )
    )


def imputed_damage(row: RowMapping) -> tuple[int, float | None]:
    """The cycles of a :func:`with_fatigue` row with a state that the log card counts but no flight file covers
    (and those before monitoring), and the conservative damage they are charged (the part number's rate each; 0
    for none, None while the part number has no rate)."""
    unobserved = row["landings_without_data"] + row["cycles_since_new_at_induction"]
    per_landing = row["damage_per_landing"]
    return unobserved, 0.0 if unobserved == 0 else None if per_landing is None else unobserved * per_landing


def imputed_coverage(row: RowMapping) -> dict[str, Any]:
    """The assessment's coverage with the cycles the log card counts but no flight file covers (and those before
    monitoring), charged a conservative damage each (the part number's rate), of a :func:`with_fatigue` row with
    a state and an assessment."""
    unobserved, imputed = imputed_damage(row)
    per_landing = row["damage_per_landing"]
    has_rate = row["rate_id"] is not None
    return {
        **row["coverage"],
        "log_card_cycles": row["log_card_cycles"],
        "landings_without_data": row["landings_without_data"],
        "cycles_before_monitoring": row["cycles_since_new_at_induction"],
        "imputed_damage_per_landing": per_landing,
        "imputed_damage": imputed,
        "imputation": f"P{row['rate_percentile']:g} of {row['rate_landings']} observed landings of P/N "
        f"{row['part_number']}"
        if unobserved and has_rate
        else None,
        "fatigue_index_with_imputed": row["fatigue_index_with_imputed"],
        "remaining_flight_cycles_with_imputed": row["remaining_flight_cycles_with_imputed"],
    }


#: the band row's columns :func:`app.uncertainty.service.fatigue_band` reads
BAND_FIGURES = (
    "samples",
    "landings_covered",
    "landings_counted",
    "ratio_p5",
    "ratio_p50",
    "ratio_p95",
    "nominal_coverage",
    "model_version",
    "band_version",
)


def band_of(row: RowMapping) -> dict[str, Any] | None:
    """The band of a :func:`with_fatigue` row with a state (:func:`app.uncertainty.service.fatigue_band`), as JSON."""
    if row["band_id"] is None or row["result_id"] is None:
        return None
    result = FatigueResult(
        flight_cycles=row["flight_cycles"],
        d_lg=row["d_lg"],
        scatter_factor=row["scatter_factor"],
        damage_rate=row["damage_rate"],
    )
    band = ComponentBand(**{column: row[f"band_{column}"] for column in BAND_FIGURES})
    cycles_without_data, imputed = imputed_damage(row)
    figures = fatigue_band(result, band, imputed, cycles_without_data)
    return None if figures is None else figures.model_dump(mode="json")


def fatigue_of(row: RowMapping) -> dict[str, Any]:
    """The API view (:class:`~app.fatigue.schemas.Fatigue`, as JSON values) of a :func:`with_fatigue` row: the
    state, its assessment and coverage (all null before the first landing)."""
    state, result = row["state_id"] is not None, row["result_id"] is not None  # an assessment implies its state
    counted = result and row["flight_cycles"] > 0

    def if_counted(name: str) -> Any:
        return row[name] if counted else None

    return {
        "fatigue_index": if_counted("fatigue_index"),
        "d_lg": if_counted("d_lg"),
        "governing_hot_spot": if_counted("governing_hot_spot"),
        "governing_plane_deg": if_counted("governing_plane_deg"),
        "flight_cycles": row["flight_cycles"] if result else 0,
        "scatter_factor": row["scatter_factor"] if result else None,
        "damage_rate": if_counted("damage_rate"),
        "remaining_useful_life": if_counted("remaining_useful_life"),
        "remaining_flight_cycles": if_counted("remaining_flight_cycles"),
        "remaining_reason": row["remaining_reason"] if result else "no landing processed yet",
        "cycles_since_new": row["cycles_since_new"] if state else None,
        "certified_life_remaining": row["certified_life_remaining"] if state else None,
        "remaining_cycles": row["remaining_cycles"] if state else None,
        "governing_limit": row["governing_limit"] if state else None,
        "coverage": imputed_coverage(row) if result else None,
        "provenance": row["provenance"] if result else None,
        "computed_at": row["computed_at"] if result else None,
        "band": band_of(row) if state else None,
    }


@lru_cache
def component_statement() -> Select[*tuple[Any, ...]]:
    """The operator's component ``:component_id`` with its fatigue (:func:`with_fatigue`) and where it is fitted at
    ``:now`` (``installed_*`` null: nowhere); built once, run with :func:`fatigue_parameters`."""
    ever_fitted = select(LogCardEntry.gear_position_id).where(LogCardEntry.component_id == bindparam("component_id"))
    fitted = fitted_positions(ever_fitted).subquery()
    installed = (
        select(
            fitted.c.component_id,
            Aircraft.id.label("installed_aircraft_id"),
            Aircraft.registration.label("installed_registration"),
            GearPosition.position.label("installed_position"),
        )
        .join(GearPosition, GearPosition.id == fitted.c.gear_position_id)
        .join(Aircraft, Aircraft.id == GearPosition.aircraft_id)
        .subquery()
    )
    return with_fatigue(
        select(
            Component.id.label("component_id"),
            installed.c.installed_aircraft_id,
            installed.c.installed_registration,
            installed.c.installed_position,
        )
        .outerjoin(installed, installed.c.component_id == Component.id)
        .where(Component.id == bindparam("component_id"), Component.operator_id == bindparam("operator_id"))
    )


def component_fatigue(session: Session, operator_id: int, component_id: int) -> dict[str, Any]:
    """One of the operator's components with its fatigue (:class:`~app.fatigue.schemas.ComponentFatigue` as JSON
    values; 404 otherwise)."""
    row = (
        session.connection()
        .execute(component_statement(), {**fatigue_parameters(operator_id), "component_id": component_id})
        .mappings()
        .one_or_none()
    )
    if row is None:
        raise not_found("component", component_id)
    installed = row["installed_aircraft_id"] is not None
    return {
        "component_id": row["component_id"],
        "part_number": row["part_number"],
        "serial_number": row["serial_number"],
        "life_limit_cycles": row["life_limit_cycles"],
        "installed": {
            "aircraft_id": row["installed_aircraft_id"],
            "registration": row["installed_registration"],
            "position": row["installed_position"],
        }
        if installed
        else None,
        "fatigue": fatigue_of(row),
    }


def status_condition(status: GearStatus) -> ColumnElement[bool]:
    """SQL: a :func:`gear_query` row has ``status`` (the dashboard's rule, see :data:`GearStatus`), with the
    thresholds ``:coming_due_fatigue_index`` and ``:coming_due_cycles``."""
    fatigue_index = FatigueResult.fatigue_index
    remaining = func.coalesce(ComponentFatigueState.remaining_cycles, FatigueResult.remaining_flight_cycles)
    counted = and_(Component.id.is_not(None), FatigueResult.flight_cycles > 0)
    # certified life needs no flight data: spent, the gear is exceeded whether a landing is counted or not
    life_spent = and_(Component.id.is_not(None), ComponentFatigueState.certified_life_remaining <= 0)
    exceeded = or_(life_spent, and_(counted, or_(fatigue_index >= 1, and_(remaining.is_not(None), remaining == 0))))
    due = or_(
        fatigue_index >= bindparam("coming_due_fatigue_index", type_=Float),
        and_(remaining.is_not(None), remaining <= bindparam("coming_due_cycles", type_=Float)),
    )
    return {
        "no_data": ~func.coalesce(or_(counted, life_spent), False),
        "exceeded": exceeded,
        "coming_due": and_(counted, ~exceeded, due),
        "ok": and_(counted, ~exceeded, ~due),
    }[status]


#: the :func:`gear_query` filters, by the name of their bind parameter: ``column == :name``
GEAR_FILTERS = {
    "aircraft_id": Aircraft.id,
    "registration": Aircraft.registration,
    "aircraft_type": Aircraft.aircraft_type,
    "position": GearPosition.position,
    "governing_limit": ComponentFatigueState.governing_limit,
}


#: the :data:`GEAR_FILTERS` that read the fatigue rows (the others read the aircraft and position alone)
FATIGUE_FILTERS = frozenset({"governing_limit"})


def gear_positions(filters: frozenset[str]) -> Select[int]:
    """The operator's (``:operator_id``) gear positions, filtered by the ``filters`` that are not
    :data:`FATIGUE_FILTERS`: the rows :func:`gear_query` adds the fitted component and its fatigue to (outer joins on
    unique keys, one row each)."""
    stmt = (
        select(GearPosition.id)
        .join(Aircraft, GearPosition.aircraft_id == Aircraft.id)
        .where(Aircraft.operator_id == bindparam("operator_id"))
    )
    for name in sorted(filters - FATIGUE_FILTERS):
        stmt = stmt.where(GEAR_FILTERS[name] == bindparam(name))
    return stmt


@lru_cache(maxsize=256)
def gear_query(
    filters: frozenset[str] = frozenset(),
    *,
    min_fatigue_index: bool = False,
    status: GearStatus | None = None,
    sort: SortKey = "fatigue_index",
    descending: bool = True,
) -> Select[*tuple[Any, ...]]:
    """Every gear position of the operator's (``:operator_id``) aircraft with the component fitted now and its
    fatigue (:func:`with_fatigue`), filtered and sorted, nulls last; built once per shape, run with
    :func:`fatigue_parameters` and a value for each of ``filters`` (names of :data:`GEAR_FILTERS`),
    ``:min_fatigue_index`` if set and the thresholds of :func:`status_condition` if ``status`` is."""
    aircraft = select(Aircraft.id).where(Aircraft.operator_id == bindparam("operator_id"))
    if "aircraft_id" in filters:
        aircraft = aircraft.where(Aircraft.id == bindparam("aircraft_id"))
    positions = select(GearPosition.id).where(GearPosition.aircraft_id.in_(aircraft))
    fitted = fitted_positions(positions if "aircraft_id" in filters else None).subquery()
    stmt = with_fatigue(
        gear_positions(filters)
        .with_only_columns(
            GearPosition.position,
            Aircraft.id.label("aircraft_id"),
            Aircraft.registration,
            Aircraft.aircraft_type,
            Component.id.label("component_id"),
        )
        .outerjoin(fitted, fitted.c.gear_position_id == GearPosition.id)
        .outerjoin(Component, Component.id == fitted.c.component_id)
    )
    for name in sorted(filters & FATIGUE_FILTERS):
        stmt = stmt.where(GEAR_FILTERS[name] == bindparam(name))
    if min_fatigue_index:
        stmt = stmt.where(FatigueResult.fatigue_index >= bindparam("min_fatigue_index", type_=Float))
    if status is not None:
        stmt = stmt.where(status_condition(status))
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


@lru_cache(maxsize=256)
def gear_page_query(
    filters: frozenset[str], *, min_fatigue_index: bool, status: GearStatus | None, sort: SortKey, descending: bool
) -> PagedQuery:
    """The fleet page of :func:`gear_query` of that shape, built once; without a filter on the fatigue rows its total
    counts the :func:`gear_positions` alone (counting with the fitted-component window and the fatigue joins took
    as long as reading the page)."""
    page = gear_query(filters, min_fatigue_index=min_fatigue_index, status=status, sort=sort, descending=descending)
    on_fatigue = min_fatigue_index or status is not None or bool(filters & FATIGUE_FILTERS)
    return PagedQuery.of(page, None if on_fatigue else gear_positions(filters))


def gear_of(row: RowMapping) -> dict[str, Any]:
    """The API view (:class:`~app.fatigue.schemas.GearFatigue`, as JSON values) of a :func:`gear_query` row."""
    fitted = row["component_id"] is not None
    return {
        "aircraft_id": row["aircraft_id"],
        "registration": row["registration"],
        "aircraft_type": row["aircraft_type"],
        "position": row["position"],
        "component_id": row["component_id"],
        "part_number": row["part_number"] if fitted else None,
        "serial_number": row["serial_number"] if fitted else None,
        "life_limit_cycles": row["life_limit_cycles"] if fitted else None,
        "fatigue": fatigue_of(row) if fitted else None,
        "hard_landings": row["hard_landings"] if row["state_id"] is not None else 0,
    }


def gear_fatigue(session: Session, operator_id: int, aircraft_id: int, position: str) -> dict[str, Any]:
    """One gear position of one of the operator's aircraft (:class:`~app.fatigue.schemas.GearFatigue` as JSON
    values; 404 for an unknown aircraft)."""
    statement = gear_query(frozenset({"aircraft_id", "position"}))
    values = {**fatigue_parameters(operator_id), "aircraft_id": aircraft_id, "position": position}
    row = session.connection().execute(statement, values).mappings().one_or_none()
    if row is None:
        raise not_found("aircraft", aircraft_id)
    return gear_of(row)


#: the assessment after each counted landing of component ``:component_id`` under ``:model_version``, in
#: flight-cycle order (:class:`~app.fatigue.schemas.FatigueHistoryPoint`)
HISTORY = PagedQuery.of(
    select(
        (DamageContribution.sequence + 1).label("flight_cycles"),
        DamageContribution.touchdown_at,
        DamageContribution.flight_id,
        ObservedLanding.aircraft_id,
        DamageContribution.position,
        DamageContribution.fatigue_index,
        DamageContribution.d_lg,
        DamageContribution.damage_increment,
        ObservedLanding.hard_landing,
    )
    .join(ObservedLanding, ObservedLanding.id == DamageContribution.landing_id)
    .where(
        DamageContribution.component_id == bindparam("component_id"),
        DamageContribution.model_version == bindparam("model_version"),
    )
    .order_by(DamageContribution.sequence)
)


def history_page(
    session: Session, operator_id: int, component_id: int, params: PageParams, request: Request
) -> Response:
    """One page of the FI history of one of the operator's components (404 otherwise)."""
    values = {"operator_id": operator_id, "component_id": component_id, "model_version": model_version()}
    if session.connection().execute(OWNED_COMPONENT, values).one_or_none() is None:
        raise not_found("component", component_id)
    return page_response(session, HISTORY, values, params, request, dict)
