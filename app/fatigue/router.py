"""Fatigue endpoints: per component, per aircraft gear position, the fleet summary, FI history (``/v1``)."""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import APIRouter, Query, Request, Response

from app.auth.dependencies import Reader, in_read_session
from app.config import get_settings
from app.fatigue import service
from app.fatigue.schemas import ComponentFatigue, FatigueHistoryPoint, GearFatigue
from app.fields import INT32_MAX, PathId, QueryId, RegistrationFilter, TextFilter
from app.pagination import Page, Pagination, page_response
from app.problems import problem_responses
from app.responses import json_response
from app.vocabulary import GearPositionName

router = APIRouter(prefix="/v1", tags=["fatigue"], responses=problem_responses(401, 403, 404, 422))


@router.get("/components/{component_id}/fatigue", response_model=ComponentFatigue)
async def component_fatigue(component_id: PathId, principal: Reader) -> Response:
    """Fatigue index, D_LG, governing hot spot and plane, remaining flight cycles and certified life of a component."""
    return json_response(await in_read_session(service.component_fatigue, principal.operator_id, component_id))


@router.get("/components/{component_id}/fatigue/history", response_model=Page[FatigueHistoryPoint])
async def fatigue_history(component_id: PathId, principal: Reader, page: Pagination, request: Request) -> Response:
    """The fatigue index after each counted landing, against flight cycles and touchdown time."""
    return await in_read_session(service.history_page, principal.operator_id, component_id, page, request)


@router.get("/aircraft/{aircraft_id}/gears/{position}/fatigue", response_model=GearFatigue)
async def gear_fatigue(aircraft_id: PathId, position: GearPositionName, principal: Reader) -> Response:
    """The component fitted at a gear position now and its fatigue (``component_id`` null when empty)."""
    return json_response(await in_read_session(service.gear_fatigue, principal.operator_id, aircraft_id, position))


@router.get("/fleet/gears", response_model=Page[GearFatigue])
async def fleet_gears(
    principal: Reader,
    page: Pagination,
    request: Request,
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
) -> Response:
    """Every gear of the operator's fleet with its fitted component and fatigue (with the imputed damage of
    cycles without flight data in ``coverage``), for dashboards.

    Sorted by ``sort`` (nulls last, then aircraft and position), filtered by aircraft, registration,
    type, position, governing limit, a minimum fatigue index or status.
    """
    settings = get_settings()
    filters = {
        "aircraft_id": aircraft_id,
        "registration": registration,
        "aircraft_type": aircraft_type,
        "position": position,
        "governing_limit": governing_limit,
        "min_fatigue_index": min_fatigue_index,
    }
    values = {name: value for name, value in filters.items() if value is not None}
    if status is not None:
        values["coming_due_fatigue_index"] = coming_due_fatigue_index or settings.dashboard_coming_due_fatigue_index
        values["coming_due_cycles"] = (
            settings.dashboard_coming_due_remaining_cycles
            if coming_due_remaining_cycles is None
            else coming_due_remaining_cycles
        )
    query = service.gear_page_query(
        frozenset(name for name in service.GEAR_FILTERS if filters[name] is not None),
        min_fatigue_index=min_fatigue_index is not None,
        status=status,
        sort=sort,
        descending=order == "desc",
    )
    values.update(service.fatigue_parameters(principal.operator_id))
    return await in_read_session(page_response, query, values, page, request, service.gear_of)
