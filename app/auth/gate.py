"""ASGI middleware in front of the routes: on ``/v1`` the API key is checked before a single body byte
is read, and every request body is bounded in size and in how slowly it may arrive.

Streaming routes (the QAR upload) get the paced body as a stream and bound its size themselves;
every other body is read here, at most ``max_json_body_bytes``, and replayed to the route.
"""

from __future__ import annotations

import asyncio
import logging
import re
import time

from sqlalchemy.exc import SQLAlchemyError
from starlette.concurrency import run_in_threadpool
from starlette.datastructures import Headers
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.auth.service import Principal, hash_key, principal_for, recent_keys, remembered_principal
from app.config import Settings, get_settings
from app.problems import Problem, problem_response
from app.read_cache import DATA_VERSION_KEY
from app.throttle import count_request

API_PREFIX = "/v1/"

log = logging.getLogger(__name__)


def unauthorized(detail: str, header: str) -> Problem:
    """The 401 problem, with the challenge naming the key header."""
    return Problem(
        401, "Unauthorized", detail, "unauthorized", headers={"WWW-Authenticate": f'ApiKey header="{header}"'}
    )


def body_too_large(limit: int) -> Problem:
    return Problem(
        413, "Content Too Large", f"the request body exceeds {limit} bytes", "body-too-large", max_body_bytes=limit
    )


class PacedReceive:
    """``receive`` that refuses a body stalling for ``idle_timeout`` seconds or, once that long has
    passed, arriving slower than ``min_rate`` bytes/s on average (408 problem). After the last body
    chunk messages pass untouched (a response waiting for the client's disconnect is not timed)."""

    def __init__(self, receive: Receive, idle_timeout: float, min_rate: float) -> None:
        self.receive, self.idle_timeout, self.min_rate = receive, idle_timeout, min_rate
        self.started = time.monotonic()
        self.received = 0
        self.complete = False

    def _timeout(self, detail: str) -> Problem:
        return Problem(408, "Request Timeout", detail, "body-timeout", headers={"Connection": "close"})

    async def __call__(self) -> Message:
        if self.complete:
            return await self.receive()
        try:
            message = await asyncio.wait_for(self.receive(), self.idle_timeout)
        except TimeoutError:
            raise self._timeout(f"no request body data for {self.idle_timeout:g} s") from None
        if message["type"] != "http.request":
            return message
        self.received += len(message.get("body", b""))
        self.complete = not message.get("more_body", False)
        elapsed = time.monotonic() - self.started
        if not self.complete and elapsed > self.idle_timeout and self.received < self.min_rate * elapsed:
            raise self._timeout(f"the request body arrives slower than {self.min_rate:g} bytes/s")
        return message


async def read_body(receive: Receive, limit: int) -> bytes:
    """The whole request body from ``receive``, refusing more than ``limit`` bytes (413)."""
    chunks, size = [], 0
    while True:
        message = await receive()
        if message["type"] != "http.request":
            raise Problem(400, "Bad Request", "the client went away before the body was complete", "incomplete-body")
        chunk = message.get("body", b"")
        size += len(chunk)
        if size > limit:
            raise body_too_large(limit)
        chunks.append(chunk)
        if not message.get("more_body", False):
            return b"".join(chunks)


def replay(body: bytes, receive: Receive) -> Receive:
    """``receive`` that hands out ``body`` once, then defers to the real one (disconnect notices)."""
    sent = False

    async def replayed() -> Message:
        nonlocal sent
        if sent:
            return await receive()
        sent = True
        return {"type": "http.request", "body": body, "more_body": False}

    return replayed


class RequestGate:
    """The middleware. ``streaming_paths`` (a regex on the path) are POST routes that read their own body."""

    def __init__(self, app: ASGIApp, streaming_paths: re.Pattern[str]) -> None:
        self.app = app
        self.streaming_paths = streaming_paths
        #: key look-ups under way, by the key's digest and the keys forgotten (revoked) when each began
        self.lookups: dict[tuple[str, int], asyncio.Future[Principal | None]] = {}

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        settings = get_settings()
        headers = Headers(scope=scope)
        try:
            if scope["path"].startswith(API_PREFIX):
                await self._authenticate(headers, settings, scope.setdefault("state", {}))
            paced = PacedReceive(receive, settings.body_idle_timeout_s, settings.body_min_rate_bytes_per_s)
            if scope["method"] == "POST" and self.streaming_paths.fullmatch(scope["path"]):
                await self.app(scope, paced, send)
                return
            length = headers.get("content-length", "")
            if length.isdigit() and int(length) > settings.max_json_body_bytes:
                raise body_too_large(settings.max_json_body_bytes)
            body = await read_body(paced, settings.max_json_body_bytes)
        except Problem as problem:
            response = problem_response(
                problem.status,
                problem.title,
                problem.detail,
                problem.type_,
                instance=scope["path"],
                headers=problem.headers,
                **problem.extensions,
            )
            await response(scope, receive, send)
            return
        await self.app(scope, replay(body, receive), send)

    async def _authenticate(self, headers: Headers, settings: Settings, state: dict[str, object]) -> None:
        """Put the key's principal in ``state`` (and the data version the read cache keys answers by), or raise."""
        header = settings.api_key_header
        presented = headers.get(header)
        if not presented:
            raise unauthorized(f"send an API key in the {header} header", header)
        try:
            principal = remembered_principal(presented) or await self._look_up(presented)
        except SQLAlchemyError:
            log.warning("API key check: database unreachable", exc_info=True)
            raise Problem(
                503, "Service Unavailable", "the database is unreachable", "not-ready", headers={"Retry-After": "5"}
            ) from None
        if principal is None:
            raise unauthorized("unknown, revoked or expired API key", header)
        retry_after, state["data_version"] = await count_request(
            settings.broker_url,
            principal.key_prefix,
            settings.rate_limit_per_minute,
            DATA_VERSION_KEY if settings.read_cache_ttl_s > 0 else None,
        )
        if retry_after is not None:
            raise Problem(
                429,
                "Too Many Requests",
                f"this API key made more than {settings.rate_limit_per_minute} requests this minute",
                "rate-limited",
                headers={"Retry-After": str(retry_after)},
                rate_limit_per_minute=settings.rate_limit_per_minute,
            )
        state["principal"] = principal

    async def _look_up(self, presented: str) -> Principal | None:
        """:func:`principal_for` in a thread, once per key at a time: the requests that arrive while it runs wait for
        it (when a remembered key expires, every client of that key would otherwise look it up at once)."""
        # keyed by the forgets so far too: a request that arrives after a revocation does not join a look-up that
        # may have read the key before it
        key = (hash_key(presented), recent_keys.forgotten)
        lookup = self.lookups.get(key)
        if lookup is None:
            lookup = asyncio.ensure_future(run_in_threadpool(principal_for, presented))
            self.lookups[key] = lookup
            lookup.add_done_callback(lambda _: self.lookups.pop(key, None))
        return await asyncio.shield(lookup)


def principal_of(scope: Scope) -> Principal | None:
    """The principal the gate authenticated for this request, if any."""
    return scope.get("state", {}).get("principal")
