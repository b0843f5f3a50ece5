"""FastAPI dependencies: the calling operator, authenticated by :mod:`app.auth.gate`, with a required scope."""

from __future__ import annotations

from collections.abc import Awaitable, Callable
from typing import Annotated

from fastapi import Depends, Request
from sqlalchemy.orm import Session

from app.auth.gate import principal_of, unauthorized
from app.auth.service import Principal
from app.config import get_settings
from app.db import get_session
from app.problems import Problem

#: the request's session: closed as soon as the route function returns (before the response is serialised), and
#: at most ``db_pool_size`` at once per process (a request waits for one without holding a thread), so requests
#: never queue on the connection pool while holding its connections
SessionDep = Annotated[Session, Depends(get_session, scope="function", max_concurrency=get_settings().db_pool_size)]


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
