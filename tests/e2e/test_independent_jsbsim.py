"""A JSBSim touchdown through the API: upload -> worker -> observer (with GEARLIFE_AIRCRAFT_DEFINITION naming the
JSBSim 737's definition) -> the loads endpoint, against JSBSim's own gear forces."""

from __future__ import annotations

import numpy as np
import pytest

from tests.e2e.helpers import upload, wait_for_flight

jsbsim_touchdowns = pytest.importorskip("bench.jsbsim_touchdowns", exc_type=ImportError)
pytest.importorskip("jsbsim")

#: |Fz peak error| at 50 Hz without wheel speeds (bench/observer_independent.py: median 5 %, worst 9 %)
FZ_PEAK_50HZ = 0.15
OBSERVE_TIMEOUT_S = 120.0


def test_a_jsbsim_touchdown_uploaded_gives_jsbsims_main_gear_loads(
    client, tenant, reconfigure, start_worker, tmp_path
) -> None:
    touchdown = next(t for t in jsbsim_touchdowns.draw_touchdowns(1, 6) if t.kind == "one_gear")
    jsbsim_touchdowns.write_touchdowns(tmp_path, [touchdown], rate=50.0)
    reconfigure(aircraft_definition=tmp_path / "aircraft.json")
    body = {"registration": "JSB-737", "msn": "1", "aircraft_type": "B737 (JSBSim)"}
    aircraft = client.post("/v1/aircraft", json=body, headers=tenant.headers).raise_for_status().json()["id"]
    uploaded = upload(client, tenant, aircraft, tmp_path / f"{touchdown.name}.qar.h5")
    assert uploaded.status_code == 202, uploaded.text
    worker = start_worker()
    flight_id = uploaded.json()["flight_id"]
    flight = wait_for_flight(client, tenant, flight_id, timeout=OBSERVE_TIMEOUT_S)
    assert flight["status"] == "processed", (flight["error"], worker.output()[-3000:])

    served = client.get(f"/v1/flights/{flight_id}/landings/0/loads", headers=tenant.headers).raise_for_status()
    time_true, true = jsbsim_touchdowns.read_truth(tmp_path / f"{touchdown.name}.truth.h5")
    for gear in served.json()["gears"]:
        time_obs, fz = np.array(gear["time_s"]), np.array(gear["Fz"])
        inside = (time_true >= time_obs[0]) & (time_true <= time_obs[-1])
        peak = true[gear["position"]][inside, 2].max()
        assert peak > 50e3, gear["position"]
        assert abs(fz.max() / peak - 1.0) < FZ_PEAK_50HZ, (gear["position"], fz.max(), peak)
