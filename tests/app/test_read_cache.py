"""The read cache (app/read_cache.py): a repeated read is the kept answer for at most the TTL, a committed write
shows at once, answers stay with their API key, and without the data version nothing is kept. (That the rate limit
counts kept answers too: tests/app/test_upload_limits.py reads one path four times under a limit of three.)"""

from __future__ import annotations

import time

import pytest
from sqlalchemy import select, text, update

AIRCRAFT = {"registration": "D-AGLA", "msn": "1", "aircraft_type": "A320"}
COMPONENT = {"part_number": "201587001", "serial_number": "C1", "life_limit_cycles": 50000}


@pytest.fixture
def component_id(client, tenant) -> int:
    response = client.post("/v1/components", json=COMPONENT, headers=tenant.headers)
    assert response.status_code == 201, response.text
    return int(response.json()["id"])


def rename_outside_any_session(component_id: int, description: str) -> None:
    """A write the data version does not see (SQL on a bare connection, as a manual fix would be)."""
    from app.db import get_engine

    with get_engine().begin() as connection:
        connection.execute(
            text("UPDATE components SET description = :d WHERE id = :id"), {"d": description, "id": component_id}
        )


def description(client, tenant, component_id: int) -> str:
    response = client.get(f"/v1/components/{component_id}", headers=tenant.headers)
    assert response.status_code == 200, response.text
    return str(response.json()["description"])


def test_a_repeated_read_is_the_kept_answer_for_at_most_the_ttl(client, tenant, component_id, reconfigure) -> None:
    reconfigure(read_cache_ttl_s=3)  # long enough for the next steps on a loaded machine
    started = time.monotonic()
    first = client.get(f"/v1/components/{component_id}", headers=tenant.headers)
    rename_outside_any_session(component_id, "renamed")
    kept = client.get(f"/v1/components/{component_id}", headers=tenant.headers)
    assert kept.json()["description"] == "" and kept.content == first.content
    # outer layers still run: a request id of its own, the route in the access log
    assert kept.headers["X-Request-ID"] != first.headers["X-Request-ID"]
    assert kept.headers.get_list("X-Request-ID") == [kept.headers["X-Request-ID"]]
    time.sleep(max(0.0, started + 3.1 - time.monotonic()))
    assert description(client, tenant, component_id) == "renamed"


def test_the_kept_answer_keeps_its_headers_and_the_route_label(client, tenant, reconfigure, caplog) -> None:
    for n in range(3):
        body = {**AIRCRAFT, "registration": f"D-AGL{n}", "msn": str(n)}
        assert client.post("/v1/aircraft", json=body, headers=tenant.headers).status_code == 201
    first, kept = (client.get("/v1/aircraft?limit=2", headers=tenant.headers) for _ in range(2))
    assert kept.headers["Link"] == first.headers["Link"] == '</v1/aircraft?limit=2&offset=2>; rel="next"'
    routes = [r.__dict__.get("route") for r in caplog.records if r.name == "gearlife.access"]
    assert routes[-2:] == ["/v1/aircraft", "/v1/aircraft"]


def test_a_write_committed_in_a_session_shows_at_once(client, tenant, component_id, db_session, reconfigure) -> None:
    from app.fleet.tables import Component

    reconfigure(read_cache_ttl_s=60)
    assert description(client, tenant, component_id) == ""
    db_session.execute(update(Component).where(Component.id == component_id).values(description="by statement"))
    db_session.commit()  # as the worker's damage commit: another process, no request
    assert description(client, tenant, component_id) == "by statement"
    component = db_session.get(Component, component_id)
    component.description = "by the unit of work"
    db_session.commit()
    assert description(client, tenant, component_id) == "by the unit of work"


def test_a_write_through_the_api_shows_at_once(client, tenant, component_id, reconfigure) -> None:
    reconfigure(read_cache_ttl_s=60)
    path = f"/v1/components/{component_id}/log-card"
    assert client.get(path, headers=tenant.headers).json()["entries"] == []
    aircraft = client.post("/v1/aircraft", json=AIRCRAFT, headers=tenant.headers).json()["id"]
    entry = {
        "event": "install",
        "aircraft_id": aircraft,
        "position": "MLG-L",
        "performed_at": "2024-01-01T12:00:00Z",
        "aircraft_cycles": 100,
    }
    assert client.post(path, json=entry, headers=tenant.headers).status_code == 201
    assert [e["event"] for e in client.get(path, headers=tenant.headers).json()["entries"]] == ["install"]


def test_a_kept_answer_stays_with_its_key(client, tenant, other_tenant, tenant_factory, component_id) -> None:
    path = f"/v1/components/{component_id}/fatigue"
    uploader = tenant_factory(("upload",))
    for key in (other_tenant, uploader):  # each key used once before: no write (last-used time) in between below
        assert client.get("/health/live", headers=key.headers).status_code == 200
        client.get("/v1/aircraft", headers=key.headers)
    assert client.get(path, headers=tenant.headers).status_code == 200
    foreign = client.get(path, headers=other_tenant.headers)
    assert foreign.status_code == 404 and foreign.headers["content-type"] == "application/problem+json"
    assert client.get(path, headers=uploader.headers).status_code == 403


def test_a_revoked_key_gets_no_kept_answer(client, tenant, component_id) -> None:
    path = f"/v1/components/{component_id}"
    assert client.get(path, headers=tenant.headers).status_code == 200
    key_id = client.get("/v1/api-keys", headers=tenant.headers).json()["items"][0]["id"]
    assert client.post(f"/v1/api-keys/{key_id}/revoke", headers=tenant.headers).status_code == 200
    refused = client.get(path, headers=tenant.headers)
    assert refused.status_code == 401 and refused.headers["content-type"] == "application/problem+json"


def test_without_the_data_version_nothing_is_kept(client, tenant, component_id, reconfigure, caplog) -> None:
    reconfigure(redis_url="redis://127.0.0.1:1/0", read_cache_ttl_s=60)  # nothing listens on port 1
    assert description(client, tenant, component_id) == ""
    rename_outside_any_session(component_id, "renamed")
    assert description(client, tenant, component_id) == "renamed"
    assert any(r.getMessage().startswith("rate limit not checked") for r in caplog.records)


def test_a_ttl_of_zero_keeps_nothing(client, tenant, component_id, reconfigure) -> None:
    reconfigure(read_cache_ttl_s=0)
    assert description(client, tenant, component_id) == ""
    rename_outside_any_session(component_id, "renamed")
    assert description(client, tenant, component_id) == "renamed"


def test_no_answer_is_kept_across_a_change_of_settings(client, tenant, component_id, reconfigure) -> None:
    reconfigure(read_cache_ttl_s=60)
    assert description(client, tenant, component_id) == ""
    rename_outside_any_session(component_id, "renamed")
    reconfigure(read_cache_ttl_s=60, uncertainty_samples=0)  # answers depend on settings (bands on or off)
    assert description(client, tenant, component_id) == "renamed"


def test_concurrent_reads_of_one_view_compute_it_once(client, tenant, component_id, monkeypatch) -> None:
    from concurrent.futures import ThreadPoolExecutor

    from app.fleet import service

    computed = []
    get_component = service.get_component

    def slow_get_component(*args):
        computed.append(1)
        time.sleep(0.3)  # every request below arrives while the first is computing
        return get_component(*args)

    monkeypatch.setattr(service, "get_component", slow_get_component)
    with ThreadPoolExecutor(5) as pool:
        answers = list(
            pool.map(lambda _: client.get(f"/v1/components/{component_id}", headers=tenant.headers), range(5))
        )
    assert [a.status_code for a in answers] == [200] * 5 and len({a.content for a in answers}) == 1
    assert len(computed) == 1


def test_past_its_ttl_the_answer_is_served_while_its_successor_is_computed(
    client, tenant, component_id, reconfigure, monkeypatch
) -> None:
    import threading
    from concurrent.futures import ThreadPoolExecutor

    from app.fleet import service

    reconfigure(read_cache_ttl_s=3)
    started = time.monotonic()
    assert description(client, tenant, component_id) == ""
    rename_outside_any_session(component_id, "renamed")
    time.sleep(max(0.0, started + 3.1 - time.monotonic()))
    release = threading.Event()
    get_component = service.get_component

    def held_get_component(*args):
        release.wait(10)
        return get_component(*args)

    monkeypatch.setattr(service, "get_component", held_get_component)
    with ThreadPoolExecutor(1) as pool:
        successor = pool.submit(description, client, tenant, component_id)  # computes, held
        time.sleep(0.5)
        assert not successor.done()
        assert description(client, tenant, component_id) == ""  # the expired answer, not waiting for the successor
        release.set()
        assert successor.result(10) == "renamed"
    assert description(client, tenant, component_id) == "renamed"


def test_a_keys_last_use_leaves_the_data_version(client, tenant, component_id, db_session, settings) -> None:
    from app.auth.tables import ApiKey
    from app.broker import broker_client
    from app.db import utcnow
    from app.fleet.tables import Component
    from app.read_cache import DATA_VERSION_KEY

    def version() -> int:
        return int(broker_client(settings.broker_url).get(DATA_VERSION_KEY) or 0)

    before = version()
    db_session.execute(update(ApiKey).where(ApiKey.operator_id == tenant.operator_id).values(last_used_at=utcnow()))
    db_session.commit()  # what the gate writes once a minute per key: no kept answer shows it
    key = db_session.scalars(select(ApiKey).where(ApiKey.operator_id == tenant.operator_id)).first()
    key.last_used_at = utcnow()
    db_session.commit()
    assert version() == before
    db_session.execute(update(Component).where(Component.id == component_id).values(description="x"))
    db_session.commit()
    assert version() == before + 1


def test_a_writer_bumps_the_data_version_whatever_its_own_ttl(component_id, db_session, settings, reconfigure) -> None:
    """The TTL is the readers' setting: a worker or CLI with the cache off in its environment still bumps."""
    from app.broker import broker_client
    from app.fleet.tables import Component
    from app.read_cache import DATA_VERSION_KEY

    before = int(broker_client(settings.broker_url).get(DATA_VERSION_KEY) or 0)
    reconfigure(read_cache_ttl_s=0)
    db_session.execute(update(Component).where(Component.id == component_id).values(description="x"))
    db_session.commit()
    assert int(broker_client(settings.broker_url).get(DATA_VERSION_KEY) or 0) == before + 1


def test_a_hung_redis_costs_one_commit_the_bump_timeout(component_id, db_session, reconfigure, monkeypatch) -> None:
    """A Redis that accepts and never answers: the first commit waits the bump's short timeout, the next ones skip
    the bump (back-off) instead of holding their database connection for the client's 2 s each (counted, not
    timed: a loaded machine's commit may take longer than a bound would allow)."""
    import socket

    from app import read_cache
    from app.fleet.tables import Component

    monkeypatch.setattr(read_cache, "_bump_skipped_until", 0.0)
    asked = []
    version_client = read_cache._version_client
    monkeypatch.setattr(read_cache, "_version_client", lambda url: asked.append(url) or version_client(url))
    with socket.socket() as silent:
        silent.bind(("127.0.0.1", 0))
        silent.listen(8)  # connections complete in the backlog; nothing is ever read or answered
        reconfigure(redis_url=f"redis://127.0.0.1:{silent.getsockname()[1]}/0")
        took = []
        for description in ("a", "b", "c"):
            db_session.execute(update(Component).where(Component.id == component_id).values(description=description))
            start = time.monotonic()
            db_session.commit()
            took.append(time.monotonic() - start)
    assert took[0] < 1.0, took  # the bump's own timeout, not the client's 2 s
    assert len(asked) == 1  # the next commits skipped the bump (back-off): no wait at all, whatever the load


def test_answers_of_a_superseded_data_version_are_not_kept_and_the_bytes_are_bounded(monkeypatch) -> None:
    """Only answers of the newest data version are kept (an older one is never asked for again), within
    MAX_KEPT_BYTES."""
    import asyncio
    from types import SimpleNamespace

    from app import read_cache

    async def view(scope, receive, send) -> None:
        await send({"type": "http.response.start", "status": 200, "headers": []})
        await send({"type": "http.response.body", "body": b"x" * 1000})

    async def get(cache: read_cache.ReadCache, path: str, version: int) -> None:
        state = {"principal": SimpleNamespace(key_id=1), "data_version": version}
        scope = {"type": "http", "method": "GET", "path": path, "query_string": b"", "state": state}

        async def ignore(message) -> None:
            pass

        await cache(scope, ignore, ignore)

    async def scenario() -> read_cache.ReadCache:
        cache = read_cache.ReadCache(view)
        for i in range(10):
            await get(cache, f"/v1/components/{i}", 1)
        assert len(cache.answers) == 10 and cache.kept_bytes == 10_000
        await get(cache, "/v1/components/0", 2)  # a write happened: the version-1 answers are dead
        assert len(cache.answers) == 1 and cache.kept_bytes == 1000
        await get(cache, "/v1/components/1", 1)  # an older version again (Redis restarted, counting anew): kept
        assert list(cache.answers) == [(1, 1, "/v1/components/1", b"")]
        await get(cache, "/v1/components/0", 2)
        monkeypatch.setattr(read_cache, "MAX_KEPT_BYTES", 3500)
        for i in range(10):
            await get(cache, f"/v1/components/{i}", 2)
        assert sorted(cache.answers) == [(1, 2, f"/v1/components/{i}", b"") for i in (7, 8, 9)]
        assert cache.kept_bytes == 3000
        return cache

    asyncio.run(scenario())
