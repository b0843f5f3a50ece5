"""Fatigue endpoints: per component, per aircraft gear position, the fleet summary, FI history (``/v1``)."""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import APIRouter, Query, Request, Response

from app.auth.dependencies import Reader, SessionDep
from app.config import get_settings
from app.fatigue import service
from app.fatigue.schemas import ComponentFatigue, FatigueHistoryPoint, GearFatigue
from app.fields import INT32_MAX, PathId, QueryId, RegistrationFilter, TextFilter
from app.pagination import Page, Pagination, paginate
from app.problems import problem_responses
from app.vocabulary import GearPositionName

router = APIRouter(prefix="/v1", tags=["fatigue"], responses=problem_responses(401, 403, 404, 422))


@router.get("/components/{component_id}/fatigue", response_model=ComponentFatigue)
def component_fatigue(component_id: PathId, principal: Reader, session: SessionDep) -> ComponentFatigue:
    """Fatigue index, D_LG, governing hot spot and plane, remaining flight cycles and certified life of a component."""
    return service.component_fatigue(session, principal.operator_id, component_id)


@router.get("/components/{component_id}/fatigue/history", response_model=Page[FatigueHistoryPoint])
def fatigue_history(
    component_id: PathId, principal: Reader, session: SessionDep, page: Pagination, request: Request, response: Response
) -> Page[FatigueHistoryPoint]:
    """The fatigue index after each counted landing, against flight cycles and touchdown time."""
    stmt = service.history_query(session, principal.operator_id, component_id)
    return paginate(session, stmt, page, request, response, FatigueHistoryPoint, build=service.history_point)


@router.get("/aircraft/{aircraft_id}/gears/{position}/fatigue", response_model=GearFatigue)
def gear_fatigue(
    aircraft_id: PathId, position: GearPositionName, principal: Reader, session: SessionDep
) -> GearFatigue:
    """The component fitted at a gear position now and its fatigue (``component_id`` null when empty)."""
    return service.gear_fatigue(session, principal.operator_id, aircraft_id, position)


@router.get("/fleet/gears", response_model=Page[GearFatigue])
def fleet_gears(
    principal: Reader,
    session: SessionDep,
    page: Pagination,
    request: Request,
    response: Response,
    aircraft_id: QueryId = None,
    registration: RegistrationFilter = None,
    aircraft_type: TextFilter = None,
    position: GearPositionName | None = None,
    governing_limit: Literal["fatigue", "certified_life"] | None = None,
    min_fatigue_index: Annotated[float | None, Query(ge=0, le=1e6)] = None,
    status: Annotated[
        service.GearStatus | None,
        Query(
            description="exceeded: FI >= 1 or no certified life or remaining cycles left; coming_due: FI or "
            "remaining cycles past the thresholds below; ok: neither; no_data: no component, or no landing counted and "
            "certified life left."
        ),
    ] = None,
    coming_due_fatigue_index: Annotated[
        float | None, Query(gt=0, le=1, description="Default: GEARLIFE_DASHBOARD_COMING_DUE_FATIGUE_INDEX.")
    ] = None,
    coming_due_remaining_cycles: Annotated[
        int | None, Query(ge=0, le=INT32_MAX, description="Default: GEARLIFE_DASHBOARD_COMING_DUE_REMAINING_CYCLES.")
    ] = None,
    sort: service.SortKey = "fatigue_index",
    order: Literal["asc", "desc"] = "desc",
) -> Page[GearFatigue]:
    """Every gear of the operator's fleet with its fitted component and fatigue (with the imputed damage of
    cycles without flight data in ``coverage``), for dashboards.

    Sorted by ``sort`` (nulls last, then aircraft and position), filtered by aircraft, registration,
    type, position, governing limit, a minimum fatigue index or status.
    """
    settings = get_settings()
    stmt = service.gear_query(
        principal.operator_id,
        aircraft_id=aircraft_id,
        registration=registration,
        aircraft_type=aircraft_type,
        position=position,
        governing_limit=governing_limit,
        min_fatigue_index=min_fatigue_index,
        status=None
        if status is None
        else service.status_condition(
            status,
            coming_due_fatigue_index or settings.dashboard_coming_due_fatigue_index,
            settings.dashboard_coming_due_remaining_cycles
            if coming_due_remaining_cycles is None
            else coming_due_remaining_cycles,
        ),
        sort=sort,
        descending=order == "desc",
    )
    return paginate(session, stmt, page, request, response, GearFatigue, build=service.gear_of)
