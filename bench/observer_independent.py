"""Loads observer against an independent truth: touchdowns flown in JSBSim (issue 9, "Independent truth").

Run: ``.venv/bin/python bench/observer_independent.py [per_kind] [seed]`` from the repository root (default
5 touchdowns of each kind, seed 9_2026). Flies the touchdowns (``bench/jsbsim_touchdowns.py``: JSBSim's
737, BOGEY point-contact gears), writes their QAR files as ``gearlife synth`` does, runs ``gearlife
observe`` (the CLI, in a subprocess) on each with the aircraft definition built from the 737's published
XML values only, and compares the observed main-gear loads in body axes with JSBSim's gear forces.
Prints per kind and rate the median / P95 / worst |peak error| (% of the true peak, same-sign extreme,
whole record) and nRMS (RMS of the difference over the true max |F|), writes
``bench/results/observer_independent.json``.

Compared: Fz (the strut force: JSBSim's spring-damper, which the tabulated linear strut reproduces) and Fy
(JSBSim's Pacejka side-force coefficient x load against the Fiala tyre with the same load-proportional slope,
``cornering_stiffness_per_load``; meaningful where the tyres slip sideways, the crab kind). Fx is reported but not comparable at the impact: JSBSim
has no wheel inertia, so no spin-up drag, only rolling friction x load; the observer's wheel spins up.
Moments are not compared: JSBSim applies each gear force at a single contact point.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"

import csv  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.jsbsim_touchdowns import KINDS, draw_touchdowns, read_truth, write_touchdowns  # noqa: E402
from bench.observer_accuracy import _peak_error  # noqa: E402
from models.gear import MAIN_GEAR_POSITIONS  # noqa: E402

#: touchdown seed of the study (the test uses another)
SEED = 9_2026
RATES = (200.0, 50.0)
#: compared components (body axes) and their column in the loads CSV / truth
COMPONENTS = {"Fx": 0, "Fy": 1, "Fz": 2}
#: a component whose true peak is below this share of the gear's Fz peak has no meaningful relative error
MEANINGFUL_SHARE = 0.05


def observe_cli(files: list[Path], aircraft: Path, out: Path) -> None:
    """``gearlife observe FILES --aircraft DEF --out CSV`` in a subprocess (the installed command)."""
    command = [str(ROOT / ".venv" / "bin" / "gearlife"), "observe", *map(str, files), "--aircraft", str(aircraft)]
    subprocess.run([*command, "--out", str(out)], check=True, capture_output=True, text=True)


def read_loads_csv(path: Path) -> dict[tuple[str, str], tuple[np.ndarray, np.ndarray]]:
    """(file name, gear) -> (time s, (n, 3) Fx Fy Fz body axes N) of each file's first landing, from the CSV."""
    with path.open() as f:
        rows = [r for r in csv.reader(line for line in f if not line.startswith("#"))]
    header = rows[0]
    k_time = header.index("Time [s]")
    k_body = [header.index(f"{c} body [N]") for c in COMPONENTS]
    series: dict[tuple[str, str], list[list[float]]] = {}
    for r in rows[1:]:
        if r[1] == "1":
            series.setdefault((r[0], r[2]), []).append([float(r[k_time]), *(float(r[k]) for k in k_body)])
    return {key: (np.array(v)[:, 0], np.array(v)[:, 1:]) for key, v in series.items()}


def gear_errors(time_obs: np.ndarray, observed: np.ndarray, time_true: np.ndarray, true: np.ndarray) -> dict:
    """Peak error and nRMS per component over the observed window; None where the true peak is too small."""
    inside = (time_true >= time_obs[0]) & (time_true <= time_obs[-1])
    fz_peak = np.abs(true[inside, 2]).max()
    out = {}
    for component, k in COMPONENTS.items():
        on_obs = np.interp(time_obs, time_true, true[:, k])
        error, peak = _peak_error(observed[:, k], true[inside, k])
        scale = np.abs(on_obs).max()
        meaningful = abs(peak) >= MEANINGFUL_SHARE * fz_peak
        out[component] = {
            "peak_error": error if meaningful else None,
            "nrms": float(np.sqrt(np.mean((observed[:, k] - on_obs) ** 2)) / scale) if meaningful else None,
            "true_peak": peak,
        }
    return out


def run(per_kind: int, seed: int, work: Path) -> list[dict]:
    """Fly, record at each rate, observe through the CLI, compare."""
    touchdowns = draw_touchdowns(per_kind, seed)
    rows = []
    for rate in RATES:
        folder = work / f"{rate:.0f}Hz"
        manifest = write_touchdowns(folder, touchdowns, rate=rate)
        for entry in manifest["touchdowns"]:
            if "error" in entry:
                rows.append({"name": entry["kind"], "kind": entry["kind"], "rate": rate, "error": entry["error"]})
        flown = [t for t, e in zip(touchdowns, manifest["touchdowns"], strict=True) if "error" not in e]
        qar = [folder / f"{t.name}.qar.h5" for t in flown]
        start = time.time()
        try:
            observe_cli(qar, folder / "aircraft.json", folder / "loads.csv")
        except subprocess.CalledProcessError as exc:
            raise SystemExit(f"gearlife observe failed at {rate} Hz: {exc.stderr[-2000:]}") from None
        observed = read_loads_csv(folder / "loads.csv")
        for touchdown, path in zip(flown, qar, strict=True):
            t_true, true = read_truth(folder / f"{touchdown.name}.truth.h5")
            row: dict = {"name": touchdown.name, "kind": touchdown.kind, "rate": rate}
            if (path.name, MAIN_GEAR_POSITIONS[0]) not in observed:
                rows.append({**row, "error": "no landing observed"})
                continue
            row["gears"] = {p: gear_errors(*observed[(path.name, p)], t_true, true[p]) for p in MAIN_GEAR_POSITIONS}
            rows.append(row)
        print(f"{rate:.0f} Hz: observed {len(flown)} files through the CLI, {time.time() - start:.1f} s wall")
    return rows


def summarise(rows: list[dict]) -> dict:
    """Median / P95 / worst |error| per rate, kind (and all kinds) and component."""
    summary: dict = {}
    for rate in RATES:
        for kind in (*KINDS, "all"):
            selected = [r for r in rows if r["rate"] == rate and kind in (r["kind"], "all") and "gears" in r]
            failed = sum(1 for r in rows if r["rate"] == rate and kind in (r["kind"], "all") and "error" in r)
            entry: dict = {"touchdowns": len(selected), "failed": failed}
            for component in COMPONENTS:
                for metric in ("peak_error", "nrms"):
                    values = np.abs(
                        [
                            v
                            for r in selected
                            for p in MAIN_GEAR_POSITIONS
                            if (v := r["gears"][p][component][metric]) is not None
                        ]
                    )
                    entry[f"{component} {metric}"] = (
                        {
                            "n": int(values.size),
                            "median": float(np.median(values)),
                            "p95": float(np.percentile(values, 95)),
                            "worst": float(values.max()),
                        }
                        if values.size
                        else None
                    )
            summary[f"{rate:.0f} Hz {kind}"] = entry
    return summary


def print_table(summary: dict) -> None:
    print("|error| %, median / P95 / worst over touchdowns x 2 main gears (n = gears with a meaningful true peak)")
    columns = [f"{c} {m}" for c in COMPONENTS for m in ("peak_error", "nrms")]
    print(f"{'rate kind':18s}{'ok/failed':>10s}" + "".join(f"{c:>24s}" for c in columns))
    for name, entry in summary.items():
        cells = []
        for c in columns:
            s = entry[c]
            cells.append(
                f"{100 * s['median']:5.1f}/{100 * s['p95']:5.1f}/{100 * s['worst']:5.1f} n{s['n']}" if s else "-"
            )
        print(f"{name:18s}{entry['touchdowns']:>6d}/{entry['failed']:<3d}" + "".join(f"{c:>24s}" for c in cells))


def main() -> None:
    per_kind = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else SEED
    start = time.time()
    with tempfile.TemporaryDirectory() as tmp:
        rows = run(per_kind, seed, Path(tmp))
    summary = summarise(rows)
    print(f"{per_kind} JSBSim touchdowns per kind (seed {seed}), rates {RATES}, {time.time() - start:.0f} s wall")
    print(f"load average {os.getloadavg()[0]:.1f}")
    print_table(summary)
    out = ROOT / "bench" / "results"
    out.mkdir(parents=True, exist_ok=True)
    document = {"seed": seed, "per_kind": per_kind, "summary": summary, "rows": rows}
    (out / "observer_independent.json").write_text(json.dumps(document, indent=1, default=float))
    print(f"wrote {out / 'observer_independent.json'}")


if __name__ == "__main__":
    main()
