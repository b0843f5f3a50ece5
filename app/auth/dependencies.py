"""FastAPI dependencies: the calling operator, authenticated by :mod:`app.auth.gate`, with a required scope."""

from __future__ import annotations

from collections.abc import AsyncIterator, Awaitable, Callable, Iterator
from typing import Annotated, TypeVar

import anyio
from anyio.lowlevel import RunVar
from fastapi import Depends, Request
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

from app.auth.gate import principal_of, unauthorized
from app.auth.service import Principal
from app.config import get_settings
from app.db import get_session, run_read
from app.problems import Problem

T = TypeVar("T")

_session_slots: RunVar[anyio.Semaphore] = RunVar("gearlife_session_slots")


def session_slots() -> anyio.Semaphore:
    """The event loop's ``db_pool_size`` session slots: a request holds one while it holds a session, and waits for
    one without holding a thread, so requests never queue on the connection pool while holding its connections."""
    try:
        return _session_slots.get()
    except LookupError:
        slots = anyio.Semaphore(get_settings().db_pool_size)
        _session_slots.set(slots)
        return slots


async def _session_slot() -> AsyncIterator[None]:
    async with session_slots():
        yield


def _slotted_session(_slot: Annotated[None, Depends(_session_slot, scope="function")]) -> Iterator[Session]:
    yield from get_session()


#: the request's session, in a session slot: closed as soon as the route function returns (before the response is
#: serialised); opening and closing it cost a thread hop each, besides the route's (see :func:`in_read_session`)
SessionDep = Annotated[Session, Depends(_slotted_session, scope="function")]


async def in_read_session(function: Callable[..., T], *args: object) -> T:
    """``function(session, *args)`` of a read route (no writes: :func:`app.db.run_read`, autocommit on PostgreSQL)
    in one worker thread with a session of its own, opened and closed there, in a session slot as
    :data:`SessionDep` takes: for a read route that is a coroutine, one thread hop instead of three."""
    async with session_slots():
        return await run_in_threadpool(run_read, function, *args)


def require_scope(*scopes: str) -> Callable[..., Awaitable[Principal]]:
    """Dependency factory: the gate's principal (401 without one), holding one of ``scopes`` (403). A coroutine
    (no I/O), so it runs on the event loop instead of costing a thread hop per request."""

    async def dependency(request: Request) -> Principal:
        principal = principal_of(request.scope)
        if principal is None:
            raise unauthorized("send an API key", get_settings().api_key_header)
        if principal.scopes.isdisjoint(scopes):
            wanted = " or ".join(repr(s) for s in scopes)
            raise Problem(
                403,
                "Forbidden",
                f"this API key lacks the {wanted} scope",
                "insufficient-scope",
                required_scope=scopes[0],
            )
        return principal

    return dependency


Reader = Annotated[Principal, Depends(require_scope("read"))]
Uploader = Annotated[Principal, Depends(require_scope("upload"))]
Admin = Annotated[Principal, Depends(require_scope("admin"))]
#: a key that may read flights: ``read`` (all of the operator's) or ``upload`` (the ones it uploaded)
FlightReader = Annotated[Principal, Depends(require_scope("read", "upload"))]
