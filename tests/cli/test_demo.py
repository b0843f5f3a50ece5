"""``gearlife demo`` loads its fleet through the API, and a second run adds nothing."""

from __future__ import annotations

from app.cli.demo import FLEET, FLIGHTS_PER_AIRCRAFT, KEY_FILE, MAIN_GEAR, load_demo_fleet
from tests.e2e.helpers import demo_flight_records


def total(client, path: str) -> int:
    return client.get(path, params={"limit": 1}).raise_for_status().json()["total"]


def test_demo_is_idempotent(settings, client) -> None:
    demo_flight_records(settings.data_dir)  # small records instead of simulated touchdowns

    components = len(FLEET) * len(MAIN_GEAR)
    expected = {
        "aircraft": len(FLEET),
        "components": components,
        "installs": components,
        "flights": len(FLEET) * FLIGHTS_PER_AIRCRAFT,
    }
    assert load_demo_fleet(settings, client) == expected
    key = (settings.data_dir / KEY_FILE).read_text().strip()
    assert load_demo_fleet(settings, client) == dict.fromkeys(expected, 0)
    assert (settings.data_dir / KEY_FILE).read_text().strip() == key  # the stored key was reused

    assert total(client, "/v1/aircraft") == len(FLEET)
    assert total(client, "/v1/components") == components
    assert total(client, "/v1/log-card-entries") == components
    assert total(client, "/v1/flights") == expected["flights"]
    component = client.get("/v1/components", params={"serial_number": f"DEMO-{FLEET[0].msn}-L"}).json()["items"][0]
    card = client.get(f"/v1/components/{component['id']}/log-card").json()
    assert card["current_installation"]["position"] == "MLG-L"


def test_demo_leaves_a_demo_component_the_user_removed_alone(settings, client) -> None:
    demo_flight_records(settings.data_dir)
    load_demo_fleet(settings, client)
    component = client.get("/v1/components", params={"serial_number": f"DEMO-{FLEET[0].msn}-L"}).json()["items"][0]
    card = client.get(f"/v1/components/{component['id']}/log-card").json()
    removal = {
        "event": "remove",
        "aircraft_id": card["current_installation"]["aircraft_id"],
        "position": "MLG-L",
        "performed_at": "2026-01-01T00:00:00+00:00",
        "aircraft_cycles": FLEET[0].cycles_at_install,
        "reason": "removed for overhaul",
    }
    client.post(f"/v1/components/{component['id']}/log-card", json=removal).raise_for_status()

    assert sum(load_demo_fleet(settings, client).values()) == 0  # nothing re-installed, no 409
    assert client.get(f"/v1/components/{component['id']}/log-card").json()["current_installation"] is None
