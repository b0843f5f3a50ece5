"""Per-key request rate limits and concurrent-upload caps, counted in Redis so every API process
shares them. Plain transactions (MULTI/EXEC), no Lua, on redis-py's asyncio client: a check never
blocks the event loop. If Redis cannot be reached the limits are not applied (logged): the broker's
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


async def over_rate(url: str, key: str, limit: int, window_s: int = 60) -> int | None:
    """Count one request of API key ``key`` (its prefix) in the current fixed window; seconds until the next window when
    the key has already made ``limit`` requests in it (None when within the limit or limits are off)."""
    if limit <= 0:
        return None
    now = time.time()
    window = int(now // window_s)
    counter = f"{PREFIX}:rate:{key}:{window}"
    try:
        pipe = _client(url).pipeline(transaction=True)
        pipe.incr(counter)
        pipe.expire(counter, 2 * window_s)
        count = (await pipe.execute())[0]
    except redis.RedisError:
        log.warning("rate limit not checked: broker unreachable", exc_info=True)
        return None
    return max(1, int((window + 1) * window_s - now + 0.999)) if count > limit else None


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
