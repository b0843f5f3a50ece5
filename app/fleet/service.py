"""Fleet logic: aircraft with their gear positions, components, and the append-only log card.

Every function takes the caller's ``operator_id``; another operator's rows are "not found".
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from datetime import datetime, timedelta
from functools import lru_cache
from typing import Any, Protocol, TypeVarTuple

from sqlalchemy import Select, bindparam, case, func, select, update
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session, aliased
from starlette.requests import Request
from starlette.responses import Response

from app.db import one_snapshot, utcnow
from app.fleet import log_card
from app.fleet.schemas import (
    AircraftCreate,
    ComponentCreate,
    FittedComponent,
    LogCardEntryCreate,
    LogCardEntryRead,
    RegistrationChangeCreate,
)
from app.fleet.tables import Aircraft, Component, GearPosition, LogCardEntry, RegistrationChange
from app.pagination import PagedQuery, PageParams, page_of
from app.problems import Problem
from app.responses import json_response
from app.tenancy import get_owned, not_found, where_equal
from app.vocabulary import GearPositionName, LogCardEvent
from models.flight_data.attributes import same_registration

Ts = TypeVarTuple("Ts")


def _commit_unique(session: Session, conflict: str, commit: bool = True) -> None:
    """Commit (or only flush); a unique-constraint violation becomes a 409 problem with ``conflict`` as detail."""
    try:
        if commit:
            session.commit()
        else:
            session.flush()
    except IntegrityError:
        session.rollback()
        raise Problem(409, "Conflict", conflict, "conflict") from None


# ---------------------------------------------------------------- aircraft


def create_aircraft(session: Session, operator_id: int, data: AircraftCreate) -> Aircraft:
    """Create an aircraft with its three gear positions; registration is unique per operator (409)."""
    aircraft = Aircraft(
        operator_id=operator_id,
        **data.model_dump(),
        gear_positions=[GearPosition(position=p) for p in GearPositionName],
    )
    session.add(aircraft)
    _commit_unique(session, f"aircraft {data.registration!r} already exists")
    return aircraft


@lru_cache(maxsize=8)
def aircraft_query(registration: bool = False, aircraft_type: bool = False) -> PagedQuery:
    """The operator's (``:operator_id``) aircraft as plain columns (no ORM objects: a list page is read often), filtered
    by ``:registration`` and ``:aircraft_type`` if set, oldest first; built once per shape. :func:`aircraft_page`
    runs it."""
    stmt = select(Aircraft.id, Aircraft.registration, Aircraft.msn, Aircraft.aircraft_type, Aircraft.created_at).where(
        Aircraft.operator_id == bindparam("operator_id")
    )
    if registration:
        stmt = stmt.where(Aircraft.registration == bindparam("registration"))
    if aircraft_type:
        stmt = stmt.where(Aircraft.aircraft_type == bindparam("aircraft_type"))
    return PagedQuery.of(stmt.order_by(Aircraft.id))


#: the gear positions of the aircraft ``:aircraft_ids`` (a list)
GEAR_POSITIONS = (
    select(GearPosition.aircraft_id, GearPosition.id, GearPosition.position)
    .where(GearPosition.aircraft_id.in_(bindparam("aircraft_ids", expanding=True)))
    .order_by(GearPosition.id)
)


def aircraft_page(
    session: Session,
    operator_id: int,
    registration: str | None,
    aircraft_type: str | None,
    params: PageParams,
    request: Request,
) -> Response:
    """One page of the operator's aircraft (:class:`~app.fleet.schemas.AircraftRead` items as JSON values), each with
    its gear positions (one query for the page)."""
    values = {"operator_id": operator_id, "registration": registration, "aircraft_type": aircraft_type}
    query = aircraft_query(registration is not None, aircraft_type is not None)
    body, headers = page_of(session, query, values, params, request, lambda row: {**row, "gear_positions": []})
    positions = {item["id"]: item["gear_positions"] for item in body["items"]}
    if positions:
        rows = session.connection().execute(GEAR_POSITIONS, {"aircraft_ids": list(positions)})
        for aircraft_id, position_id, position in rows:
            positions[aircraft_id].append({"id": position_id, "position": position})
    return json_response(body, headers)


def get_aircraft(session: Session, operator_id: int, aircraft_id: int) -> Aircraft:
    """One of the operator's aircraft (404 otherwise)."""
    return get_owned(session, Aircraft, operator_id, aircraft_id, "aircraft")


#: a file recorded this close to a registration change may name either registration (recorder clocks drift,
#: and the paperwork's date and the day the new marks are programmed into the recorder differ)
REGISTRATION_CHANGE_TOLERANCE = timedelta(days=1)


@dataclass(frozen=True)
class RegistrationHistory:
    """An aircraft's registrations over time: ``current``, and each change (effective time, registration before it,
    registration after it), oldest first."""

    current: str
    changes: tuple[tuple[datetime, str, str], ...] = ()

    def valid_at(self, when: datetime | None) -> tuple[str, ...]:
        """The registrations a file recorded at ``when`` may name: the one in force then, and the other side of a
        change within :data:`REGISTRATION_CHANGE_TOLERANCE`; every registration the aircraft held if ``when`` is
        unknown. The one in force (or the current) comes first."""
        if when is None:
            return (self.current, *reversed([previous for _, previous, _ in self.changes]))
        in_force = next((previous for effective, previous, _ in self.changes if when < effective), self.current)
        near = [
            name
            for effective, previous, new in self.changes
            if abs(when - effective) <= REGISTRATION_CHANGE_TOLERANCE
            for name in (previous, new)
        ]
        return tuple(dict.fromkeys((in_force, *near)))


def registration_history(session: Session, aircraft: Aircraft) -> RegistrationHistory:
    """The registrations ``aircraft`` has held (its changes in effective order)."""
    change = RegistrationChange
    rows = session.execute(
        select(change.effective_at, change.previous_registration, change.registration)
        .where(change.aircraft_id == aircraft.id)
        .order_by(change.effective_at)
    ).all()
    return RegistrationHistory(aircraft.registration, tuple((r[0], r[1], r[2]) for r in rows))


def change_registration(
    session: Session, operator_id: int, aircraft_id: int, data: RegistrationChangeCreate, key_id: int | None
) -> RegistrationChange:
    """Re-register one of the operator's aircraft from ``data.effective_at`` on (committed): 422 if it already has
    that registration or the change does not follow its latest one, 409 if another of the operator's aircraft
    has it now. Flights stored before are kept; files recorded before the change may still name the old one."""
    aircraft = session.scalar(
        select(Aircraft).where(Aircraft.id == aircraft_id, Aircraft.operator_id == operator_id).with_for_update()
    )
    if aircraft is None:
        raise not_found("aircraft", aircraft_id)
    if same_registration(data.registration, aircraft.registration):
        detail = f"aircraft {aircraft_id} is registered {aircraft.registration!r} already"
        raise Problem(422, "Registration unchanged", detail, "registration-unchanged")
    latest = session.scalar(
        select(func.max(RegistrationChange.effective_at)).where(RegistrationChange.aircraft_id == aircraft_id)
    )
    if latest is not None and data.effective_at <= latest:
        detail = f"the change must take effect after the aircraft's latest one ({latest.isoformat()})"
        raise Problem(422, "Registration change out of order", detail, "registration-change-out-of-order")
    change = RegistrationChange(
        aircraft_id=aircraft_id,
        previous_registration=aircraft.registration,
        registration=data.registration,
        effective_at=data.effective_at,
        recorded_by_key_id=key_id,
    )
    aircraft.registration = data.registration
    session.add(change)
    _commit_unique(session, f"aircraft {data.registration!r} already exists")
    return change


def registration_change_query(aircraft_id: int) -> Select[RegistrationChange]:
    """The changes of an aircraft, in effective order (the caller has checked it is the operator's: 404)."""
    return (
        select(RegistrationChange)
        .where(RegistrationChange.aircraft_id == aircraft_id)
        .order_by(RegistrationChange.effective_at, RegistrationChange.id)
    )


# ---------------------------------------------------------------- components


def create_component(session: Session, operator_id: int, data: ComponentCreate) -> Component:
    """Induct a component; part number + serial number is unique per operator (409)."""
    component = Component(operator_id=operator_id, **data.model_dump())
    session.add(component)
    _commit_unique(session, f"component P/N {data.part_number!r} S/N {data.serial_number!r} already exists")
    return component


def component_query(
    operator_id: int, part_number: str | None = None, serial_number: str | None = None, gear_model: str | None = None
) -> Select[Component]:
    """The operator's components, optionally filtered, oldest first."""
    stmt = select(Component).where(Component.operator_id == operator_id)
    stmt = where_equal(
        stmt,
        (Component.part_number, part_number),
        (Component.serial_number, serial_number),
        (Component.gear_model, gear_model),
    )
    return stmt.order_by(Component.id)


def get_component(session: Session, operator_id: int, component_id: int) -> Component:
    """One of the operator's components (404 otherwise)."""
    return get_owned(session, Component, operator_id, component_id, "component")


# ---------------------------------------------------------------- log card


def _effective(stmt: Select[*Ts]) -> Select[*Ts]:
    """Restrict to entries no other entry supersedes."""
    superseding = select(LogCardEntry.supersedes_id).where(LogCardEntry.supersedes_id.is_not(None))
    return stmt.where(LogCardEntry.id.not_in(superseding))


def lock_rows(session: Session, table: type[Aircraft] | type[Component], ids: Iterable[int]) -> None:
    """Serialise writers: a no-op UPDATE takes the row lock (PostgreSQL) or the write lock (SQLite)
    before anything is read, in id order so concurrent writers cannot deadlock. Aircraft before components
    (a flight's record locks its aircraft, then the components it counts landings on)."""
    for id_ in sorted(set(ids)):
        session.execute(update(table).where(table.id == id_).values(id=table.id))


def _check_rules(session: Session, entry: LogCardEntry, replaced: LogCardEntry | None) -> None:
    """Validate the log cards touched by ``entry`` (and by the entry it supersedes) as they would be."""

    def effective(*where: Any) -> list[LogCardEntry]:
        rows = session.scalars(_effective(select(LogCardEntry).where(*where))).all()
        return [e for e in rows if e is not replaced] + [entry]

    log_card.component_stints(effective(LogCardEntry.component_id == entry.component_id))
    touched = [entry] + ([replaced] if replaced is not None else [])
    for position_id in {e.gear_position_id for e in touched}:
        log_card.check_position_free(
            e for e in effective(LogCardEntry.gear_position_id == position_id) if e.gear_position_id == position_id
        )
    for aircraft_id in {e.aircraft_id for e in touched}:
        log_card.check_aircraft_cycles(
            e for e in effective(LogCardEntry.aircraft_id == aircraft_id) if e.aircraft_id == aircraft_id
        )


def add_log_card_entry(
    session: Session,
    operator_id: int,
    component_id: int,
    data: LogCardEntryCreate,
    recorded_by_key_id: int | None = None,
    commit: bool = True,
) -> LogCardEntry:
    """Append an install/remove entry (or a correction superseding one) after checking every rule; committed,
    or with ``commit`` False only flushed (the caller commits it with the work it queues, under the locks taken).

    Rule violations are 409 ``log-card-conflict`` problems; unknown references are 404.
    """
    component = get_component(session, operator_id, component_id)
    aircraft = get_aircraft(session, operator_id, data.aircraft_id)
    position = next(p for p in aircraft.gear_positions if p.position == data.position)
    replaced = session.get(LogCardEntry, data.supersedes_id) if data.supersedes_id is not None else None
    if data.supersedes_id is not None and (replaced is None or replaced.component_id != component.id):
        raise not_found(f"log-card entry of component {component.id}", data.supersedes_id)

    lock_rows(session, Aircraft, [aircraft.id] + ([replaced.aircraft_id] if replaced is not None else []))
    lock_rows(session, Component, [component.id])
    if replaced is not None and session.scalar(
        select(LogCardEntry.id).where(LogCardEntry.supersedes_id == replaced.id)
    ):
        session.rollback()
        raise Problem(
            409,
            "Log-card conflict",
            f"entry {replaced.id} is already superseded; correct its successor",
            "log-card-conflict",
        )
    entry = LogCardEntry(
        component_id=component.id,
        aircraft_id=aircraft.id,
        gear_position_id=position.id,
        gear_position=position,
        recorded_by_key_id=recorded_by_key_id,
        **data.model_dump(exclude={"aircraft_id", "position"}),
    )
    try:
        with session.no_autoflush:
            _check_rules(session, entry, replaced)
    except log_card.LogCardRuleViolation as exc:
        session.rollback()
        raise Problem(409, "Log-card conflict", str(exc), "log-card-conflict") from None
    session.add(entry)
    _commit_unique(session, f"entry {data.supersedes_id} is already superseded", commit)
    return entry


def component_stints(session: Session, component_id: int) -> list[log_card.Stint[LogCardEntry]]:
    """A component's stints from its effective log-card entries, oldest first."""
    entries = session.scalars(_effective(select(LogCardEntry).where(LogCardEntry.component_id == component_id))).all()
    return log_card.component_stints(entries)


def installation_in_force(session: Session, gear_position_id: int, at: datetime) -> LogCardEntry | None:
    """The effective install entry of the component fitted at a gear position at time ``at`` (None if empty).

    Stints are half-open, [installation, removal): at the instant of a swap the incoming component
    is in force. This is how a flight's loads and damage are attributed to a component.
    """
    at_position = _effective(
        select(LogCardEntry).where(LogCardEntry.gear_position_id == gear_position_id, LogCardEntry.performed_at <= at)
    )
    installs_first = case(
        (LogCardEntry.event == LogCardEvent.INSTALL, 0), else_=1
    )  # a swap: removal and install at one instant
    latest = session.scalars(
        at_position.order_by(LogCardEntry.performed_at.desc(), installs_first).limit(1)
    ).one_or_none()
    return latest if latest is not None and latest.event == LogCardEvent.INSTALL else None


def fitted_components(session: Session, aircraft: Aircraft) -> list[FittedComponent]:
    """The components in the aircraft's gear positions now (empty positions left out)."""
    now = utcnow()
    fitted = ((p, installation_in_force(session, p.id, now)) for p in aircraft.gear_positions)
    return [
        FittedComponent(
            position=p.position, component_id=e.component_id, installed_at=e.performed_at, install_entry_id=e.id
        )
        for p, e in fitted
        if e is not None
    ]


def log_card_entry_query(
    operator_id: int, component_id: int | None = None, aircraft_id: int | None = None, event: str | None = None
) -> Select[LogCardEntry]:
    """The operator's log-card entries (all, corrections included), optionally filtered, in record order."""
    stmt = select(LogCardEntry).join(Component).where(Component.operator_id == operator_id)
    stmt = where_equal(
        stmt,
        (LogCardEntry.component_id, component_id),
        (LogCardEntry.aircraft_id, aircraft_id),
        (LogCardEntry.event, event),
    )
    return stmt.order_by(LogCardEntry.id)


def get_log_card_entry(session: Session, operator_id: int, entry_id: int) -> LogCardEntry:
    """One of the operator's log-card entries (404 otherwise)."""
    entry = session.scalars(log_card_entry_query(operator_id).where(LogCardEntry.id == entry_id)).one_or_none()
    if entry is None:
        raise not_found("log-card entry", entry_id)
    return entry


def with_successors(session: Session, entries: Sequence[LogCardEntryRead]) -> list[LogCardEntryRead]:
    """The entries with ``superseded_by_id`` filled in (the id of the entry correcting each, if any)."""
    rows = session.execute(
        select(LogCardEntry.supersedes_id, LogCardEntry.id).where(
            LogCardEntry.supersedes_id.in_([e.id for e in entries])
        )
    ).all()
    successors = dict(rows)
    return [e.model_copy(update={"superseded_by_id": successors.get(e.id)}) for e in entries]


#: the latest effective (time, aircraft cycles) reading of aircraft ``:aircraft_id`` on any log card
LATEST_CYCLE_READING = (
    _effective(
        select(LogCardEntry.performed_at, LogCardEntry.aircraft_cycles).where(
            LogCardEntry.aircraft_id == bindparam("aircraft_id")
        )
    )
    .order_by(LogCardEntry.performed_at.desc(), LogCardEntry.aircraft_cycles.desc())
    .limit(1)
)


def latest_cycle_reading(session: Session, aircraft_id: int) -> tuple[datetime, int] | None:
    """The aircraft's latest (time, aircraft cycles) reading on any effective log-card entry."""
    row = session.connection().execute(LATEST_CYCLE_READING, {"aircraft_id": aircraft_id}).one_or_none()
    return (row.performed_at, row.aircraft_cycles) if row is not None else None


def fitted_install(stints: Sequence[log_card.Stint[log_card.E]]) -> log_card.E | None:
    """The install entry of the stint still open (the component is fitted now), if any."""
    return stints[-1].install if stints and stints[-1].removal is None else None


class Inducted(Protocol):
    """What :func:`component_cycles` reads of a component (its row, or a row of its columns)."""

    cycles_since_new_at_induction: int


def component_cycles(
    session: Session, component: Inducted, stints: Sequence[log_card.Stint[log_card.E]]
) -> log_card.CycleCount:
    """A component's cycles since new from its stints (:func:`component_stints`) and, while it is fitted, the
    aircraft's latest cycle reading."""
    fitted = fitted_install(stints)
    reading = latest_cycle_reading(session, fitted.aircraft_id) if fitted is not None else None
    return log_card.cycles_since_new(component.cycles_since_new_at_induction, stints, reading)


#: the columns of :class:`~app.fleet.schemas.ComponentRead`
COMPONENT_COLUMNS = (
    Component.id,
    Component.part_number,
    Component.serial_number,
    Component.description,
    Component.life_limit_cycles,
    Component.cycles_since_new_at_induction,
    Component.gear_model,
    Component.created_at,
)
#: the operator's (``:operator_id``) component ``:component_id``
OWNED_COMPONENT = select(*COMPONENT_COLUMNS).where(
    Component.id == bindparam("component_id"), Component.operator_id == bindparam("operator_id")
)
#: the fields of a log-card entry the API shows
ENTRY_FIELDS = tuple(LogCardEntryRead.model_fields)
_successor = aliased(LogCardEntry)
#: the log-card entries of component ``:component_id`` (:class:`~app.fleet.schemas.LogCardEntryRead`, with the id of
#: the entry correcting each, and the gear position id the rules read) in time order
LOG_CARD_ENTRIES = (
    select(
        LogCardEntry.id,
        LogCardEntry.component_id,
        LogCardEntry.event,
        LogCardEntry.aircraft_id,
        GearPosition.position,
        LogCardEntry.performed_at,
        LogCardEntry.aircraft_cycles,
        LogCardEntry.reason,
        LogCardEntry.release_certificate,
        LogCardEntry.performed_by,
        LogCardEntry.supersedes_id,
        _successor.id.label("superseded_by_id"),
        LogCardEntry.recorded_at,
        LogCardEntry.gear_position_id,
    )
    .join(GearPosition, GearPosition.id == LogCardEntry.gear_position_id)
    .outerjoin(_successor, _successor.supersedes_id == LogCardEntry.id)
    .where(LogCardEntry.component_id == bindparam("component_id"))
    .order_by(LogCardEntry.performed_at, LogCardEntry.id)
)


def get_log_card(session: Session, operator_id: int, component_id: int) -> dict[str, Any]:
    """A component's full history, where it is fitted now and its cycles since new
    (:class:`~app.fleet.schemas.LogCardRead` as JSON values; 404 for another operator's or an unknown component)."""
    values = {"operator_id": operator_id, "component_id": component_id}
    with one_snapshot(session) as connection:  # the entries and the aircraft's latest reading of one state
        component = connection.execute(OWNED_COMPONENT, values).one_or_none()
        if component is None:
            raise not_found("component", component_id)
        entries = connection.execute(LOG_CARD_ENTRIES, values).all()
        stints = log_card.component_stints(e for e in entries if e.superseded_by_id is None)
        fitted = fitted_install(stints)
        count = component_cycles(session, component, stints)
    return {
        "component": dict(component._mapping),
        "entries": [{name: e._mapping[name] for name in ENTRY_FIELDS} for e in entries],
        "current_installation": None
        if fitted is None
        else {
            "aircraft_id": fitted.aircraft_id,
            "position": fitted.position,
            "installed_at": fitted.performed_at,
            "install_entry_id": fitted.id,
        },
        "cycles_since_new": count.cycles_since_new,
        "cycles_as_of": count.as_of,
        "remaining_cycles": component.life_limit_cycles - count.cycles_since_new,
    }
