"""Files of several landings through the real worker: a touch-and-go then the final landing in one file (two
landing cycles), a bounced landing (one), a main-gear strut swapped between the two landings of the first file.

Truth: the landings the public observer finds in the same files (``models.observer.observe``), attributed by this
test to the strut the log card it wrote had fitted at each touchdown, accumulated with ``models.fatigue`` in
touchdown order.
"""

from __future__ import annotations

from datetime import datetime, timedelta
from pathlib import Path

import numpy as np
import pytest

from models.fatigue import FatigueModel, HotSpotSet, landing_load_history, remaining_flight_cycles, static_axle_load
from models.flight_data import FlightData, Parameter, read_flight_file, write_hdf5
from models.flight_data.quality import NO_TAIL_NUMBER
from models.observer import load_aircraft_definition, observe
from models.synth import generate_dataset
from tests.e2e.helpers import upload, wait_for_flight

OBSERVE_TIMEOUT_S = 120.0
#: airborne between the touch-and-go and the final landing: a circuit of 6 min (touchdowns less than a minute
#: apart are one landing recorded twice, app.processing.fatigue.SAME_LANDING_WINDOW)
APPROACH_S = 360.0


def touch_and_go(path: Path, out: Path) -> Path:
    """The record of ``path`` twice, ``APPROACH_S`` of its first (airborne) samples in between: a touch-and-go
    then the final landing, one file."""
    flight = read_flight_file(path)
    doubled = FlightData(attributes=dict(flight.attributes))
    for name, p in flight.parameters.items():
        between = np.full(int(round(APPROACH_S * p.frequency)), p.data[0])
        doubled.add(
            Parameter(name, np.concatenate([p.data, between, p.data]), p.frequency, p.offset, p.units,
                      values_mapping=p.values_mapping)
        )  # fmt: skip
    write_hdf5(doubled, out)
    return out


def without_tail_number(path: Path, out: Path) -> Path:
    flight = read_flight_file(path)
    del flight.attributes["tailmark"]
    write_hdf5(flight, out)
    return out


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("multi-landing")
    manifest = generate_dataset(
        out, 2, seed=31, rate=50.0, noise="white", tails=("D-AGLA",), kinds=("level", "rebound")
    )
    level, rebound = (out / e["files"]["qar_hdf5"]["name"] for e in manifest["flights"])
    return {
        "touch_and_go": touch_and_go(level, out / "touch-and-go.h5"),
        "bounced": without_tail_number(rebound, out / "bounced.h5"),
    }


def absolute(flight: FlightData, seconds: float) -> datetime:
    return datetime.fromisoformat(flight.attributes["start_datetime"]) + timedelta(seconds=seconds)


def offline(landings: list, position: str) -> tuple[float, float | None]:
    """FI and remaining flight cycles of one strut over ``landings`` in order, by the library alone."""
    model = FatigueModel(HotSpotSet.load())
    state, closed = model.new_state(), np.zeros(model.shape)
    for landing in landings:
        ground = static_axle_load(position, landing.gross_weight)
        step = model.flight(state, landing_load_history(landing.gears[position].axle_load, ground))
        state, closed = step.state, closed + step.damage
    assessment = model.assess(closed, state, flight_cycles=len(landings), scatter_factor=3.0)
    remaining = remaining_flight_cycles(assessment.gear_damage, len(landings), 3.0, 1.0)
    return assessment.remaining.fatigue_index, remaining.remaining_flight_cycles


def test_landing_cycles_and_damage_per_landing_follow_the_log_card(client, tenant, files, start_worker) -> None:
    aircraft = load_aircraft_definition()
    recorded = {name: read_flight_file(path) for name, path in files.items()}
    observed = {name: observe(flight, aircraft) for name, flight in recorded.items()}
    touch, final = observed["touch_and_go"].landings
    (bounced,) = observed["bounced"].landings
    assert bounced.bounced and not touch.bounced and not final.bounced  # the truth's own reading of the files
    swap_at = absolute(recorded["touch_and_go"], (touch.touchdown_time + final.touchdown_time) / 2).replace(
        microsecond=0
    )

    h = tenant.headers
    body = {"registration": "D-AGLA", "msn": "5012", "aircraft_type": "A320-214"}
    aircraft_id = client.post("/v1/aircraft", json=body, headers=h).raise_for_status().json()["id"]
    ids = {}
    for serial, csn in (("A", 0), ("B", 500), ("C", 100)):
        component = {"part_number": "201-MLG", "serial_number": f"SN-{serial}", "life_limit_cycles": 60000,
                     "cycles_since_new_at_induction": csn}  # fmt: skip
        ids[serial] = client.post("/v1/components", json=component, headers=h).raise_for_status().json()["id"]

    def record(serial: str, event: str, position: str, at: datetime, cycles: int) -> None:
        entry = {"event": event, "aircraft_id": aircraft_id, "position": position, "performed_at": at.isoformat(),
                 "aircraft_cycles": cycles}  # fmt: skip
        client.post(f"/v1/components/{ids[serial]}/log-card", json=entry, headers=h).raise_for_status()

    installed = datetime.fromisoformat("2025-12-01T08:00:00+00:00")
    record("A", "install", "MLG-L", installed, 0)
    record("C", "install", "MLG-R", installed, 0)
    record("A", "remove", "MLG-L", swap_at, 1)  # after the touch-and-go: one aircraft cycle on A
    record("B", "install", "MLG-L", swap_at, 1)

    worker = start_worker()
    flights = {}
    for name, path in files.items():
        accepted = upload(client, tenant, aircraft_id, path)
        assert accepted.status_code == 202, accepted.text
        flights[name] = accepted.json()["flight_id"]
    for name, flight_id in flights.items():
        flight = wait_for_flight(client, tenant, flight_id, timeout=OBSERVE_TIMEOUT_S)
        assert flight["status"] == "processed", (name, flight["error"], worker.output()[-3000:])

    detail = client.get(f"/v1/flights/{flights['touch_and_go']}", headers=h).json()["processing"]
    assert [landing["bounced"] for landing in detail["landings"]] == [False, False]  # two landing cycles
    for landing, truth in zip(detail["landings"], (touch, final), strict=True):
        assert landing["touchdown_time_s"] == pytest.approx(truth.touchdown_time)
    fitted = [{g["position"]: g["component_id"] for g in landing["gears"]} for landing in detail["landings"]]
    assert fitted == [{"MLG-L": ids["A"], "MLG-R": ids["C"]}, {"MLG-L": ids["B"], "MLG-R": ids["C"]}]
    bounce = client.get(f"/v1/flights/{flights['bounced']}", headers=h).json()["processing"]
    assert [landing["bounced"] for landing in bounce["landings"]] == [True]  # a bounce is one landing
    assert {c["criterion"]: c["exceeded"] for c in bounce["landings"][0]["hard_landing_checks"]}["bounced"]
    assert bounce["quality"]["data"]["tail_number"] is None and NO_TAIL_NUMBER in bounce["quality"]["data"]["notes"]
    assert detail["quality"]["data"]["tail_number"] == "D-AGLA"

    attributed = {
        "A": (["MLG-L"], [touch]),
        "B": (["MLG-L"], [final, bounced]),
        "C": (["MLG-R"], [touch, final, bounced]),
    }
    expected_csn = {"A": 1, "B": 500 + 2, "C": 100 + 3}  # A: its log card (0 -> 1); B, C: landings since install
    for serial, ((position,), landings) in attributed.items():
        served = client.get(f"/v1/components/{ids[serial]}/fatigue", headers=h).raise_for_status().json()["fatigue"]
        fi, remaining = offline(landings, position)
        assert served["flight_cycles"] == len(landings), serial
        assert served["cycles_since_new"] == expected_csn[serial], serial
        assert served["fatigue_index"] == pytest.approx(fi, rel=1e-9), serial
        assert served["remaining_flight_cycles"] == pytest.approx(remaining, rel=1e-9), serial
