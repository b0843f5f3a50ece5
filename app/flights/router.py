"""Flight endpoints: QAR upload for an aircraft, flight status and lists (``/v1``)."""

from __future__ import annotations

import re

from fastapi import APIRouter, Request, Response
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import FileResponse
from sqlalchemy.orm import Session

from app.auth.dependencies import FlightReader, Reader, SessionDep, Uploader
from app.config import Settings, get_settings
from app.db import run_in_session
from app.fields import PathId, QueryId
from app.fleet.service import RegistrationHistory, get_aircraft, registration_history
from app.flights import service
from app.flights.schemas import (
    FlightDetail,
    FlightFileRead,
    FlightRead,
    ProcessingJobRead,
    UploadAccepted,
)
from app.flights.staging import MULTIPART_OVERHEAD_BYTES, stage_upload
from app.pagination import Page, Pagination, paginate
from app.problems import problem_responses
from app.processing.queue import dispatch_job
from app.processing.service import flight_processing
from app.throttle import upload_slot
from app.vocabulary import FlightStatus

router = APIRouter(prefix="/v1", tags=["flights"], responses=problem_responses(401, 403, 404, 422))
#: the upload route reads its own (large) body as a stream: see :class:`app.auth.gate.RequestGate`
UPLOAD_PATH = re.compile(r"/v1/aircraft/[^/]+/flights")

UPLOAD_BODY = {
    "required": True,
    "content": {
        "multipart/form-data": {
            "schema": {
                "type": "object",
                "required": ["file"],
                "properties": {
                    "file": {
                        "type": "string",
                        "format": "binary",
                        "description": "QAR file: FDA-layout HDF5 or gearlife-qar-csv, optionally gzipped.",
                    }
                },
            }
        }
    },
}


@router.post(
    "/aircraft/{aircraft_id}/flights",
    status_code=202,
    response_model=UploadAccepted,
    openapi_extra={"requestBody": UPLOAD_BODY},
    responses={
        200: {"model": UploadAccepted, "description": "file already received: the existing flight"},
        **problem_responses(400, 408, 409, 413, 415, 429, 507),
    },
)
async def upload_flight(
    aircraft_id: PathId, request: Request, response: Response, principal: Uploader
) -> UploadAccepted:
    """Upload a recorded flight (multipart part ``file``), streamed to storage; processing is queued.

    Idempotent by content hash: the same file again answers 200 with the existing flight. No database
    connection is held while the body streams in (short sessions before and after).
    """
    settings = get_settings()
    storage = settings.resolved_storage_dir
    length = request.headers.get("content-length", "")
    declared = max(0, int(length) - MULTIPART_OVERHEAD_BYTES) if length.isdigit() else 0  # the file at least
    registrations = await run_in_threadpool(
        run_in_session, _before_upload, principal.operator_id, aircraft_id, declared, settings
    )
    async with upload_slot(settings.broker_url, principal.key_prefix, settings.max_concurrent_uploads_per_key):
        staged = await stage_upload(
            request.stream(),
            request.headers.get("content-type"),
            length or None,
            service.staging_dir(storage),
            settings.max_upload_bytes,
        )
    try:
        await run_in_threadpool(
            run_in_session, service.check_storage, principal.operator_id, staged.size_bytes, storage, settings, True
        )
    except BaseException:
        staged.path.unlink(missing_ok=True)
        raise
    flight, job = await run_in_threadpool(
        run_in_session,
        service.register_upload,
        principal.operator_id,
        aircraft_id,
        registrations,
        principal.key_id,
        staged,
        settings.resolved_storage_dir,
        service.read_limits(settings),
    )
    if job is not None:
        await run_in_threadpool(dispatch_job, job.id, job.kind)
    else:
        response.status_code = 200
    status_url = f"/v1/flights/{flight.id}"
    response.headers["Location"] = status_url
    return UploadAccepted(flight_id=flight.id, status=flight.status, status_url=status_url, duplicate=job is None)


def _before_upload(
    session: Session, operator_id: int, aircraft_id: int, declared: int, settings: Settings
) -> RegistrationHistory:
    """The aircraft's registrations, once it is known to exist (404) and the declared body fits the quota
    and the disk reserve (507)."""
    registrations = registration_history(session, get_aircraft(session, operator_id, aircraft_id))
    service.check_storage(session, operator_id, declared, settings.resolved_storage_dir, settings, False)
    return registrations


@router.get("/flights", response_model=Page[FlightRead])
def list_flights(
    principal: Reader,
    session: SessionDep,
    page: Pagination,
    request: Request,
    response: Response,
    aircraft_id: QueryId = None,
    status: FlightStatus | None = None,
) -> Page[FlightRead]:
    """The operator's flights, filtered by aircraft or processing status."""
    stmt = service.flight_query(principal.operator_id, aircraft_id, status)
    return paginate(session, stmt, page, request, response, FlightRead)


@router.get("/flights/{flight_id}", response_model=FlightDetail)
def get_flight(flight_id: PathId, principal: FlightReader, session: SessionDep) -> FlightDetail:
    """Processing status of a flight; parameters, sample rates and duration once processed; the
    observer's quality report, landings (peak loads, hard-landing checks) and damage per component.

    The upload's ``status_url``: a key with only the ``upload`` scope reads the flights it uploaded.
    """
    uploaded_by = None if "read" in principal.scopes else principal.key_id
    flight = service.get_flight(session, principal.operator_id, flight_id, uploaded_by)
    flight_file, jobs = service.flight_file_and_jobs(session, flight)
    return FlightDetail(
        **FlightRead.model_validate(flight).model_dump(),
        file=FlightFileRead.model_validate(flight_file),
        jobs=[ProcessingJobRead.model_validate(j) for j in jobs],
        processing=flight_processing(session, flight),
    )


@router.get(
    "/flights/{flight_id}/file",
    response_class=FileResponse,
    responses={200: {"content": {"application/x-hdf5": {}, "text/csv": {}}, "description": "the file as uploaded"}},
)
def download_flight_file(flight_id: PathId, principal: Reader, session: SessionDep) -> FileResponse:
    """The raw flight-data file exactly as uploaded."""
    flight = service.get_flight(session, principal.operator_id, flight_id)
    flight_file, _ = service.flight_file_and_jobs(session, flight)
    return FileResponse(
        get_settings().resolved_storage_dir / flight_file.storage_path,
        media_type=service.MEDIA_TYPE[flight_file.detected_format],
        filename=flight_file.original_filename
        or f"flight-{flight.id}{service.FILE_SUFFIX[flight_file.detected_format]}",
    )
