"""The request gate: the API key is checked before any body byte is read, bodies are bounded in size
and pace, and an upload streams without holding a database connection."""

from __future__ import annotations

import asyncio
import json
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

import pytest

from tests.e2e.helpers import qar_file

AIRCRAFT = {"registration": "D-AGLA", "msn": "1", "aircraft_type": "A320"}
Receive = Callable[[], Awaitable[dict[str, Any]]]


async def call(app, method: str, path: str, headers: dict[str, str], receive: Receive) -> tuple[int, dict[str, Any]]:
    """Drive the ASGI app directly with ``receive``; returns the status and the JSON body."""
    scope = {
        "type": "http",
        "asgi": {"version": "3.0"},
        "http_version": "1.1",
        "method": method,
        "scheme": "http",
        "path": path,
        "raw_path": path.encode(),
        "query_string": b"",
        "root_path": "",
        "headers": [(k.lower().encode(), v.encode()) for k, v in headers.items()],
        "client": ("127.0.0.1", 1234),
        "server": ("127.0.0.1", 8000),
    }
    sent: list[dict[str, Any]] = []

    async def send(message: dict[str, Any]) -> None:
        sent.append(message)

    await asyncio.wait_for(app(scope, receive, send), timeout=20)
    body = b"".join(m.get("body", b"") for m in sent if m["type"] == "http.response.body")
    return sent[0]["status"], json.loads(body) if body else {}


def chunks(*parts: bytes, then_stall: bool = False, on_read: Callable[[int], None] | None = None) -> Receive:
    """A ``receive`` handing out ``parts`` (the last one closes the body unless ``then_stall``), then
    stalling forever; ``on_read(n)`` is called before the n-th read."""
    reads = 0

    async def receive() -> dict[str, Any]:
        nonlocal reads
        if on_read:
            on_read(reads)
        reads += 1
        if reads <= len(parts):
            last = reads == len(parts) and not then_stall
            return {"type": "http.request", "body": parts[reads - 1], "more_body": not last}
        await asyncio.sleep(3600)
        raise AssertionError("unreachable")

    return receive


@pytest.fixture
def app(settings):
    from app.main import create_app

    return create_app()


def test_no_body_byte_is_read_before_the_key_is_checked(app, tenant) -> None:
    async def receive() -> dict[str, Any]:
        raise AssertionError("the body was read before authentication")

    json_headers = {"content-type": "application/json", "content-length": "10000000"}
    assert asyncio.run(call(app, "POST", "/v1/aircraft", json_headers, receive))[0] == 401
    bad_key = {**json_headers, tenant.header: "gl_nope_nope"}
    assert asyncio.run(call(app, "POST", "/v1/aircraft", bad_key, receive))[0] == 401
    upload = {"content-type": "multipart/form-data; boundary=x"}
    assert asyncio.run(call(app, "POST", "/v1/aircraft/1/flights", upload, receive))[0] == 401


def test_json_body_size_is_bounded(client, tenant, reconfigure) -> None:
    reconfigure(max_json_body_bytes=1000)
    padded = {**AIRCRAFT, "msn": "1" + " " * 2000}
    declared = client.post("/v1/aircraft", json=padded, headers=tenant.headers)
    assert declared.status_code == 413 and declared.json()["max_body_bytes"] == 1000
    body = json.dumps(padded).encode()
    chunked = client.post(
        "/v1/aircraft",
        content=(body[i : i + 100] for i in range(0, len(body), 100)),  # no Content-Length: counted while read
        headers={**tenant.headers, "content-type": "application/json"},
    )
    assert chunked.status_code == 413 and chunked.headers["content-type"] == "application/problem+json"
    assert client.post("/v1/aircraft", json=AIRCRAFT, headers=tenant.headers).status_code == 201


def test_a_stalled_json_body_times_out(app, tenant, reconfigure) -> None:
    reconfigure(body_idle_timeout_s=0.3)
    headers = {**tenant.headers, "content-type": "application/json"}
    status, body = asyncio.run(call(app, "POST", "/v1/aircraft", headers, chunks(b'{"regis', then_stall=True)))
    assert status == 408 and body["type"].endswith("/body-timeout")


def test_a_trickled_json_body_is_refused(app, tenant, reconfigure) -> None:
    reconfigure(body_idle_timeout_s=0.2, body_min_rate_bytes_per_s=1000)

    async def trickle() -> dict[str, Any]:
        await asyncio.sleep(0.1)  # never idle for the timeout, but ~10 bytes/s
        return {"type": "http.request", "body": b" ", "more_body": True}

    headers = {**tenant.headers, "content-type": "application/json"}
    status, body = asyncio.run(call(app, "POST", "/v1/aircraft", headers, trickle))
    assert status == 408 and "slower than" in body["detail"]


def multipart_head(boundary: str = "b0undary") -> tuple[dict[str, str], bytes]:
    headers = {"content-type": f"multipart/form-data; boundary={boundary}"}
    head = (
        f'--{boundary}\r\nContent-Disposition: form-data; name="file"; filename="f.h5"\r\n'
        "Content-Type: application/x-hdf5\r\n\r\n"
    ).encode()
    return headers, head


@pytest.fixture
def aircraft_id(client, tenant) -> int:
    return client.post("/v1/aircraft", json=AIRCRAFT, headers=tenant.headers).json()["id"]


def test_a_stalled_upload_times_out_and_leaves_nothing(app, tenant, aircraft_id, settings, reconfigure) -> None:
    settings = reconfigure(body_idle_timeout_s=0.3)
    headers, head = multipart_head()
    receive = chunks(head + b"\x89HD", then_stall=True)
    status, body = asyncio.run(
        call(app, "POST", f"/v1/aircraft/{aircraft_id}/flights", {**tenant.headers, **headers}, receive)
    )
    assert status == 408, body
    assert not list((settings.resolved_storage_dir / "tmp").glob("upload-*"))


def test_no_database_connection_is_held_while_an_upload_streams(app, tenant, aircraft_id, tmp_path: Path) -> None:
    from app.db import get_engine

    headers, head = multipart_head()
    content = qar_file(tmp_path).read_bytes()
    held: list[int] = []

    def on_read(n: int) -> None:
        if n > 0:  # the gate and the aircraft check are done once the route reads on
            held.append(get_engine().pool.checkedout())

    middle = len(content) // 2
    receive = chunks(head + content[:middle], content[middle:], b"\r\n--b0undary--\r\n", on_read=on_read)
    status, body = asyncio.run(
        call(app, "POST", f"/v1/aircraft/{aircraft_id}/flights", {**tenant.headers, **headers}, receive)
    )
    assert status == 202, body
    assert held and set(held) == {0}


def test_an_upload_only_key_polls_its_own_uploads(client, tenant_factory, tenant, aircraft_id, tmp_path) -> None:
    from app.auth.service import create_api_key
    from app.db import get_sessionmaker

    with get_sessionmaker()() as session:
        uploader = {tenant.header: create_api_key(session, tenant.operator_id, ["upload"])[1]}
        colleague = {tenant.header: create_api_key(session, tenant.operator_id, ["upload"])[1]}
    path = qar_file(tmp_path)
    with path.open("rb") as fh:
        accepted = client.post(f"/v1/aircraft/{aircraft_id}/flights", headers=uploader, files={"file": ("f.h5", fh)})
    assert accepted.status_code == 202
    status_url = accepted.json()["status_url"]
    assert client.get(status_url, headers=uploader).status_code == 200
    assert client.get(status_url, headers=tenant.headers).status_code == 200  # a read key sees every flight
    assert client.get(status_url, headers=colleague).status_code == 404  # another upload key's flight
    assert client.get(status_url, headers=tenant_factory(("upload",)).headers).status_code == 404  # another tenant
    assert client.get("/v1/flights", headers=uploader).status_code == 403  # listing still needs read


def test_concurrent_requests_of_one_key_look_it_up_once(client, tenant, monkeypatch) -> None:
    import time
    from concurrent.futures import ThreadPoolExecutor

    from app.auth import gate

    looked_up = []
    principal_for = gate.principal_for

    def slow_principal_for(presented):
        looked_up.append(presented)
        time.sleep(0.3)  # the other requests arrive while the key is looked up
        return principal_for(presented)

    monkeypatch.setattr(gate, "principal_for", slow_principal_for)
    with ThreadPoolExecutor(5) as pool:
        statuses = list(pool.map(lambda _: client.get("/v1/aircraft", headers=tenant.headers).status_code, range(5)))
    assert statuses == [200] * 5 and looked_up == [tenant.key]
