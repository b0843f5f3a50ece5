"""Fleet endpoints: aircraft, components and their log cards (``/v1``)."""

from __future__ import annotations

from fastapi import APIRouter, Depends, Request, Response, status

from app.auth.dependencies import Admin, Reader, SessionDep, in_read_session
from app.fields import PathId, QueryId, RegistrationFilter, TextFilter
from app.fleet import service
from app.fleet.schemas import (
    AircraftCreate,
    AircraftDetail,
    AircraftRead,
    ComponentCreate,
    ComponentRead,
    LogCardEntryCreate,
    LogCardEntryRead,
    LogCardRead,
    RegistrationChangeCreate,
    RegistrationChangeRead,
)
from app.pagination import Page, Pagination, paginate
from app.problems import problem_responses, require_json
from app.processing.service import recompute_after_log_card_entry
from app.responses import json_response
from app.vocabulary import LogCardEvent

router = APIRouter(prefix="/v1", tags=["fleet"], responses=problem_responses(401, 403, 404, 422))

JSON_BODY = [Depends(require_json)]
#: problems a JSON write can meet besides the router-wide ones
WRITE_PROBLEMS = problem_responses(400, 409, 415)


@router.post(
    "/aircraft",
    status_code=status.HTTP_201_CREATED,
    response_model=AircraftRead,
    dependencies=JSON_BODY,
    responses=WRITE_PROBLEMS,
)
def create_aircraft(data: AircraftCreate, principal: Admin, session: SessionDep, response: Response) -> AircraftRead:
    """Register an aircraft; its gear positions NLG, MLG-L and MLG-R are created with it."""
    aircraft = service.create_aircraft(session, principal.operator_id, data)
    response.headers["Location"] = f"/v1/aircraft/{aircraft.id}"
    return AircraftRead.model_validate(aircraft)


@router.get("/aircraft", response_model=Page[AircraftRead])
async def list_aircraft(
    principal: Reader,
    page: Pagination,
    request: Request,
    registration: RegistrationFilter = None,
    aircraft_type: TextFilter = None,
) -> Response:
    """The operator's aircraft, filtered by exact registration or type."""
    return await in_read_session(
        service.aircraft_page, principal.operator_id, registration, aircraft_type, page, request
    )


@router.get("/aircraft/{aircraft_id}", response_model=AircraftDetail)
def get_aircraft(aircraft_id: PathId, principal: Reader, session: SessionDep) -> AircraftDetail:
    """An aircraft, its gear positions and the components fitted in them now."""
    aircraft = service.get_aircraft(session, principal.operator_id, aircraft_id)
    return AircraftDetail(
        **AircraftRead.model_validate(aircraft).model_dump(), fitted=service.fitted_components(session, aircraft)
    )


@router.post(
    "/aircraft/{aircraft_id}/registration-changes",
    status_code=status.HTTP_201_CREATED,
    response_model=RegistrationChangeRead,
    dependencies=JSON_BODY,
    responses=WRITE_PROBLEMS,
)
def change_registration(
    aircraft_id: PathId, data: RegistrationChangeCreate, principal: Admin, session: SessionDep
) -> RegistrationChangeRead:
    """Re-register the aircraft from ``effective_at`` on. Its flights are kept; a file recorded before the change
    (by its recorded start) is checked against the registration in force then, one within a day of it against
    either; a file without a recorded start against any registration the aircraft has held."""
    change = service.change_registration(session, principal.operator_id, aircraft_id, data, principal.key_id)
    return RegistrationChangeRead.model_validate(change)


@router.get("/aircraft/{aircraft_id}/registration-changes", response_model=Page[RegistrationChangeRead])
def list_registration_changes(
    aircraft_id: PathId, principal: Reader, session: SessionDep, page: Pagination, request: Request, response: Response
) -> Page[RegistrationChangeRead]:
    """The aircraft's registration changes, oldest first."""
    service.get_aircraft(session, principal.operator_id, aircraft_id)
    stmt = service.registration_change_query(aircraft_id)
    return paginate(session, stmt, page, request, response, RegistrationChangeRead)


@router.post(
    "/components",
    status_code=status.HTTP_201_CREATED,
    response_model=ComponentRead,
    dependencies=JSON_BODY,
    responses=WRITE_PROBLEMS,
)
def create_component(data: ComponentCreate, principal: Admin, session: SessionDep, response: Response) -> ComponentRead:
    """Induct a component (part number + serial number unique within the operator)."""
    component = service.create_component(session, principal.operator_id, data)
    response.headers["Location"] = f"/v1/components/{component.id}"
    return ComponentRead.model_validate(component)


@router.get("/components", response_model=Page[ComponentRead])
def list_components(
    principal: Reader,
    session: SessionDep,
    page: Pagination,
    request: Request,
    response: Response,
    part_number: TextFilter = None,
    serial_number: TextFilter = None,
    gear_model: TextFilter = None,
) -> Page[ComponentRead]:
    """The operator's components, filtered by exact part number, serial number or gear model."""
    stmt = service.component_query(principal.operator_id, part_number, serial_number, gear_model)
    return paginate(session, stmt, page, request, response, ComponentRead)


@router.get("/components/{component_id}", response_model=ComponentRead)
def get_component(component_id: PathId, principal: Reader, session: SessionDep) -> ComponentRead:
    return ComponentRead.model_validate(service.get_component(session, principal.operator_id, component_id))


@router.post(
    "/components/{component_id}/log-card",
    status_code=status.HTTP_201_CREATED,
    response_model=LogCardEntryRead,
    dependencies=JSON_BODY,
    responses=WRITE_PROBLEMS,
)
def add_log_card_entry(
    component_id: PathId, data: LogCardEntryCreate, principal: Admin, session: SessionDep, response: Response
) -> LogCardEntryRead:
    """Append an install or remove event; with ``supersedes_id`` it corrects an earlier entry.

    The fatigue of every component whose landings the entry may move is recomputed (a job each, committed with
    the entry: never one without the other).
    """
    entry = service.add_log_card_entry(
        session, principal.operator_id, component_id, data, principal.key_id, commit=False
    )
    recompute_after_log_card_entry(session, principal.operator_id, entry)
    response.headers["Location"] = f"/v1/log-card-entries/{entry.id}"
    return LogCardEntryRead.model_validate(entry)


@router.get("/components/{component_id}/log-card", response_model=LogCardRead)
async def get_log_card(component_id: PathId, principal: Reader) -> Response:
    """History (corrections included, each marked with what supersedes it), current installation and CSN."""
    return json_response(await in_read_session(service.get_log_card, principal.operator_id, component_id))


@router.get("/log-card-entries", response_model=Page[LogCardEntryRead])
def list_log_card_entries(
    principal: Reader,
    session: SessionDep,
    page: Pagination,
    request: Request,
    response: Response,
    component_id: QueryId = None,
    aircraft_id: QueryId = None,
    event: LogCardEvent | None = None,
) -> Page[LogCardEntryRead]:
    """The operator's log-card entries in record order, filtered by component, aircraft or event."""
    stmt = service.log_card_entry_query(principal.operator_id, component_id, aircraft_id, event)
    result = paginate(session, stmt, page, request, response, LogCardEntryRead)
    return result.model_copy(update={"items": service.with_successors(session, result.items)})


@router.get("/log-card-entries/{entry_id}", response_model=LogCardEntryRead)
def get_log_card_entry(entry_id: PathId, principal: Reader, session: SessionDep) -> LogCardEntryRead:
    entry = service.get_log_card_entry(session, principal.operator_id, entry_id)
    return service.with_successors(session, [LogCardEntryRead.model_validate(entry)])[0]
