"""Per-key request rate limits and concurrent-upload caps, counted in Redis so every API process
shares them. Pipelines (a request's count in one round trip, with the read cache's data version) and plain
transactions (MULTI/EXEC, the upload slots), no Lua, on redis-py's asyncio client: a check never blocks the event
loop. If Redis cannot be reached the limits are not applied (logged): the broker's
outage must not take the read API down with it.
"""

from __future__ import annotations

import logging
import secrets
import time
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

import redis
import redis.asyncio
from anyio.lowlevel import RunVar

from app.broker import broker_client
from app.problems import Problem

PREFIX = "gearlife:throttle"
#: an upload slot not released (API process killed mid-upload) is forgotten after this long
UPLOAD_SLOT_TTL_S = 6 * 3600

log = logging.getLogger(__name__)

#: one asyncio client (connection pool) per broker URL and event loop
_clients: RunVar[dict[str, redis.asyncio.Redis]] = RunVar("gearlife_throttle_clients")


def _client(url: str) -> redis.asyncio.Redis:
    clients = _clients.get(None)
    if clients is None:
        clients = {}
        _clients.set(clients)
    if url not in clients:
        clients[url] = broker_client(url, redis.asyncio.Redis)
    return clients[url]


async def close_clients() -> None:
    """Close this event loop's clients (at application shutdown)."""
    clients = _clients.get(None) or {}
    for client in clients.values():
        await client.aclose()
    clients.clear()


async def count_request(
    url: str, key: str, limit: int, version_key: str | None = None, window_s: int = 60
) -> tuple[int | None, int | None]:
    """Count one request of API key ``key`` (its prefix) in the current fixed window, and read the counter at
    ``version_key`` in the same round trip. Returns the seconds until the next window when the key has already
    made ``limit`` requests in it (None when within the limit or limits are off), and the counter's value (None
    when not asked for or Redis is unreachable; 0 before its first increment)."""
    if limit <= 0 and version_key is None:
        return None, None
    now = time.time()
    window = int(now // window_s)
    counter = f"{PREFIX}:rate:{key}:{window}"
    try:
        pipe = _client(url).pipeline(transaction=False)  # one write, one round trip; MULTI/EXEC cost two replies more
        if limit > 0:
            pipe.incr(counter)
            pipe.expire(counter, 2 * window_s)
        if version_key is not None:
            pipe.get(version_key)
        replies = await pipe.execute()
    except redis.RedisError:
        log.warning("rate limit not checked: broker unreachable", exc_info=True)
        return None, None
    version = int(replies[-1] or 0) if version_key is not None else None
    if limit > 0 and replies[0] > limit:
        return max(1, int((window + 1) * window_s - now + 0.999)), version
    return None, version


@asynccontextmanager
async def upload_slot(url: str, key: str, cap: int) -> AsyncIterator[None]:
    """Hold one of ``cap`` concurrent upload slots of API key ``key`` (its prefix) for the block (429 if all taken)."""
    slots = f"{PREFIX}:uploads:{key}"
    token = secrets.token_hex(8)
    client = _client(url)
    try:
        now = time.time()
        pipe = client.pipeline(transaction=True)
        pipe.zremrangebyscore(slots, "-inf", now)
        pipe.zadd(slots, {token: now + UPLOAD_SLOT_TTL_S})
        pipe.expire(slots, UPLOAD_SLOT_TTL_S)
        pipe.zcard(slots)
        held = (await pipe.execute())[-1]
    except redis.RedisError:
        log.warning("upload cap not checked: broker unreachable", exc_info=True)
        yield
        return
    try:
        if held > cap:
            raise Problem(
                429,
                "Too Many Requests",
                f"this API key already has {cap} uploads in progress",
                "too-many-uploads",
                headers={"Retry-After": "5"},
                max_concurrent_uploads=cap,
            )
        yield
    finally:
        try:
            await client.zrem(slots, token)
        except redis.RedisError:
            log.warning("upload slot not released (expires in %d s)", UPLOAD_SLOT_TTL_S, exc_info=True)
