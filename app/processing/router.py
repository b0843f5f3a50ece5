"""Processing endpoints: reprocess a flight, recompute fatigue (admin), job status (``/v1``)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path, Response, status

from app.auth.dependencies import Admin, Reader, SessionDep, Uploader
from app.fields import PathId, QueryId
from app.fleet.service import get_component
from app.flights.service import reprocess
from app.problems import problem_responses
from app.processing import service
from app.processing.queue import dispatch_job
from app.processing.schemas import JobAccepted, JobRead, LandingLoads
from app.processing.tables import ProcessingJob

LandingIndex = Annotated[int, Path(ge=0, le=1000, description="Landing of the flight, 0 first.")]

router = APIRouter(prefix="/v1", tags=["processing"], responses=problem_responses(401, 403, 404, 422))


def _accepted(job: ProcessingJob, response: Response, flights_requeued: int = 0) -> JobAccepted:
    status_url = f"/v1/processing-jobs/{job.id}"
    response.headers["Location"] = status_url
    return JobAccepted(job=JobRead.model_validate(job), status_url=status_url, flights_requeued=flights_requeued)


@router.post(
    "/flights/{flight_id}/reprocess",
    status_code=status.HTTP_202_ACCEPTED,
    response_model=JobAccepted,
    responses={200: {"model": JobAccepted, "description": "already queued or running: that job"}},
)
def reprocess_flight(flight_id: PathId, principal: Uploader, session: SessionDep, response: Response) -> JobAccepted:
    """Process a flight again (a failed one after a fix, or any); its observation is reused when cached."""
    flight, job = reprocess(session, principal.operator_id, flight_id)
    if job is None:
        response.status_code = status.HTTP_200_OK
        job = service.flight_job(session, flight.id)
    else:
        dispatch_job(job.id, job.kind)
        session.refresh(job)
    return _accepted(job, response)


@router.post("/admin/recompute", status_code=status.HTTP_202_ACCEPTED, response_model=JobAccepted)
def recompute(principal: Admin, session: SessionDep, response: Response, component_id: QueryId = None) -> JobAccepted:
    """Recompute a component's (``component_id``) or every component's fatigue from the cached
    observations, as a job, under the model version in force. Flights observed only by another
    observer version or aircraft definition are queued for processing again (``flights_requeued``)."""
    if component_id is not None:
        get_component(session, principal.operator_id, component_id)
    job, flight_jobs = service.recompute(session, principal.operator_id, component_id)
    return _accepted(job, response, flights_requeued=len(flight_jobs))


@router.get("/processing-jobs/{job_id}", response_model=JobRead)
def get_job(job_id: PathId, principal: Reader, session: SessionDep) -> JobRead:
    """A processing job: kind, status, attempts, reason if failed."""
    return JobRead.model_validate(service.get_job(session, principal.operator_id, job_id))


@router.get("/flights/{flight_id}/landings/{landing_index}/loads", response_model=LandingLoads)
def landing_loads(
    flight_id: PathId, landing_index: LandingIndex, principal: Reader, session: SessionDep
) -> LandingLoads:
    """The observed axle loads (Fx, Fy, Fz in N; Mx, My, Mz in N·m) of each main gear over one landing, on the
    recording's time base: what the fatigue of that landing was computed from."""
    return service.landing_loads(session, principal.operator_id, flight_id, landing_index)
