"""The database pool under load: requests beyond the pool wait for a connection without holding one, and a
request that gets none in time is a 503 problem, never a 500."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor


def test_fifty_concurrent_clients_are_all_answered(client, tenant, settings) -> None:
    assert settings.db_pool_size < 50  # more clients than connections (and than the pool and its overflow)
    for n in range(3):
        client.post(
            "/v1/aircraft",
            json={"registration": f"D-ABC{n}", "msn": str(n), "aircraft_type": "A320"},
            headers=tenant.headers,
        ).raise_for_status()
    paths = ["/v1/fleet/gears", "/v1/aircraft", "/health/live"] * 100
    with ThreadPoolExecutor(50) as pool:
        statuses = list(pool.map(lambda path: client.get(path, headers=tenant.headers).status_code, paths))
    assert statuses == [200] * len(paths)


def test_no_connection_in_time_is_a_503_problem(client, tenant, reconfigure, caplog) -> None:
    from app.db import get_engine

    reconfigure(db_pool_size=1, db_pool_timeout_s=0.2)
    assert client.get("/v1/aircraft", headers=tenant.headers).status_code == 200  # the key is remembered now
    held = [get_engine().connect() for _ in range(2)]  # the pool's one connection and its one overflow
    try:
        refused = client.get("/v1/components", headers=tenant.headers)  # not read before: no kept answer
    finally:
        for connection in held:
            connection.close()
    assert refused.status_code == 503 and refused.headers["content-type"] == "application/problem+json"
    assert refused.json()["type"].endswith("/database-unavailable") and refused.headers["Retry-After"] == "2"
    assert "pool" not in refused.text.lower()  # nothing internal
    logged = [r for r in caplog.records if r.getMessage().startswith("database busy or unreachable")]
    assert logged and "QueuePool limit" in str(logged[-1].exc_info[1])  # the log keeps the cause
    assert client.get("/v1/aircraft", headers=tenant.headers).status_code == 200
