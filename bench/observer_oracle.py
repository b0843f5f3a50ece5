"""Loads-observer information limits (issue 9): the study's errors when the observer is handed what the record lacks.

Run: ``.venv/bin/python bench/observer_oracle.py [scenarios] [processes]`` from the repository root. Prints a table
and writes ``bench/results/observer_oracle.json``. Diagnostic only: the oracles read the truth, the observer never does.

Per scenario of ``bench/observer_accuracy.py`` (same seed) at 20 Hz (no noise) and 50 Hz (white noise), the
first-impact peak errors of: the observer as shipped; the observer with the true lateral CG velocity at its
contact estimate in place of the side-force estimate (``models.observer.observation.newton_root`` replaced for
that call); the observer with only the lateral acceleration recorded at 200 Hz (the other channels at the rate).
"""

from __future__ import annotations

import argparse
import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"

import dataclasses  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
from multiprocessing import Pool  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import observer_accuracy  # noqa: E402

from models.fatigue import FatigueModel, HotSpotSet  # noqa: E402
from models.flight_data import parameters as names  # noqa: E402
from models.gear import MAIN_GEAR_POSITIONS, LandingScenario, load_gear_definition, simulate_touchdown  # noqa: E402
from models.gear.kinematics import euler_from_rotation, rotation_from_quaternion  # noqa: E402
from models.observer import ObserverOptions, load_aircraft_definition, observe  # noqa: E402
from models.observer import observation as observer_observation  # noqa: E402
from models.synth import draw_scenarios, load_sensor_suite  # noqa: E402
from models.synth.dataset import record_flight  # noqa: E402

RECORDS = ((20.0, "none"), (50.0, "white"))
MODES = ("observer", "true crab at contact", "lateral acceleration at 200 Hz")
COMPONENTS = ("Fx", "Fy", "Fz", "Mx", "Mz")


def true_crab(sim, offset: float, t: float) -> float:
    """True world lateral CG velocity (m/s) at record time ``t``, in the frame of the heading at ``t``."""
    rotation = rotation_from_quaternion(sim.attitude)
    world = np.einsum("nij,nj->ni", rotation, sim.velocity)
    heading = np.interp(t, sim.time + offset, np.unwrap(euler_from_rotation(rotation)[:, 2]))
    lateral = np.sin(heading) * world[:, 0] + np.cos(heading) * world[:, 1]  # aerospace heading: world turns by -yaw
    return float(np.interp(t, sim.time + offset, lateral))


def run_scenario(job: tuple[int, dict]) -> dict:
    index, scenario_dict = job
    scenario = LandingScenario.from_dict(scenario_dict)
    fatigue, suite, definition = FatigueModel(HotSpotSet.load()), load_sensor_suite(), load_gear_definition()
    aircraft = load_aircraft_definition()
    sim = simulate_touchdown(scenario, definition)
    cg = definition.cg_from_datum(scenario.cg_mac)
    options = ObserverOptions(ambient_temperature=scenario.ambient_temperature)
    out = {}
    for rate, noise in RECORDS:
        flight, offset = record_flight(sim, scenario, suite, cg, rate=rate, noise=noise)
        fast, _ = record_flight(sim, scenario, suite, cg, rate=200.0, noise=noise)
        plain = observe(flight, aircraft, options)
        for mode in MODES:
            loads = plain
            if mode == MODES[1]:
                crab = true_crab(sim, offset, plain.landings[0].contact_time)
                shipped = observer_observation.newton_root
                observer_observation.newton_root = lambda step, tolerance, iterations: crab
                try:
                    loads = observe(flight, aircraft, options)
                finally:
                    observer_observation.newton_root = shipped
            elif mode == MODES[2]:
                parameters = dict(flight.parameters)
                parameters[names.ACCELERATION_LATERAL] = fast.parameters[names.ACCELERATION_LATERAL]
                loads = observe(dataclasses.replace(flight, parameters=parameters), aircraft, options)
            landing = loads.landings[0]
            out[f"{rate:g} Hz {noise}: {mode}"] = {
                "crab_error": loads.quality["landings"][0]["lateral_velocity"]
                - true_crab(sim, offset, landing.contact_time),
                "gears": {
                    p: observer_accuracy.gear_metrics(sim, offset, landing.gears[p], p, fatigue)
                    for p in MAIN_GEAR_POSITIONS
                },
            }
    return {"index": index, "kind": scenario.kind, "conditions": out}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenarios", nargs="?", type=int, default=52, help="scenarios (default %(default)s)")
    parser.add_argument("processes", nargs="?", type=int, default=2, help="processes (default %(default)s)")
    args = parser.parse_args()
    jobs = [(i, s.to_dict()) for i, s in enumerate(draw_scenarios(args.scenarios, observer_accuracy.SEED))]
    if args.processes > 1:
        with Pool(args.processes) as pool:
            results = pool.map(run_scenario, jobs, chunksize=1)
    else:
        results = [run_scenario(job) for job in jobs]
    load = os.getloadavg()
    print(f"{args.scenarios} scenarios (seed {observer_accuracy.SEED}); load average {load[0]:.1f} at the end")
    print("first_impact_peak |error| %, median / P95 / worst over scenarios x 2 main gears; crab error P95 m/s")
    print(f"{'condition':50s}" + "".join(f"{c:>20s}" for c in COMPONENTS) + f"{'crab':>8s}")
    for name in results[0]["conditions"]:
        cells = []
        for component in COMPONENTS:
            errors = 100 * np.abs(
                [
                    r["conditions"][name]["gears"][p][component]["first_impact_peak"]
                    for r in results
                    for p in MAIN_GEAR_POSITIONS
                ]
            )
            cells.append(f"{np.median(errors):5.2f}/{np.percentile(errors, 95):5.2f}/{errors.max():6.2f}")
        crab = np.percentile(np.abs([r["conditions"][name]["crab_error"] for r in results]), 95)
        print(f"{name:50s}" + "".join(f"{c:>20s}" for c in cells) + f"{crab:8.3f}")
    out = ROOT / "bench" / "results"
    out.mkdir(parents=True, exist_ok=True)
    (out / "observer_oracle.json").write_text(json.dumps({"results": results}, indent=1, default=float))
    print(f"wrote {out / 'observer_oracle.json'}")


if __name__ == "__main__":
    main()
