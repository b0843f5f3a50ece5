"""Base-model benchmark: CPU time and peaks per simulated 3 s touchdown, before/after in one run.

Run: ``.venv/bin/python bench/synth.py [--repeats N] [--before COMMIT] [--convergence]`` from the repository
root. Prints a table and writes ``bench/results/synth.json``. Target (issue 8): <= 0.2 s CPU per 3 s touchdown
on one core. "before" is the model at ``--before`` (default 0a967b2, main when issue 8's third session started:
v1.2 physics, semi-implicit Euler at 0.4 ms), checked out in a temporary ``git worktree``; "after" is this
working tree. Both sides run the same measuring code (:data:`CHILD`) in fresh interpreters, alternately
``--repeats`` times (the machine is shared: the ratio, measured in the same run, is the robust figure; each
side's CPU time is its minimum over the repeats, after a warm-up that pays the JIT compile). Peaks per
scenario of both sides are printed (the issue-8 before/after table); ``--convergence`` adds, for "after", the
largest peak difference against a run at 1/32 of the step recorded every step. The first-call cost of the
compiled kernels (JIT compile with an empty numba cache, and loading the cache) is measured apart.

One core (BLAS threads pinned to 1 before numpy loads); CPU time of the child process. The scenarios use
the ``LandingScenario`` lift dump (1 g to 0.25 g over 1.5 s from 0.3 s after contact) unless they name
another; "abrupt dump" keeps the v1 default (to 0 g over 1 s) as a record of the settling overshoot it causes.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import timeit  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from models.flight_data.parameters import G0  # noqa: E402
from models.gear import (  # noqa: E402
    MAXIMUM_LANDING_WEIGHT,
    LandingScenario,
    limit_landing,
    load_gear_definition,
    simulate_drop_test,
)
from models.gear.dynamics import GearDynamics, integrate  # noqa: E402
from models.gear.gear_forces import GearForces  # noqa: E402
from models.gear.simulation import build_touchdown  # noqa: E402

RESULTS = ROOT / "bench" / "results" / "synth.json"
CPU_TARGET = 0.2  # s per 3 s touchdown
BEFORE_COMMIT = "0a967b2"  # main at the start of issue 8's third session (v1.2, semi-implicit Euler 0.4 ms)
D = np.radians
BASE = dict(mass=60000.0, cg_mac=0.25, pitch=D(6.0), roll=0.0, yaw=0.0, groundspeed=60.0, sink_speed=1.5, duration=3.0)
SCENARIOS = {
    "level 0.5 m/s": dict(kind="level", sink_speed=0.5),
    "level 0.5 m/s, abrupt dump (0 g in 1 s)": dict(
        kind="level", sink_speed=0.5, lift_ratio_final=0.0, lift_dump_duration=1.0
    ),
    "level 1.5 m/s": dict(kind="level"),
    "level 2.0 m/s": dict(kind="level", sink_speed=2.0),
    "level 3.05 m/s, 64.5 t, lift 1 g": limit_landing().to_dict(),
    "one-gear, roll 5 deg": dict(kind="one_gear", roll=D(5.0)),
    "side-load, crab 5 deg": dict(kind="side_load", yaw=D(5.0)),
    "side-load, drift 2 m/s": dict(kind="side_load", lateral_speed=2.0),
    "side-load 0.89 m/s, crab 3, drift 1": dict(kind="side_load", sink_speed=0.89, yaw=D(3.0), lateral_speed=1.0),
    "rebound, 2.5 m/s, lift dump late": dict(
        kind="rebound", sink_speed=2.5, lift_ratio_final=0.6, lift_dump_delay=0.8, lift_dump_duration=1.5
    ),
    "rebound, 1.5 m/s, dump at 1.5 s": dict(kind="rebound", lift_dump_delay=1.5),
    "level, rough runway ISO B": dict(kind="level", runway="synthetic_rough_iso_b"),
}


#: measuring code run in a fresh interpreter inside the tree under test: argv[1] JSON {scenarios, repeats,
#: convergence}; prints one JSON line {scenario: {cpu_s, time_step_s, peaks, main_gear_vertical[, convergence]}}
CHILD = r"""
import json, sys, time
import numpy as np
from models.gear import LandingScenario, simulate_touchdown

FIRST_IMPACT_WINDOW = 0.3  # s after first main-gear contact
job = json.loads(sys.argv[1])


def peak_loads(result):
    out = {}
    for pos, load in result.axle_load.items():
        out[pos] = {
            "Fz_max_kN": load[:, 2].max() / 1e3,
            "Fx_min_kN": load[:, 0].min() / 1e3,
            "Fx_max_kN": load[:, 0].max() / 1e3,
            "Fy_absmax_kN": np.abs(load[:, 1]).max() / 1e3,
            "stroke_max_m": float(result.strut_stroke[pos].max()),
        }
    return out


def main_gear_vertical(result):
    total = sum(load[:, 2] for load in result.axle_load.values())
    after = result.time - result.first_contact_time
    first = (after >= 0.0) & (after <= FIRST_IMPACT_WINDOW)
    on_ground = sum(result.tyre_vertical_force.values()) > 0.0
    airborne = ~on_ground[np.flatnonzero(on_ground)[0]:]
    return {
        "first_impact_kN": total[first].max() / 1e3,
        "overall_kN": total.max() / 1e3,
        "overall_peak_after_contact_s": float(after[np.argmax(total)]),
        "airborne_after_contact_s": float(airborne.sum() * (result.time[1] - result.time[0])),
    }


def peak_array(result):
    return np.array([[l[:, 2].max(), -l[:, 0].min(), l[:, 0].max(), np.abs(l[:, 1]).max()] for l in result.axle_load.values()])


scenarios = {name: LandingScenario(**spec) for name, spec in job["scenarios"].items()}
simulate_touchdown(next(iter(scenarios.values())))  # warm-up: JIT compile or cache load
rows = {}
for name, scenario in scenarios.items():
    best = float("inf")
    for _ in range(job["repeats"]):
        start = time.process_time()
        result = simulate_touchdown(scenario)
        best = min(best, time.process_time() - start)
    row = {"cpu_s": best, "time_step_s": result.info["time_step"], "peaks": peak_loads(result),
           "main_gear_vertical": main_gear_vertical(result)}
    if job["convergence"]:
        reference = simulate_touchdown(scenario, time_step=result.info["time_step"] / 32, output_rate=None)
        p, r = peak_array(result), peak_array(reference)
        significant = r > 0.05 * r.max()
        row["convergence_max_error_pct"] = float(np.where(significant, np.abs(p / r - 1.0), 0.0).max() * 100)
    rows[name] = row
print(json.dumps(rows))
"""


def run_child(tree: Path, scenarios: dict, repeats: int, convergence: bool) -> dict:
    """:data:`CHILD` in a fresh interpreter with ``tree`` first on the path (one core, BLAS pinned)."""
    job = json.dumps({"scenarios": scenarios, "repeats": repeats, "convergence": convergence})
    env = {**os.environ, "PYTHONPATH": str(tree), "PYTHONDONTWRITEBYTECODE": "1"}
    out = subprocess.run(
        [sys.executable, "-c", CHILD, job], cwd=tree, env=env, capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def bench_touchdowns(before_commit: str, repeats: int, convergence: bool) -> tuple[list[dict], str]:
    """Before (``before_commit`` in a temporary worktree) and after (this tree), alternately ``repeats`` times;
    per scenario the minimum CPU time of each side. Returns the rows and the resolved commit."""
    scenarios = {name: LandingScenario(**{**BASE, **changes}).to_dict() for name, changes in SCENARIOS.items()}
    commit = subprocess.run(
        ["git", "rev-parse", "--short", before_commit], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.strip()
    sides: dict[str, list[dict]] = {"before": [], "after": []}
    with tempfile.TemporaryDirectory() as parent:
        worktree = Path(parent) / "before"
        subprocess.run(["git", "worktree", "add", "-q", "--detach", str(worktree), commit], cwd=ROOT, check=True)
        try:
            for k in range(repeats):
                sides["before"].append(run_child(worktree, scenarios, 1, False))
                sides["after"].append(run_child(ROOT, scenarios, 1, convergence and k == 0))
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(worktree)], cwd=ROOT, check=True)
    rows = []
    for name in scenarios:
        row: dict = {"scenario": name}
        for side, runs in sides.items():
            best = min(runs, key=lambda run: run[name]["cpu_s"])[name]
            row[side] = {**runs[0][name], "cpu_s": best["cpu_s"]}
        rows.append(row)
    return rows, commit


FIRST_CALL = """
import time
t0 = time.process_time()
from models.gear import limit_landing, simulate_touchdown
simulate_touchdown(limit_landing(duration=0.01))
t1 = time.process_time()
simulate_touchdown(limit_landing(duration=0.01))
print(t1 - t0 - (time.process_time() - t1))
"""


def first_call_cost() -> dict:
    """CPU s of the first touchdown in a fresh interpreter beyond a warm one: JIT compile and cache load."""

    def run(env: dict) -> float:
        out = subprocess.run(
            [sys.executable, "-c", FIRST_CALL], cwd=ROOT, env={**os.environ, **env}, capture_output=True, text=True
        )
        return float(out.stdout.strip().splitlines()[-1])

    with tempfile.TemporaryDirectory() as empty:
        compile_s = run({"NUMBA_CACHE_DIR": empty})
        cached_s = run({"NUMBA_CACHE_DIR": empty})
    return {"jit_compile_s": compile_s, "cached_load_s": cached_s}


def bench_evaluation() -> dict:
    """Per-call CPU cost (us) of the pieces of one force evaluation at a loaded state (this tree)."""
    scenario = LandingScenario(**{**BASE, "kind": "level", "duration": 0.2})
    gear_model, forces, base_forces, q0, v0 = build_touchdown(scenario, load_gear_definition())
    dynamics = GearDynamics(forces, base_forces)
    state = {}
    integrate(
        dynamics,
        q0,
        v0,
        0.15,
        5e-4,
        lambda i, t, q, v, a: state.update(q=q.copy(), v=v.copy()),
    )
    q, v = state["q"], state["v"]
    model, data = gear_model.model, gear_model.data
    tau, fext = forces.evaluate(q, v)

    def us(call, number=3000):
        return min(timeit.repeat(call, number=number, repeat=3, timer=time.process_time)) / number * 1e6

    reference = GearForces(gear_model, forces.runway, scenario.ambient_temperature, backend="numpy")
    return {
        "acceleration (one force evaluation)": us(lambda: dynamics.acceleration(q, v, 0.1)),
        "  gear forces, compiled (incl. forwardKinematics)": us(lambda: forces.evaluate(q, v)),
        "  gear forces, numpy reference (before)": us(lambda: reference.evaluate(q, v), 300),
        "    forwardKinematics": us(lambda: pin.forwardKinematics(model, data, q, v)),
        "    tyre contact (6 wheels, numpy)": us(reference._tyre_contact, 300),
        "  airframe controllers": us(lambda: base_forces(tau, q, v, 0.1)),
        "  aba": us(lambda: pin.aba(model, data, q, v, tau, fext)),
        "rnea (recording)": us(lambda: pin.rnea(model, data, q, v, np.zeros(model.nv), fext)),
    }


def drop_test() -> dict:
    definition = load_gear_definition()
    gear = definition.main_gears["MLG-L"]
    mass = definition.static_load_shares(0.25)["MLG-L"] * MAXIMUM_LANDING_WEIGHT
    drop = simulate_drop_test(gear, mass, 3.05)
    return {
        "dropped_mass_kg": mass,
        "efficiency": drop.shock_absorber_efficiency,
        "strut_energy_kJ": drop.strut_energy / 1e3,
        "kinetic_energy_kJ": 0.5 * mass * 3.05**2 / 1e3,
        "max_stroke_m": float(drop.stroke.max()),
        "reaction_factor": drop.vertical_ground_load.max() / (mass * G0),
    }


def gear_peaks(side: dict) -> dict:
    """Largest of both main gears: Fz, spin-up drag, spring-back (forward), |Fy| (kN), stroke (m)."""
    gears = side["peaks"].values()
    return {
        "Fz": max(g["Fz_max_kN"] for g in gears),
        "drag": max(-g["Fx_min_kN"] for g in gears),
        "fwd": max(g["Fx_max_kN"] for g in gears),
        "Fy": max(g["Fy_absmax_kN"] for g in gears),
        "stroke": max(g["stroke_max_m"] for g in gears),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="alternate before/after child runs")
    parser.add_argument("--before", default=BEFORE_COMMIT, help="commit of the before model")
    parser.add_argument("--convergence", action="store_true", help="after: peaks against a 1/32-step run")
    args = parser.parse_args()
    load = os.getloadavg()
    rows, commit = bench_touchdowns(args.before, args.repeats, args.convergence)
    evaluation = bench_evaluation()
    first_call = first_call_cost()
    drop = drop_test()
    print(f"before = {commit}, after = this tree; min CPU of {args.repeats} alternating runs; load {load[0]:.1f}")
    print(
        f"{'scenario (3 s simulated)':40s} {'CPU bef':>7s} {'CPU aft':>7s} {'ratio':>5s}  {'Fz max kN':>11s}"
        f" {'drag kN':>9s} {'fwd kN':>9s} {'|Fy| kN':>9s} {'stroke m':>11s} {'sum Fz kN':>9s} {'air s':>9s}"
        + ("  conv %" if args.convergence else "")
    )
    for row in rows:
        b, a = row["before"], row["after"]
        pb, pa = gear_peaks(b), gear_peaks(a)
        vb, va = b["main_gear_vertical"], a["main_gear_vertical"]
        print(
            f"{row['scenario']:40s} {b['cpu_s']:7.3f} {a['cpu_s']:7.3f} {a['cpu_s'] / b['cpu_s']:5.2f}"
            f"  {pb['Fz']:5.0f}/{pa['Fz']:<5.0f} {pb['drag']:4.0f}/{pa['drag']:<4.0f} {pb['fwd']:4.0f}/{pa['fwd']:<4.0f}"
            f" {pb['Fy']:4.0f}/{pa['Fy']:<4.0f} {pb['stroke']:5.3f}/{pa['stroke']:<5.3f}"
            f" {vb['overall_kN']:4.0f}/{va['overall_kN']:<4.0f}"
            f" {vb['airborne_after_contact_s']:4.2f}/{va['airborne_after_contact_s']:<4.2f}"
            + (f"  {a['convergence_max_error_pct']:6.2f}" if args.convergence else "")
        )
    print(
        "(before/after; peaks: the larger of the two main gears; sum Fz: both main-gear axles; air s: airborne after"
        " first contact; conv %: largest peak difference against a run at 1/32 of the step)"
    )
    print("\nper-call CPU cost at a loaded state, this tree (us):")
    for name, value in evaluation.items():
        print(f"  {name:48s} {value:7.1f}")
    print(
        f"\nfirst call in a fresh interpreter (not in the per-flight figures): JIT compile {first_call['jit_compile_s']:.1f} s"
        f" (empty numba cache), {first_call['cached_load_s']:.2f} s with the cache"
    )
    print(
        f"\ndrop test MLG at 3.05 m/s, {drop['dropped_mass_kg']:.0f} kg: efficiency {drop['efficiency']:.3f}, "
        f"strut {drop['strut_energy_kJ']:.1f} kJ of {drop['kinetic_energy_kJ']:.1f} kJ, max stroke {drop['max_stroke_m']:.3f} m, "
        f"reaction factor {drop['reaction_factor']:.2f}"
    )
    worst = max(r["after"]["cpu_s"] for r in rows)
    total_before, total_after = (sum(r[side]["cpu_s"] for r in rows) for side in ("before", "after"))
    print(
        f"\nworst CPU per 3 s touchdown {worst:.3f} s (target <= {CPU_TARGET} s): {'PASS' if worst <= CPU_TARGET else 'FAIL'};"
        f" all scenarios after/before {total_after / total_before:.2f} ({total_before / total_after:.1f}x faster);"
        f" {2 * 60 / worst:.0f} touchdowns/min on 2 cores"
    )
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(
        json.dumps(
            {
                "python": platform.python_version(),
                "pinocchio": pin.__version__,
                "machine": platform.machine(),
                "cpu_target_s": CPU_TARGET,
                "before_commit": commit,
                "load_average": load,
                "touchdowns": rows,
                "evaluation_us": evaluation,
                "first_call_s": first_call,
                "drop_test": drop,
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
