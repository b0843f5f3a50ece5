"""Service-test helpers: a fleet, small QAR records, upload and wait for processing through the API."""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import httpx
import numpy as np

from models.flight_data import FlightData, Parameter, write_hdf5

if TYPE_CHECKING:
    from tests.conftest import Tenant

MAIN_GEAR = ("MLG-L", "MLG-R")


def aircraft_with_main_gears(
    client: httpx.Client, tenant: Tenant, cycles_at_induction: Mapping[str, int] | None = None
) -> dict[str, int]:
    """Aircraft D-AGLA with a strut (S/N ``SN-<position>``) installed at each main gear on 2025-12-01, at 0
    aircraft cycles, before any flight; ``cycles_at_induction`` gives a strut's CSN when it entered the fleet.
    Returns the ids by ``"aircraft"`` and position."""
    h = tenant.headers
    body = {"registration": "D-AGLA", "msn": "5012", "aircraft_type": "A320-214"}
    ids = {"aircraft": client.post("/v1/aircraft", json=body, headers=h).raise_for_status().json()["id"]}
    for position in MAIN_GEAR:
        component = {"part_number": "201587001", "serial_number": f"SN-{position}", "life_limit_cycles": 60000}
        if cycles_at_induction and position in cycles_at_induction:
            component["cycles_since_new_at_induction"] = cycles_at_induction[position]
        ids[position] = client.post("/v1/components", json=component, headers=h).raise_for_status().json()["id"]
        entry = {
            "event": "install",
            "aircraft_id": ids["aircraft"],
            "position": position,
            "performed_at": "2025-12-01T08:00:00+00:00",
            "aircraft_cycles": 0,
            "reason": "new aircraft delivery",
        }
        client.post(f"/v1/components/{ids[position]}/log-card", json=entry, headers=h).raise_for_status()
    return ids


def qar_file(directory: Path, seconds: int = 30, seed: int = 0, name: str | None = None, tail: str = "D-AGLA") -> Path:
    """An HDF5 QAR record of aircraft ``tail``: 16 Hz normal acceleration and 8 Hz pitch, ``seconds`` long,
    noise seeded by ``seed``."""
    rng = np.random.default_rng(seed)
    flight = FlightData(attributes={"tailmark": tail, "start_datetime": "2026-03-01T10:15:00+00:00"})
    flight.add(Parameter("Acceleration Normal", 1.0 + 0.02 * rng.standard_normal(16 * seconds), 16.0, units="g"))
    flight.add(Parameter("Pitch", rng.standard_normal(8 * seconds), 8.0, units="deg"))
    path = directory / (name or f"flight-{seed}.h5")
    write_hdf5(flight, path)
    return path


def demo_flight_records(data_dir: Path) -> None:
    """Small QAR records named as the demo's simulated touchdowns (``<registration>-<n>.qar.h5`` under
    ``<data_dir>/demo-flights``, as many per aircraft as the demo makes), so ``gearlife demo`` finds its flights
    and simulates none."""
    from app.cli.demo import FLEET, FLIGHTS_DIR, FLIGHTS_PER_AIRCRAFT

    flights = data_dir / FLIGHTS_DIR
    flights.mkdir(parents=True)
    for index, aircraft in enumerate(FLEET):
        for k in range(FLIGHTS_PER_AIRCRAFT):
            n = index * FLIGHTS_PER_AIRCRAFT + k
            qar_file(
                flights, seconds=10, seed=n, name=f"{aircraft.registration}-{n:05d}.qar.h5", tail=aircraft.registration
            )


def upload(client: httpx.Client, tenant, aircraft_id: int, path: Path) -> httpx.Response:
    """POST ``path`` as a QAR upload for ``aircraft_id``."""
    with path.open("rb") as fh:
        return client.post(
            f"/v1/aircraft/{aircraft_id}/flights",
            headers=tenant.headers,
            files={"file": (path.name, fh, "application/x-hdf5")},
        )


def wait_for_flight(client: httpx.Client, tenant, flight_id: int, timeout: float = 30.0) -> dict[str, Any]:
    """Poll ``GET /v1/flights/{id}`` until the flight is processed or failed."""
    deadline = time.monotonic() + timeout
    while True:
        flight = client.get(f"/v1/flights/{flight_id}", headers=tenant.headers).raise_for_status().json()
        if flight["status"] in ("processed", "failed"):
            return flight
        assert time.monotonic() < deadline, f"flight {flight_id} still {flight['status']} after {timeout} s"
        time.sleep(0.1)
