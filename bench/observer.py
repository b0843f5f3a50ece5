"""Loads-observer speed: CPU per observed touchdown (both main gears) against the base model's time for the
same touchdown, in the same run.

Run: ``.venv/bin/python bench/observer.py [repeats]`` from the repository root. Prints a table and writes
``bench/results/observer.json``. Target (issue 9): <= 0.25 s CPU per touchdown, goal 0.1 s, on one core.
Per Table 1 kind one scenario (3 s simulated, the base model's default duration), recorded at 200 Hz and
50 Hz (no noise); the observer reads the recorded ``FlightData`` (file reading excluded, it is the flight
data helper's). Rows: the default observer, and with the lateral-velocity estimate off (what its trial
runs cost). One core (BLAS threads pinned to 1), CPU time of this process, minimum over repeats; the JIT
compile/cache-load cost is paid by a warm-up call before timing. Figures (with the load average) in
models/observer/README.md, "Speed": with the compiled step loops 0.097-0.117 s median, 0.142-0.151 s worst at
load 11-12 (was 0.238 / 0.280 s on a quiet machine with the Python loops).
"""

from __future__ import annotations

import argparse
import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"

import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from models.gear import load_gear_definition, simulate_touchdown  # noqa: E402
from models.observer import OBSERVER_VERSION, ObserverOptions, load_aircraft_definition, observe  # noqa: E402
from models.synth import draw_scenarios, load_sensor_suite  # noqa: E402
from models.synth.dataset import record_flight  # noqa: E402

TARGET, GOAL = 0.25, 0.1  # s CPU per touchdown
SEED = 7_300  # scenario seed (not used by tests)


def cpu(function, repeats: int) -> tuple[float, object]:
    """Minimum CPU time of ``function()`` over ``repeats`` calls, and its last result."""
    best, result = float("inf"), None
    for _ in range(repeats):
        start = time.process_time()
        result = function()
        best = min(best, time.process_time() - start)
    return best, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "repeats", nargs="?", type=int, default=3, help="timed runs per case, the minimum kept (default %(default)s)"
    )
    repeats = parser.parse_args().repeats
    definition, suite, aircraft = load_gear_definition(), load_sensor_suite(), load_aircraft_definition()
    scenarios = draw_scenarios(4, SEED)
    warm = record_flight(
        simulate_touchdown(scenarios[0], definition), scenarios[0], suite, definition.cg_from_datum(0.25), rate=50.0
    )[0]
    observe(warm, aircraft)  # JIT compile / cache load
    rows = []
    for scenario in scenarios:
        base_cpu, sim = cpu(lambda: simulate_touchdown(scenario, definition), repeats)
        for rate in (200.0, 50.0):
            flight, _ = record_flight(sim, scenario, suite, definition.cg_from_datum(scenario.cg_mac), rate=rate)
            for label, options in (
                ("default", ObserverOptions(ambient_temperature=scenario.ambient_temperature)),
                (
                    "lateral estimate off",
                    ObserverOptions(ambient_temperature=scenario.ambient_temperature, lateral_velocity="zero"),
                ),
            ):
                observer_cpu, loads = cpu(lambda: observe(flight, aircraft, options), repeats)
                landing = loads.landings[0]
                rows.append(
                    {
                        "kind": scenario.kind,
                        "rate_hz": rate,
                        "observer": label,
                        "simulated_s": landing.gears["MLG-L"].time[-1] - landing.contact_time,
                        "base_model_cpu_s": base_cpu,
                        "observer_cpu_s": observer_cpu,
                        "ratio": observer_cpu / base_cpu,
                    }
                )
    load = os.getloadavg()
    print(
        f"{OBSERVER_VERSION}, {platform.processor() or platform.machine()}, min of {repeats} runs, 1 core; "
        f"load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} (1 / 5 / 15 min) at the end"
    )
    print(
        f"{'kind':10s}{'rate':>6s}  {'observer':22s}{'sim s':>7s}{'base CPU s':>12s}{'observer CPU s':>16s}{'ratio':>7s}  target {TARGET} s"
    )
    for r in rows:
        verdict = (
            "PASS (goal)" if r["observer_cpu_s"] <= GOAL else "PASS" if r["observer_cpu_s"] <= TARGET else "NOT MET"
        )
        print(
            f"{r['kind']:10s}{r['rate_hz']:6.0f}  {r['observer']:22s}{r['simulated_s']:7.2f}{r['base_model_cpu_s']:12.3f}"
            f"{r['observer_cpu_s']:16.3f}{r['ratio']:7.2f}  {verdict}"
        )
    default = [r["observer_cpu_s"] for r in rows if r["observer"] == "default"]
    print(
        f"default observer: median {np.median(default):.3f} s, worst {max(default):.3f} s per touchdown "
        f"-> {120.0 / np.median(default):.0f} touchdowns/min on 2 cores"
    )
    out = ROOT / "bench" / "results"
    out.mkdir(parents=True, exist_ok=True)
    document = {"observer_version": OBSERVER_VERSION, "load_average": load, "rows": rows}
    (out / "observer.json").write_text(json.dumps(document, indent=1))
    print(f"wrote {out / 'observer.json'}")


if __name__ == "__main__":
    main()
