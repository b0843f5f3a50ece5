"""Fatigue engine benchmarks: rainflow counting speed and one flight's chain.

Run: ``.venv/bin/python bench/fatigue.py`` from the repository root. Prints a table and
writes ``bench/results/fatigue.json``. Targets (issue 3):

- counting a 1e6-point random walk (numpy seed 0): >= 40x faster than ``rainflow`` and no
  slower than pylife's fastest detector, output identical to ``rainflow``, timed as a caller
  that drops each result (no result of ours is alive while the contenders are timed);
- one flight (3 s at 1 kHz, six loads) through 50 hot spots x 36 planes, loads to per-plane
  damage: <= 50 ms on one core. Checked for every load history, including the stress case with
  0.1 % white noise (about 1e6 closed cycles); each case also gets a stage profile (plane
  stress, rainflow counting, mean stress + S-N + Miner) and its damage, both the closed cycles'
  alone and the assessed damage (closed + residue half cycles, ``FatigueModel.assess``), which
  holds the ground-air-ground cycle.

Everything runs on one core (BLAS threads pinned to 1 before numpy loads); times are the
minimum over repeats of this process's CPU time (the machine is shared; wall time of the
chain is reported too).
Counting and the chain are measured twice: with glibc's default allocator (as the worker runs),
then with freed memory kept for reuse (``mallopt``), which spares the page faults of fresh large
temporaries; all contenders run under the same setting.
"""

from __future__ import annotations

import argparse
import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import ctypes  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from models.fatigue import FatigueModel, HotSpotSet, count_cycles  # noqa: E402
from models.fatigue.rainflow import CountBuffers, advance_blocks  # noqa: E402

RESULTS = ROOT / "bench" / "results" / "fatigue.json"
SAMPLE_RATE = 1000.0  # Hz
CHAIN_TARGET_S = 0.050  # one flight, one core


def best_time(run, repeats: int, clock=time.perf_counter) -> tuple[float, float]:
    """(min, median) duration of ``run()`` over ``repeats`` calls, s."""
    times = []
    for _ in range(repeats):
        t0 = clock()
        run()
        times.append(clock() - t0)
    return min(times), float(np.median(times))


def canonical(rows: np.ndarray) -> np.ndarray:
    return rows[np.lexsort(rows.T[::-1])]


def keep_freed_memory() -> bool:
    """Ask glibc to reuse freed heap memory instead of returning it to the OS.

    Large numpy temporaries are otherwise mapped afresh on every call, and each first touch of
    a page faults (expensive in a VM). Affects every contender in this process alike.
    """
    try:
        libc = ctypes.CDLL(None)
        m_trim_threshold, m_mmap_threshold = -1, -3
        return bool(libc.mallopt(m_mmap_threshold, 256 << 20)) and bool(libc.mallopt(m_trim_threshold, 1 << 30))
    except (OSError, AttributeError):
        return False


def bench_counting() -> dict:
    import pylife.stress.rainflow as plrf
    import pylife.stress.rainflow.recorders as plrec
    import rainflow

    series = np.cumsum(np.random.default_rng(0).standard_normal(1_000_000))
    ours = count_cycles(series)
    reference = np.array([c[:3] for c in rainflow.extract_cycles(series)])
    identical = bool(
        np.array_equal(
            canonical(np.column_stack([ours.stress_range, ours.mean_stress, ours.count])),
            canonical(reference),
        )
    )
    n_cycles = len(ours)
    del ours, reference  # timed as a caller that drops each result: nothing of ours stays alive

    def pylife(detector):
        return lambda: detector(recorder=plrec.LoopValueRecorder()).process(series, flush=True)

    contenders = {
        "gearlife count_cycles": (lambda: count_cycles(series), 15),
        "pylife FourPointDetector": (pylife(plrf.FourPointDetector), 15),
        "pylife ThreePointDetector": (pylife(plrf.ThreePointDetector), 7),
        "pylife FKMDetector": (pylife(plrf.FKMDetector), 3),
        "rainflow 3.2 extract_cycles": (lambda: list(rainflow.extract_cycles(series)), 3),
    }
    times = {name: best_time(run, n, time.process_time) for name, (run, n) in contenders.items()}
    ours_s = times["gearlife count_cycles"][0]
    pylife_best = min(v[0] for k, v in times.items() if k.startswith("pylife"))
    return {
        "series": "cumsum(standard_normal(1e6)), numpy default_rng(0)",
        "cycles": n_cycles,
        "identical_to_rainflow": identical,
        "times_s": {k: {"min": v[0], "median": v[1]} for k, v in times.items()},
        "speedup_vs_rainflow": times["rainflow 3.2 extract_cycles"][0] / ours_s,
        "ratio_to_fastest_pylife": pylife_best / ours_s,
    }


def landing_loads(duration: float, noise: float, seed: int) -> np.ndarray:
    """Synthetic main-gear touchdown (n, 6): impact, spin-up and spring-back, lateral and
    torsional oscillation; white noise of ``noise`` x the peak of each load. N, N·m."""
    t = np.arange(int(duration * SAMPLE_RATE)) / SAMPLE_RATE
    after = np.clip(t - 0.2, 0.0, None)
    rebound = 1 + 0.3 * np.exp(-after / 0.3) * np.sin(19 * after)
    fz = 3.0e5 * (1 - np.exp(-after / 0.08)) * rebound
    spin_up = -1.5e5 * np.exp(-(((t - 0.3) / 0.05) ** 2))
    fx = spin_up + 4e4 * np.exp(-after / 0.4) * np.sin(75 * after)
    fy = 2e4 * np.sin(9.4 * t) * np.exp(-after)
    loads = np.column_stack([fx, fy, fz, 0.1 * fz * np.sin(4.4 * t), -0.5 * fx, 1e3 * np.sin(50 * t)])
    loads[t < 0.2] = 0.0  # airborne
    rng = np.random.default_rng(seed)
    return loads + noise * np.abs(loads).max(axis=0) * rng.standard_normal(loads.shape)


def stage_profile(model: FatigueModel, state, loads: np.ndarray) -> dict:
    """Minimum CPU time of each stage of ``model.flight``, s."""
    blocks = list(model.plane_stress_blocks(loads))
    _, closed = advance_blocks(state, iter(blocks))
    buffers = CountBuffers()  # reused from call to call, as FatigueModel.flight does
    stages = {
        "plane stress": lambda: all(block.size for block in model.plane_stress_blocks(loads, reuse=True)),
        "rainflow counting": lambda: advance_blocks(state, iter(blocks), buffers),
        "mean stress + S-N + Miner": lambda: model.cycle_damage(closed),
    }
    return {name: best_time(run, 10, time.process_time)[0] for name, run in stages.items()}


def bench_chain() -> dict:
    model = FatigueModel(HotSpotSet.load())
    n_hot_spots, n_planes = model.shape
    out = {"hot_spots": n_hot_spots, "planes": n_planes, "samples": 3000, "target_s": CHAIN_TARGET_S, "cases": {}}
    for label, noise in (("simulated (no noise)", 0.0), ("white noise 0.1 % of peak", 1e-3)):
        loads = landing_loads(3.0, noise, seed=1)
        resumed = model.flight(model.new_state(), landing_loads(3.0, noise, seed=2)).state
        step = model.flight(resumed, loads)
        alone = model.flight(model.new_state(), loads)
        cpu = best_time(lambda: model.flight(resumed, loads), 20, time.process_time)
        wall = best_time(lambda: model.flight(resumed, loads), 20)
        out["cases"][label] = {
            "cpu_s": {"min": cpu[0], "median": cpu[1]},
            "wall_s": {"min": wall[0], "median": wall[1]},
            "target_met": cpu[0] <= CHAIN_TARGET_S,
            "stage_cpu_s": stage_profile(model, resumed, loads),
            "closed_cycles": step.n_closed_cycles,
            "state_json_bytes": len(json.dumps(step.state.to_json())),
            "max_plane_damage_closed_cycles": float(step.damage.max()),
            "max_plane_damage_closed_cycles_flight_alone": float(alone.damage.max()),
            "gear_damage_assessed_flight_alone": model.assess(alone.damage, alone.state, 1).gear_damage,
        }
    return out


def main() -> None:
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # no options; --help
    runs = {"default allocator": bench_counting()}
    chains = {"default allocator": bench_chain()}  # as the worker runs it
    if keep_freed_memory():
        runs["freed memory kept (mallopt)"] = bench_counting()
        chains["freed memory kept (mallopt)"] = bench_chain()
    for label, counting in runs.items():
        print_counting(label, counting)
    for label, chain in chains.items():
        chain["allocator"] = label
        print_chain(chain)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(
        json.dumps(
            {
                "machine": {
                    "python": platform.python_version(),
                    "numpy": np.__version__,
                    "processor": platform.processor() or platform.machine(),
                    "cores": os.cpu_count(),
                    "load_average": os.getloadavg(),
                },
                "counting": runs,
                "chain": chains,
            },
            indent=1,
        )
        + "\n"
    )
    print(f"wrote {RESULTS.relative_to(ROOT)}")


def print_counting(label: str, counting: dict) -> None:
    print(f"Rainflow counting, 1e6-point random walk (seed 0), one core, {label}")
    print(f"{'implementation':32s} {'min ms':>9s} {'median ms':>10s} {'x ours':>8s}")
    ours = counting["times_s"]["gearlife count_cycles"]["min"]
    for name, t in counting["times_s"].items():
        ms = (t["min"] * 1e3, t["median"] * 1e3)
        print(f"{name:32s} {ms[0]:9.1f} {ms[1]:10.1f} {t['min'] / ours:8.1f}")
    print(f"identical to rainflow: {counting['identical_to_rainflow']}, cycles {counting['cycles']}")
    print(
        f"speed-up vs rainflow {counting['speedup_vs_rainflow']:.1f}x (target >= 40), "
        f"fastest pylife / ours {counting['ratio_to_fastest_pylife']:.2f} (target >= 1)"
    )
    print()


def print_chain(chain: dict) -> None:
    print(
        f"One flight: {chain['hot_spots']} hot spots x {chain['planes']} planes, "
        f"{chain['samples']} samples (3 s at 1 kHz), loads -> per-plane damage, "
        f"{chain['allocator']}"
    )
    target_ms = chain["target_s"] * 1e3
    print(
        f"{'load history':28s} {'cpu min ms':>11s} {'cpu med ms':>11s} {'wall min ms':>12s} "
        f"{f'<= {target_ms:.0f} ms':>10s} {'cycles':>8s} {'state B':>8s}"
    )
    for label, c in chain["cases"].items():
        print(
            f"{label:28s} {c['cpu_s']['min'] * 1e3:11.1f} {c['cpu_s']['median'] * 1e3:11.1f} "
            f"{c['wall_s']['min'] * 1e3:12.1f} {'PASS' if c['target_met'] else 'NOT MET':>10s} "
            f"{c['closed_cycles']:8d} {c['state_json_bytes']:8d}"
        )
    print(f"target: <= {target_ms:.0f} ms CPU (min) on one core, every load history")
    print()
    stages = list(next(iter(chain["cases"].values()))["stage_cpu_s"])
    print(f"{'stage profile, cpu min ms':28s} " + " ".join(f"{s:>26s}" for s in stages))
    for label, c in chain["cases"].items():
        print(f"{label:28s} " + " ".join(f"{c['stage_cpu_s'][s] * 1e3:26.1f}" for s in stages))
    print()
    columns = {
        "max_plane_damage_closed_cycles": "closed, after a flight",
        "max_plane_damage_closed_cycles_flight_alone": "closed, flight alone",
        "gear_damage_assessed_flight_alone": "assessed, flight alone",
    }
    print(f"{'damage, max over hot spots x planes':36s} " + " ".join(f"{h:>23s}" for h in columns.values()))
    for label, c in chain["cases"].items():
        print(f"{label:36s} " + " ".join(f"{c[k]:23.3e}" for k in columns))
    print(
        "closed: closed cycles only (what the worker adds per flight; after a flight it includes that flight's\n"
        "landing cycle, closed by this touchdown); assessed: FatigueModel.assess, closed cycles + residue half\n"
        "cycles (the residue holds the ground-air-ground cycle)"
    )


if __name__ == "__main__":
    main()
