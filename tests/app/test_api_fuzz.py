"""Schemathesis against the app's own OpenAPI document: generated requests to every operation, with a
read-only key and with a key of every scope, never get a server error or a response that breaks the spec."""

from __future__ import annotations

import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import content_type_conformance, response_schema_conformance

from tests.e2e.helpers import qar_file, upload

EXAMPLES_PER_OPERATION = 8
CHECKS = [not_a_server_error, response_schema_conformance, content_type_conformance]


@pytest.fixture
def seeded(client, tenant, tmp_path):
    """Rows with low ids (aircraft, component, log-card entry, flight), so generated ids sometimes hit."""
    h = tenant.headers
    body = {"registration": "D-AGLA", "msn": "5012", "aircraft_type": "A320-214"}
    aircraft = client.post("/v1/aircraft", json=body, headers=h).raise_for_status().json()["id"]
    component = {"part_number": "201587001", "serial_number": "SN-1", "life_limit_cycles": 60000}
    component_id = client.post("/v1/components", json=component, headers=h).raise_for_status().json()["id"]
    entry = {
        "event": "install",
        "aircraft_id": aircraft,
        "position": "MLG-L",
        "performed_at": "2025-12-01T08:00:00+00:00",
        "aircraft_cycles": 0,
    }
    client.post(f"/v1/components/{component_id}/log-card", json=entry, headers=h).raise_for_status()
    assert upload(client, tenant, aircraft, qar_file(tmp_path, seconds=5)).status_code == 202
    return tenant


def fuzz_every_operation(headers: dict[str, str]) -> tuple[int, int, list[str]]:
    """Run every operation of the app's spec on generated requests; (operations, requests sent, failures)."""
    from app.main import create_app

    schema = schemathesis.openapi.from_asgi("/openapi.json", create_app())
    failures: list[str] = []
    operations = sent = 0
    for result in schema.get_all_operations():
        operation = result.ok()
        operations += 1

        @given(case=operation.as_strategy())
        @settings(
            max_examples=EXAMPLES_PER_OPERATION,
            deadline=None,
            suppress_health_check=list(HealthCheck),
            derandomize=True,
            database=None,
        )
        def run(case) -> None:
            nonlocal sent
            sent += 1
            case.call_and_validate(headers=headers, checks=CHECKS)

        try:
            run()
        except Exception as exc:  # noqa: BLE001 - every operation's failure is collected, then reported together
            failures.append(f"{operation.label}: {exc}")
    return operations, sent, failures


@pytest.mark.parametrize("scopes", [("read",), ("read", "upload", "admin")], ids=["read-only", "every-scope"])
def test_no_server_error_and_every_response_in_the_spec(scopes, seeded, api_key_factory, db_session) -> None:
    from app.auth.tables import Operator

    key = api_key_factory(db_session.get(Operator, seeded.operator_id), scopes)
    operations, sent, failures = fuzz_every_operation({seeded.header: key})
    assert operations >= 15 and sent >= 3 * operations
    assert not failures, "\n\n".join(failures)
