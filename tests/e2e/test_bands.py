"""Monte Carlo bands end to end: upload -> real worker (both queues) -> process job -> band job -> bands over HTTP.

The truth is this test's own offline computation over the same files with the public library: per flight
:func:`models.observer.observe_uncertainty` with the service's documented seed (the aircraft-definition hash),
each landing's damage counted alone through :class:`models.fatigue.FatigueModel`, the per-sample ratio of the
summed sample damage to the summed nominal one, and the component's in-order D_LG.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from sqlalchemy import func, select

from app.processing.queue import celery_app
from app.processing.tables import UNCERTAINTY_BAND, ProcessingJob
from app.processing.task_names import UNCERTAINTY_BAND_TASK
from app.uncertainty.tables import LandingBand
from models.fatigue import FatigueModel, HotSpotSet, landing_load_history, static_axle_load
from models.flight_data import read_flight_file
from models.observer import load_aircraft_definition, load_uncertainty_specification, observe_uncertainty
from models.synth import generate_dataset
from tests.e2e.helpers import MAIN_GEAR, aircraft_with_main_gears, upload, wait_for_flight

SAMPLES = 9  # min and max of 9: an 80 % band, enough to bracket the nominal, 9 observations per flight
BAND_TIMEOUT_S = 240.0


def alone(model: FatigueModel, landing, position: str) -> float:
    """The landing's damage counted from a fresh state, residue included."""
    ground = static_axle_load(position, landing.gross_weight)
    step = model.flight(model.new_state(), landing_load_history(landing.gears[position].axle_load, ground))
    return model.assess(step.damage, step.state, flight_cycles=1).gear_damage


def band_jobs(session) -> list[ProcessingJob]:
    session.expire_all()
    return list(session.scalars(select(ProcessingJob).where(ProcessingJob.kind == UNCERTAINTY_BAND)).all())


def test_uploaded_flights_get_bands_equal_to_an_offline_monte_carlo(
    client, tenant, reconfigure, settings, start_worker, db_session, tmp_path
) -> None:
    reconfigure(uncertainty_samples=SAMPLES)
    manifest = generate_dataset(tmp_path / "synth", 2, seed=23, rate=50.0, noise="white", tails=("D-AGLA",))
    paths = [tmp_path / "synth" / e["files"]["qar_hdf5"]["name"] for e in manifest["flights"]]
    fleet = aircraft_with_main_gears(client, tenant)
    worker = start_worker()
    ids = [upload(client, tenant, fleet["aircraft"], path).json()["flight_id"] for path in paths]
    for flight_id in ids:
        assert wait_for_flight(client, tenant, flight_id, timeout=120)["status"] == "processed", worker.output()
    deadline = time.monotonic() + BAND_TIMEOUT_S
    while [j.status for j in band_jobs(db_session)] != ["succeeded"] * len(ids):
        assert all(j.status != "failed" for j in band_jobs(db_session)), [j.error for j in band_jobs(db_session)]
        assert time.monotonic() < deadline, worker.output()[-3000:]
        time.sleep(0.2)

    # offline: the same draws on every flight (seeded by the aircraft definition)
    aircraft = load_aircraft_definition()
    seed = int(aircraft.sha256()[:15], 16)
    model = FatigueModel(HotSpotSet.load())
    uncertain = [
        observe_uncertainty(read_flight_file(p), aircraft, load_uncertainty_specification(), SAMPLES, seed)
        for p in paths
    ]
    for position in MAIN_GEAR:
        nominal = [alone(model, u.nominal.landings[0], position) for u in uncertain]
        samples = np.array([[alone(model, o.landings[0], position) for o in u.observations] for u in uncertain])
        ratios = np.sort(samples.sum(axis=0) / sum(nominal))
        fatigue = client.get(f"/v1/components/{fleet[position]}/fatigue", headers=tenant.headers).json()["fatigue"]
        band = fatigue["band"]
        assert (band["landings_covered"], band["landings_counted"], band["coverage"]) == (2, 2, 1.0)
        assert band["samples"] == SAMPLES and band["nominal_coverage"] == pytest.approx(0.8)
        expected = fatigue["d_lg"] * np.array([ratios[0], ratios[SAMPLES // 2], ratios[-1]])
        assert [band["d_lg"][k] for k in ("p5", "p50", "p95")] == pytest.approx(expected, rel=1e-9)
        assert band["d_lg"]["p5"] <= fatigue["d_lg"] <= band["d_lg"]["p95"]  # brackets the nominal result
        assert band["fatigue_index"]["p5"] <= fatigue["fatigue_index"] <= band["fatigue_index"]["p95"]
        low, high = band["remaining_flight_cycles"]["p5"], band["remaining_flight_cycles"]["p95"]
        assert low <= fatigue["remaining_flight_cycles"] <= high

        for flight_id, u in zip(ids, uncertain):
            detail = client.get(f"/v1/flights/{flight_id}", headers=tenant.headers).json()
            gear = next(g for g in detail["processing"]["landings"][0]["gears"] if g["position"] == position)
            fz = np.sort([float(o.landings[0].gears[position].axle_load[:, 2].max()) for o in u.observations])
            assert [gear["band"]["peaks"]["Fz"][k] for k in ("p5", "p95")] == pytest.approx([fz[0], fz[-1]])
            assert fz[0] <= gear["peaks"]["Fz"]["value"] <= fz[-1]
            assert gear["band"]["failed_samples"] == 0

    # a duplicated band delivery and a reprocessed flight count no band sample twice
    before = client.get(f"/v1/components/{fleet['MLG-L']}/fatigue", headers=tenant.headers).json()["fatigue"]["band"]
    celery_app.send_task(UNCERTAINTY_BAND_TASK, args=[band_jobs(db_session)[0].id])
    worker.wait_for_log(": 'skipped'")
    client.post(f"/v1/flights/{ids[0]}/reprocess", headers=tenant.headers).raise_for_status()
    assert wait_for_flight(client, tenant, ids[0], timeout=120)["status"] == "processed"
    deadline = time.monotonic() + BAND_TIMEOUT_S
    while [j.status for j in band_jobs(db_session)] != ["succeeded"] * len(ids):
        assert time.monotonic() < deadline, worker.output()[-3000:]
        time.sleep(0.2)
    assert db_session.scalar(select(func.count(LandingBand.id))) == len(ids) * len(MAIN_GEAR)
    after = client.get(f"/v1/components/{fleet['MLG-L']}/fatigue", headers=tenant.headers).json()["fatigue"]["band"]
    assert after == before
