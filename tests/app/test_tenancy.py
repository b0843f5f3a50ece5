"""Another operator's ids are 404 on every operation of the API, and select nothing as list filters.

The operations are walked from the app's own OpenAPI document, so a new path with an id is probed too (or this
test fails naming the path parameter it cannot fill). The probes must also change nothing of the owner's.
"""

from __future__ import annotations

import re

from tests.e2e.helpers import qar_file, upload

INSTALL = {"event": "install", "position": "MLG-L", "performed_at": "2026-01-01T00:00:00Z", "aircraft_cycles": 0}


def owned_objects(client, tenant, tmp_path) -> dict[str, object]:
    """One of each of the tenant's objects an id names: path parameter -> value."""

    def made(path: str, body: dict) -> dict:
        response = client.post(path, json=body, headers=tenant.headers)
        assert response.status_code == 201, response.text
        return response.json()

    aircraft = made("/v1/aircraft", {"registration": "D-AGLA", "msn": "5012", "aircraft_type": "A320-214"})
    component = made("/v1/components", {"part_number": "201-MLG", "serial_number": "S1", "life_limit_cycles": 60000})
    entry = made(f"/v1/components/{component['id']}/log-card", {**INSTALL, "aircraft_id": aircraft["id"]})
    accepted = upload(client, tenant, aircraft["id"], qar_file(tmp_path, seconds=5))
    assert accepted.status_code == 202, accepted.text
    reprocess = client.post(f"/v1/flights/{accepted.json()['flight_id']}/reprocess", headers=tenant.headers)
    assert reprocess.status_code == 200, reprocess.text  # queued already: that job
    key = client.get("/v1/api-keys", headers=tenant.headers).json()["items"][0]
    return {
        "aircraft_id": aircraft["id"],
        "component_id": component["id"],
        "entry_id": entry["id"],
        "flight_id": accepted.json()["flight_id"],
        "job_id": reprocess.json()["job"]["id"],
        "key_id": key["id"],
        "position": "MLG-L",
        "landing_index": 0,
    }


def probe(client, intruder, method: str, path: str, own_aircraft_id: int, tmp_path):
    """``method path`` as the intruder would send it, with a valid body where the operation takes one."""
    if path.endswith("/flights") and method == "post":
        return upload(client, intruder, int(path.split("/")[3]), qar_file(tmp_path, seconds=5, seed=7))
    bodies = {
        "/registration-changes": {"registration": "D-AXXX", "effective_at": "2026-01-02T00:00:00Z"},
        "/log-card": {**INSTALL, "aircraft_id": own_aircraft_id},  # its own aircraft: only the component is foreign
        "/rotate": {},
    }
    body = next((b for suffix, b in bodies.items() if path.endswith(suffix)), None) if method == "post" else None
    return client.request(method.upper(), path, headers=intruder.headers, json=body)


def test_every_operation_answers_404_for_another_operators_ids(client, tenant, other_tenant, tmp_path) -> None:
    ids = owned_objects(client, tenant, tmp_path)
    own_aircraft = client.post(
        "/v1/aircraft",
        json={"registration": "D-AGLZ", "msn": "1", "aircraft_type": "A320"},
        headers=other_tenant.headers,
    ).json()["id"]
    before = {
        path: client.get(path, headers=tenant.headers).json() for path in ("/v1/aircraft", "/v1/log-card-entries")
    }
    probed = 0
    for path, operations in client.get("/openapi.json").json()["paths"].items():
        names = re.findall(r"{(\w+)}", path)
        if not names:
            continue
        unknown = [name for name in names if name not in ids]
        assert not unknown, f"{path}: add an object of the owner for {unknown} to owned_objects"
        filled = path.format(**ids)
        for method in operations:
            answer = probe(client, other_tenant, method, filled, own_aircraft, tmp_path)
            assert answer.status_code == 404, (method, filled, answer.status_code, answer.text)
            assert answer.headers["content-type"] == "application/problem+json", (method, filled)
            assert "D-AGLA" not in answer.text and "S1" not in answer.text, (method, filled)
            probed += 1
    assert probed >= 19  # every operation with an id, today

    # list filters naming the owner's objects select nothing; the recompute of its component is 404
    for path, filters in {
        "/v1/log-card-entries": ("component_id", "aircraft_id"),
        "/v1/flights": ("aircraft_id",),
        "/v1/fleet/gears": ("aircraft_id",),
    }.items():
        for name in filters:
            listed = client.get(path, params={name: ids[name]}, headers=other_tenant.headers)
            assert listed.status_code in (200, 404), (path, name, listed.text)
            assert listed.status_code == 404 or listed.json()["items"] == [], (path, name, listed.text)
    recompute = client.post(
        "/v1/admin/recompute", params={"component_id": ids["component_id"]}, headers=other_tenant.headers
    )
    assert recompute.status_code == 404 and recompute.headers["content-type"] == "application/problem+json"

    # and nothing of the owner's changed: its key still works, its registration and log card are as they were
    after = {path: client.get(path, headers=tenant.headers).json() for path in before}
    assert after == before
    flights = client.get("/v1/flights", headers=tenant.headers).json()
    assert flights["total"] == 1
