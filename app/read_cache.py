"""A short per-process cache of the read API's answers, keyed by a data version every committed write bumps.

Dashboards poll the same few views (fleet summary, a gear's fatigue, a log card) from many clients; each answer
costs several queries and a serialisation, while a repeat costs what ``/health/live`` costs. An answer is kept
for ``read_cache_ttl_s`` (default 1 s; at most twice that while its successor is computed, see below) and only
under the data version it was computed at:

- the data version is one Redis counter, read in the same round trip as the rate limit
  (:func:`app.throttle.count_request`), and incremented after every database commit that wrote something (a
  session event, so the worker's damage commits, the API's writes, the CLI's and any other session's count);
  a write is visible to every API process as soon as its commit returns;
- the key and the rate limit are checked before the cache (:class:`app.auth.gate.RequestGate`), and an answer
  is kept per API key (so per tenant and scopes; a key lacking the scope gets its own 403, never kept): tenants
  stay apart, and a revoked key stops at the gate;
- without a version (Redis unreachable) nothing is cached; a write the version did not record (SQL outside a
  session, a bump lost to a Redis outage) or the clock passing a log-card entry dated ahead shows within twice the
  TTL.

Only ``GET`` answers 200 of :data:`CACHED_PATHS` (JSON, not files) are kept, of the newest data version only, at
most ``MAX_ENTRIES`` and ``MAX_KEPT_BYTES`` per process.
Requests for an answer being computed wait for it: one computation per process, not one per client at each TTL's end;
while it is computed, the answer it replaces (same data version) is served for at most one more TTL, so only the
request that computes waits.
"""

from __future__ import annotations

import asyncio
import logging
import re
import time
from collections import OrderedDict
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import redis
from sqlalchemy import event
from sqlalchemy.orm import ORMExecuteState, Session, SessionTransaction, sessionmaker
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app.broker import broker_client
from app.config import Settings, get_settings

#: the Redis counter of committed writes
DATA_VERSION_KEY = "gearlife:data-version"
#: the read views kept: aircraft, components, log cards and their entries, fatigue, fleet summary
CACHED_PATHS = re.compile(
    r"/v1/(aircraft(/\d+(/gears/[^/]+/fatigue)?)?"
    r"|components(/\d+(/log-card|/fatigue(/history)?)?)?"
    r"|log-card-entries(/\d+)?"
    r"|fleet/gears)"
)
MAX_ENTRIES = 1024
#: a larger answer is not kept, bytes
MAX_BODY_BYTES = 1024 * 1024
#: the answers kept by one process, bytes (oldest dropped first)
MAX_KEPT_BYTES = 32 * 1024 * 1024
#: tables no kept answer shows: a write to these alone (a key's last-used time, once a minute per key and process;
#: a worker's heartbeat) leaves the data version, so every kept answer, as it is
UNREAD_TABLES = frozenset({"api_keys", "worker_heartbeats"})
#: the session marker of a transaction that wrote
_WROTE = "gearlife_wrote"
#: the session marker of a read-only request's session (:func:`app.db.run_read`: autocommit, so a write would not
#: wait for a commit): a write through one (flushed or executed by the session) raises
READ_ONLY = "gearlife_read_only"

log = logging.getLogger(__name__)


#: how long a bump may wait for Redis, s: it runs after a commit, before the session gives its connection back
BUMP_TIMEOUT_S = 0.25
#: after a failed bump, bumps are skipped this long, s (a hung Redis would otherwise cost every commit the timeout)
BUMP_BACKOFF_S = 2.0
_bump_skipped_until = 0.0


@lru_cache
def _version_client(url: str) -> redis.Redis:
    return broker_client(url, timeout_s=BUMP_TIMEOUT_S)


def bump_data_version() -> None:
    """Increment the data version (cached answers computed before are not served again), whatever this process's
    own TTL (the readers' TTL decides what they keep). A Redis error is logged, never raised, and bumps are skipped
    for :data:`BUMP_BACKOFF_S`: the write has committed, and the readers' TTL bounds what a lost bump hides."""
    global _bump_skipped_until
    if time.monotonic() < _bump_skipped_until:
        return
    try:
        _version_client(get_settings().broker_url).incr(DATA_VERSION_KEY)
    except (redis.RedisError, OSError):
        _bump_skipped_until = time.monotonic() + BUMP_BACKOFF_S
        log.warning("data version not bumped (cached reads may lag by up to twice their TTL)", exc_info=True)


def track_writes(sessions: sessionmaker[Session]) -> None:
    """Bump the data version after each commit of a session from ``sessions`` that wrote (flushed ORM changes or
    executed an INSERT, UPDATE or DELETE) to a table a kept answer may show (not :data:`UNREAD_TABLES`)."""

    @event.listens_for(sessions, "before_flush")
    def _flushing(session: Session, _context: object, _instances: object) -> None:
        if session.info.get(READ_ONLY) and (session.new or session.dirty or session.deleted):
            raise RuntimeError("a read-only session does not write")

    @event.listens_for(sessions, "after_flush")
    def _flushed(session: Session, _context: object) -> None:
        rows = [*session.new, *session.dirty, *session.deleted]  # still as before the flush
        if not rows or any(getattr(row, "__tablename__", None) not in UNREAD_TABLES for row in rows):
            session.info[_WROTE] = True

    @event.listens_for(sessions, "do_orm_execute")
    def _executed(state: ORMExecuteState) -> None:
        table = getattr(getattr(state.statement, "table", None), "name", None)
        if state.is_insert or state.is_update or state.is_delete:
            if state.session.info.get(READ_ONLY):
                raise RuntimeError("a read-only session does not write")
            if table not in UNREAD_TABLES:
                state.session.info[_WROTE] = True

    @event.listens_for(sessions, "after_commit")
    def _committed(session: Session) -> None:
        if session.info.pop(_WROTE, False):
            bump_data_version()

    @event.listens_for(sessions, "after_transaction_end")
    def _ended(session: Session, transaction: SessionTransaction) -> None:
        if transaction.parent is None:  # rolled back (a commit bumped before this)
            session.info.pop(_WROTE, None)


@dataclass(frozen=True)
class _Answer:
    expires: float
    route: Any
    start: Message
    body: bytes


class ReadCache:
    """ASGI middleware inside :class:`app.auth.gate.RequestGate` (which puts the principal and the data version in
    the scope's state): answers a repeated ``GET`` from the kept answer, keeps new ones."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app
        self.answers: OrderedDict[tuple[Any, ...], _Answer] = OrderedDict()
        #: answers being computed: a request for one waits for it instead of computing it again (at each TTL's
        #: end every client of a popular view would otherwise compute it at once)
        self.pending: dict[tuple[Any, ...], asyncio.Future[_Answer | None]] = {}
        self.settings: Settings | None = None
        #: the newest data version an answer was kept under; answers of older ones can never be served again
        self.version = -1
        self.kept_bytes = 0

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        settings = get_settings()
        if settings is not self.settings:  # answers depend on the configuration (bands on or off): none kept across
            self._drop_all()
            self.settings = settings
        ttl = settings.read_cache_ttl_s
        state = scope.get("state") or {}
        principal = state.get("principal")
        version = state.get("data_version")
        if (
            ttl <= 0
            or scope["type"] != "http"
            or scope["method"] != "GET"
            or principal is None
            or version is None
            or not CACHED_PATHS.fullmatch(scope["path"])
        ):
            await self.app(scope, receive, send)
            return
        key = (principal.key_id, version, scope["path"], scope["query_string"])
        answer = self.answers.get(key)
        now = time.monotonic()
        if answer is not None and answer.expires <= now:
            # past its TTL: served for one more TTL while another request computes its successor, else computed
            answer = answer if key in self.pending and answer.expires + ttl > now else None
        if answer is None and key in self.pending:
            answer = await asyncio.shield(self.pending[key])
        if answer is not None and answer.expires + ttl > time.monotonic():
            scope["route"] = answer.route  # the access log and metrics name the route as for a computed answer
            await send({**answer.start, "headers": list(answer.start["headers"])})  # outer layers add headers
            await send({"type": "http.response.body", "body": answer.body})
            return
        computing = key not in self.pending
        if computing:
            self.pending[key] = asyncio.get_running_loop().create_future()
        answer = None
        try:
            answer = await self._compute(scope, receive, send, time.monotonic() + ttl)
        finally:
            if computing:
                self.pending.pop(key).set_result(answer)  # None: the waiters compute their own
        if answer is not None:
            self._keep(key, version, answer)

    def _drop_all(self) -> None:
        self.answers.clear()
        self.kept_bytes = 0

    def _keep(self, key: tuple[Any, ...], version: int, answer: _Answer) -> None:
        """Keep ``answer`` under ``key``: another data version than the kept answers' drops them all (after a write
        no request asks for those again; after a Redis restart the counter starts anew); then the oldest go until
        at most :data:`MAX_ENTRIES` answers and :data:`MAX_KEPT_BYTES` are kept."""
        if version != self.version:  # a newer one (a write), or an older one (Redis restarted and counts anew)
            self._drop_all()
            self.version = version
        replaced = self.answers.pop(key, None)
        if replaced is not None:
            self.kept_bytes -= len(replaced.body)
        self.answers[key] = answer
        self.kept_bytes += len(answer.body)
        while len(self.answers) > MAX_ENTRIES or self.kept_bytes > MAX_KEPT_BYTES:
            self.kept_bytes -= len(self.answers.popitem(last=False)[1].body)

    async def _compute(self, scope: Scope, receive: Receive, send: Send, expires: float) -> _Answer | None:
        """Answer the request, and give the answer to keep (None: not a 200, or too large)."""
        start: Message | None = None
        chunks: list[bytes] = []
        size = 0

        async def keep(message: Message) -> None:
            nonlocal start, size
            if message["type"] == "http.response.start":
                start = {**message, "headers": list(message["headers"])}
            elif message["type"] == "http.response.body" and start is not None and start["status"] == 200:
                size += len(message.get("body", b""))
                chunks.append(message.get("body", b""))
            await send(message)

        await self.app(scope, receive, keep)
        if start is None or start["status"] != 200 or size > MAX_BODY_BYTES:
            return None
        return _Answer(expires, scope.get("route"), start, b"".join(chunks))
