"""``/v1/api-keys``: an admin key lists, creates, revokes and rotates its operator's keys, and only those."""

from __future__ import annotations

import time
from datetime import UTC, datetime, timedelta


def test_key_life_cycle_through_the_api(client, tenant, other_tenant) -> None:  # type: ignore[no-untyped-def]
    h = tenant.header
    made = client.post("/v1/api-keys", json={"scopes": ["upload"], "label": "integration"}, headers=tenant.headers)
    assert made.status_code == 201 and made.json()["key"].startswith("gl_")
    new_key = made.json()
    assert client.get("/v1/flights/1", headers={h: new_key["key"]}).status_code == 404  # authenticates
    listed = client.get("/v1/api-keys", headers=tenant.headers).json()
    assert [k["label"] for k in listed["items"]] == ["test", "integration"]
    assert all("key" not in k and "key_hash" not in k for k in listed["items"])
    assert listed["items"][0]["last_used_at"] is not None and listed["items"][0]["status"] == "active"

    rotated = client.post(f"/v1/api-keys/{new_key['id']}/rotate", json={}, headers=tenant.headers)
    assert rotated.status_code == 201 and rotated.json()["scopes"] == ["upload"]
    assert client.get("/v1/flights/1", headers={h: new_key["key"]}).status_code == 401  # no grace: revoked
    assert client.get("/v1/flights/1", headers={h: rotated.json()["key"]}).status_code == 404
    assert client.get(f"/v1/api-keys/{new_key['id']}", headers=tenant.headers).json()["status"] == "revoked"
    assert client.post(f"/v1/api-keys/{new_key['id']}/rotate", json={}, headers=tenant.headers).status_code == 409

    revoked = client.post(f"/v1/api-keys/{rotated.json()['id']}/revoke", headers=tenant.headers)
    assert revoked.status_code == 200 and revoked.json()["status"] == "revoked"
    assert client.get("/v1/flights/1", headers={h: rotated.json()["key"]}).status_code == 401

    # another operator's keys are invisible and untouchable
    assert client.get(f"/v1/api-keys/{new_key['id']}", headers=other_tenant.headers).status_code == 404
    assert client.post(f"/v1/api-keys/{rotated.json()['id']}/revoke", headers=other_tenant.headers).status_code == 404
    assert len(client.get("/v1/api-keys", headers=other_tenant.headers).json()["items"]) == 1


def test_an_expired_key_is_refused(client, tenant) -> None:  # type: ignore[no-untyped-def]
    soon = datetime.now(UTC) + timedelta(seconds=3)  # time enough for the first use on a loaded machine
    body = {"scopes": ["read"], "expires_at": soon.isoformat()}
    made = client.post("/v1/api-keys", json=body, headers=tenant.headers).json()
    assert client.get("/v1/aircraft", headers={tenant.header: made["key"]}).status_code == 200
    time.sleep(max(0.0, (soon - datetime.now(UTC)).total_seconds()) + 0.2)
    assert client.get("/v1/aircraft", headers={tenant.header: made["key"]}).status_code == 401
    assert client.get(f"/v1/api-keys/{made['id']}", headers=tenant.headers).json()["status"] == "expired"


def test_key_management_needs_the_admin_scope(client, tenant_factory) -> None:  # type: ignore[no-untyped-def]
    reader = tenant_factory(("read", "upload"))
    assert client.get("/v1/api-keys", headers=reader.headers).status_code == 403
    assert client.post("/v1/api-keys", json={"scopes": ["admin"]}, headers=reader.headers).status_code == 403


def test_a_burst_of_requests_looks_the_key_up_once(client, tenant) -> None:  # type: ignore[no-untyped-def]
    from sqlalchemy import event

    from app.db import get_engine

    statements: list[str] = []
    event.listen(get_engine(), "before_cursor_execute", lambda _c, _cur, sql, *_: statements.append(sql))
    assert all(client.get("/v1/aircraft", headers=tenant.headers).status_code == 200 for _ in range(5))
    assert sum("FROM api_keys" in sql for sql in statements) == 1
