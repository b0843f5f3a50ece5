"""``/v1/api-keys``: an admin key lists, creates, revokes and rotates its operator's keys, and only those."""

from __future__ import annotations

import time
from datetime import UTC, datetime, timedelta


def test_key_life_cycle_through_the_api(client, tenant, other_tenant) -> None:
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


def test_an_expired_key_is_refused(client, tenant) -> None:
    soon = datetime.now(UTC) + timedelta(seconds=3)  # time enough for the first use on a loaded machine
    body = {"scopes": ["read"], "expires_at": soon.isoformat()}
    made = client.post("/v1/api-keys", json=body, headers=tenant.headers).json()
    assert client.get("/v1/aircraft", headers={tenant.header: made["key"]}).status_code == 200
    time.sleep(max(0.0, (soon - datetime.now(UTC)).total_seconds()) + 0.2)
    assert client.get("/v1/aircraft", headers={tenant.header: made["key"]}).status_code == 401
    assert client.get(f"/v1/api-keys/{made['id']}", headers=tenant.headers).json()["status"] == "expired"


def test_key_management_needs_the_admin_scope(client, tenant_factory) -> None:
    reader = tenant_factory(("read", "upload"))
    assert client.get("/v1/api-keys", headers=reader.headers).status_code == 403
    assert client.post("/v1/api-keys", json={"scopes": ["admin"]}, headers=reader.headers).status_code == 403


def test_a_burst_of_requests_looks_the_key_up_once(client, tenant, monkeypatch) -> None:
    from sqlalchemy import event

    from app.auth import service
    from app.db import get_engine

    # remembered longer than the burst takes on a loaded machine (five requests can outlast the 2 s there)
    monkeypatch.setattr(service, "PRINCIPAL_CACHE", timedelta(minutes=1))
    statements: list[str] = []
    event.listen(get_engine(), "before_cursor_execute", lambda _c, _cur, sql, *_: statements.append(sql))
    assert all(client.get("/v1/aircraft", headers=tenant.headers).status_code == 200 for _ in range(5))
    assert sum("FROM api_keys" in sql for sql in statements) == 1


def held_look_up(client, tenant, monkeypatch):
    """The tenant's key forgotten by this process and its next look-up held once it has read the key (still
    active): the key's id, the event set when read, the event that releases it, and the real ``authenticate``."""
    import threading

    from app.auth import service

    key_id = client.get("/v1/api-keys", headers=tenant.headers).json()["items"][0]["id"]
    service.recent_keys.forget(service.hash_key(tenant.key))  # not remembered: the next request looks it up
    read, release = threading.Event(), threading.Event()
    authenticate = service.authenticate

    def slow_authenticate(session, presented):
        key = authenticate(session, presented)  # still active when read
        read.set()
        release.wait(10)
        return key

    monkeypatch.setattr(service, "authenticate", slow_authenticate)
    return key_id, read, release, authenticate


def test_a_key_revoked_while_a_look_up_of_it_is_in_flight_is_refused_at_once(client, tenant, monkeypatch) -> None:
    """The look-up read the key before the revocation and finished after it: it must not remember the key, or
    this process accepts the revoked key (and serves it kept answers) for up to ``PRINCIPAL_CACHE``."""
    import threading

    from app.auth import service

    key_id, read, release, authenticate = held_look_up(client, tenant, monkeypatch)
    in_flight = threading.Thread(target=client.get, args=("/v1/aircraft",), kwargs={"headers": tenant.headers})
    in_flight.start()
    assert read.wait(10)
    with service.get_sessionmaker()() as session:  # revoked in this process meanwhile
        service.revoke_api_key(session, tenant.operator_id, key_id)
    release.set()
    in_flight.join(10)
    monkeypatch.setattr(service, "authenticate", authenticate)
    refused = client.get("/v1/aircraft", headers=tenant.headers)
    assert refused.status_code == 401 and refused.headers["content-type"] == "application/problem+json"


def test_a_request_sent_after_a_revocation_does_not_join_an_older_look_up_of_the_key(
    client, tenant, monkeypatch
) -> None:
    """Concurrent requests of a key share one look-up (the gate), but not one begun before the key was revoked in
    this process: it may have read the key as active."""
    import threading

    from app.auth import service

    key_id, read, release, authenticate = held_look_up(client, tenant, monkeypatch)
    first = threading.Thread(target=client.get, args=("/v1/aircraft",), kwargs={"headers": tenant.headers})
    first.start()
    assert read.wait(10)
    with service.get_sessionmaker()() as session:
        service.revoke_api_key(session, tenant.operator_id, key_id)
    answers = []
    second = threading.Thread(target=lambda: answers.append(client.get("/v1/aircraft", headers=tenant.headers)))
    second.start()  # sent once the revocation has returned, while the older look-up is still held
    second.join(1.0)
    release.set()
    first.join(10)
    second.join(10)
    assert answers[0].status_code == 401 and answers[0].headers["content-type"] == "application/problem+json"


def test_a_key_rotated_without_grace_is_refused_at_once_though_looked_up_while_rotating(
    client, tenant, monkeypatch
) -> None:
    """A look-up of the old key that runs between the rotation's forget and its commit reads the key as still
    active: the rotation must forget it after committing, or this process accepts the revoked key for up to
    ``PRINCIPAL_CACHE``."""
    import threading

    from app.auth import service

    key_id = client.get("/v1/api-keys", headers=tenant.headers).json()["items"][0]["id"]
    create_api_key = service.create_api_key

    def create_while_a_request_looks_the_old_key_up(session, *args, **kwargs):
        service.recent_keys.forget(service.hash_key(tenant.key))  # not remembered: the look-up reads the database
        looked_up = threading.Thread(target=service.principal_for, args=(tenant.key,))
        looked_up.start()  # another request's look-up, in a connection of its own: the revocation is not committed
        looked_up.join(10)
        return create_api_key(session, *args, **kwargs)

    monkeypatch.setattr(service, "create_api_key", create_while_a_request_looks_the_old_key_up)
    with service.get_sessionmaker()() as session:
        service.rotate_api_key(session, tenant.operator_id, key_id)
    refused = client.get("/v1/aircraft", headers=tenant.headers)
    assert refused.status_code == 401 and refused.headers["content-type"] == "application/problem+json"
