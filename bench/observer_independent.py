"""Loads observer against an independent truth: touchdowns flown in JSBSim (issue 9, "Independent truth").

Run: ``.venv/bin/python bench/observer_independent.py [per_kind] [seed]`` from the repository root (default
5 touchdowns of each kind, seed 9_2026). Flies the touchdowns (``bench/jsbsim_touchdowns.py``: JSBSim's
737, BOGEY point-contact gears), writes their QAR files as ``gearlife synth`` does, runs ``gearlife
observe`` (the CLI, in a subprocess) on each with the aircraft definition built from the 737's published
XML values only, and again in process with the observer's radio-altitude contact alignment, and compares the
observed main-gear loads in body axes with JSBSim's gear forces. Records at 200 and 50 Hz, and at 50 Hz with
the suite's white noise. Prints per record, condition and kind the median / P95 / worst |peak error| (% of
the true peak, same-sign extreme, whole record) and nRMS (RMS of the difference over the true max |F|), Fx
after the spin-up and the observer's spin-up Fx (both in % of the gear's Fz peak), writes
``bench/results/observer_independent.json``.

Compared: Fz (the strut force: JSBSim's spring-damper, which the tabulated linear strut reproduces) and Fy
(JSBSim's Pacejka side-force coefficient x load against the Fiala tyre with the same load-proportional slope,
``cornering_stiffness_per_load``; meaningful where the tyres slip sideways, the crab kind). Fx has no
meaningful relative peak error (JSBSim's is rolling friction x load, < 5 % of Fz): JSBSim has no wheel
inertia, so no spin-up drag; the observer's wheel spins up.
Moments are not compared: JSBSim applies each gear force at a single contact point.
"""

from __future__ import annotations

import argparse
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
from models.flight_data import read_flight_file  # noqa: E402
from models.gear import MAIN_GEAR_POSITIONS  # noqa: E402
from models.observer import ObserverOptions, load_aircraft_definition, observe  # noqa: E402

#: touchdown seed of the study (the test uses another)
SEED = 9_2026
#: recordings: label -> (primary rate Hz, the standard suite's white noise)
RECORDS = {"200 Hz": (200.0, False), "50 Hz": (50.0, False), "50 Hz noise": (50.0, True)}
#: compared components (body axes) and their column in the loads CSV / truth
COMPONENTS = {"Fx": 0, "Fy": 1, "Fz": 2}
#: observer runs: the CLI with its defaults, and in process with the radio-altitude contact alignment
CONDITIONS: dict[str, ObserverOptions | None] = {
    "cli": None,
    "radio-altitude alignment": ObserverOptions(contact_alignment="radio_altitude"),
}
METRICS = ("Fz peak", "Fz nrms", "Fy peak", "Fy nrms", "Fx peak", "Fx rolling /Fz", "Fx spin-up /Fz")
#: Fx of the observer's wheel spin-up: the first this long after a gear's first contact, s
SPIN_UP = 0.1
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
    """Metric -> relative error (None where the true peak is too small to give one), over the observed window.

    Per component: ``peak`` (same-sign extreme) and ``nrms``. Fx besides, in % of the gear's Fz peak: ``Fx
    rolling`` the RMS difference from :data:`SPIN_UP` after the first contact on (both rolling friction x
    load), ``Fx spin-up`` the observed |Fx| extreme within it (JSBSim has none)."""
    inside = (time_true >= time_obs[0]) & (time_true <= time_obs[-1])
    fz_peak = np.abs(true[inside, 2]).max()
    out: dict = {}
    for component, k in COMPONENTS.items():
        on_obs = np.interp(time_obs, time_true, true[:, k])
        error, peak = _peak_error(observed[:, k], true[inside, k])
        meaningful = abs(peak) >= MEANINGFUL_SHARE * fz_peak
        out[f"{component} peak"] = error if meaningful else None
        out[f"{component} nrms"] = (
            float(np.sqrt(np.mean((observed[:, k] - on_obs) ** 2)) / np.abs(on_obs).max()) if meaningful else None
        )
    contact = time_true[np.flatnonzero(true[:, 2] > 0.0)[0]]
    rolling = time_obs >= contact + SPIN_UP
    fx_true = np.interp(time_obs, time_true, true[:, 0])
    out["Fx rolling /Fz"] = float(np.sqrt(np.mean((observed[rolling, 0] - fx_true[rolling]) ** 2)) / fz_peak)
    out["Fx spin-up /Fz"] = float(np.abs(observed[~rolling & (time_obs >= contact), 0]).max() / fz_peak)
    return out


def _compare(rows: list, flown: list, qar: list, folder: Path, record: str, condition: str, observed: dict) -> None:
    for touchdown, path in zip(flown, qar, strict=True):
        t_true, true = read_truth(folder / f"{touchdown.name}.truth.h5")
        row: dict = {"name": touchdown.name, "kind": touchdown.kind, "record": record, "condition": condition}
        if (path.name, MAIN_GEAR_POSITIONS[0]) not in observed:
            rows.append({**row, "error": "no landing observed"})
            continue
        row["gears"] = {p: gear_errors(*observed[(path.name, p)], t_true, true[p]) for p in MAIN_GEAR_POSITIONS}
        rows.append(row)


def observe_in_process(qar: list[Path], aircraft: Path, options: ObserverOptions) -> dict:
    """As :func:`read_loads_csv` gives them, from ``models.observer.observe`` with ``options``."""
    definition = load_aircraft_definition(aircraft)
    observed = {}
    for path in qar:
        landings = observe(read_flight_file(path), definition, options).landings
        if landings:
            for position, gear in landings[0].gears.items():
                observed[(path.name, position)] = (gear.time, gear.axle_load_body[:, :3])
    return observed


def run(per_kind: int, seed: int, work: Path) -> list[dict]:
    """Fly, record as :data:`RECORDS`, observe through the CLI (and in process with other options), compare."""
    touchdowns = draw_touchdowns(per_kind, seed)
    rows: list[dict] = []
    for record, (rate, noise) in RECORDS.items():
        folder = work / record.replace(" ", "_")
        manifest = write_touchdowns(folder, touchdowns, rate=rate, noise=noise)
        for entry in manifest["touchdowns"]:
            if "error" in entry:
                for condition in CONDITIONS:
                    rows.append(
                        {"kind": entry["kind"], "record": record, "condition": condition, "error": entry["error"]}
                    )
        flown = [t for t, e in zip(touchdowns, manifest["touchdowns"], strict=True) if "error" not in e]
        qar = [folder / f"{t.name}.qar.h5" for t in flown]
        for condition, options in CONDITIONS.items():
            start = time.time()
            if options is None:
                try:
                    observe_cli(qar, folder / "aircraft.json", folder / "loads.csv")
                except subprocess.CalledProcessError as exc:
                    raise SystemExit(f"gearlife observe failed ({record}): {exc.stderr[-2000:]}") from None
                observed = read_loads_csv(folder / "loads.csv")
            else:
                observed = observe_in_process(qar, folder / "aircraft.json", options)
            _compare(rows, flown, qar, folder, record, condition, observed)
            print(f"{record} {condition}: {len(flown)} files observed, {time.time() - start:.1f} s wall")
    return rows


def _statistics(values: np.ndarray) -> dict | None:
    if not values.size:
        return None
    return {"n": int(values.size), "median": float(np.median(values)), "p95": float(np.percentile(values, 95)),
            "worst": float(values.max())}  # fmt: skip


def summarise(rows: list[dict]) -> dict:
    """Median / P95 / worst |error| per record, condition, kind (and all kinds) and metric."""
    summary: dict = {}
    for record in RECORDS:
        for condition in CONDITIONS:
            for kind in (*KINDS, "all"):
                chosen = [r for r in rows if (r["record"], r["condition"]) == (record, condition)]
                chosen = [r for r in chosen if kind in (r["kind"], "all")]
                selected = [r for r in chosen if "gears" in r]
                entry: dict = {"touchdowns": len(selected), "failed": len(chosen) - len(selected)}
                for metric in METRICS:
                    values = [r["gears"][p][metric] for r in selected for p in MAIN_GEAR_POSITIONS]
                    entry[metric] = _statistics(np.abs([v for v in values if v is not None]))
                summary[f"{record} {condition} {kind}"] = entry
    return summary


def print_table(summary: dict) -> None:
    print("|error| %, median / P95 / worst over touchdowns x 2 main gears (n = gears with a meaningful true peak)")
    print(f"{'record condition kind':42s}{'ok/failed':>10s}" + "".join(f"{c:>24s}" for c in METRICS))
    for name, entry in summary.items():
        cells = []
        for c in METRICS:
            s = entry[c]
            cells.append(
                f"{100 * s['median']:5.1f}/{100 * s['p95']:5.1f}/{100 * s['worst']:5.1f} n{s['n']}" if s else "-"
            )
        print(f"{name:42s}{entry['touchdowns']:>6d}/{entry['failed']:<3d}" + "".join(f"{c:>24s}" for c in cells))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "per_kind", nargs="?", type=int, default=5, help="JSBSim touchdowns of each kind (default %(default)s)"
    )
    parser.add_argument(
        "seed", nargs="?", type=int, default=SEED, help="seed of the touchdowns drawn (default %(default)s)"
    )
    args = parser.parse_args()
    per_kind, seed = args.per_kind, args.seed
    start = time.time()
    with tempfile.TemporaryDirectory() as tmp:
        rows = run(per_kind, seed, Path(tmp))
    summary = summarise(rows)
    print(
        f"{per_kind} JSBSim touchdowns per kind (seed {seed}), records {list(RECORDS)}, {time.time() - start:.0f} s wall"
    )
    print(f"load average {os.getloadavg()[0]:.1f}")
    print_table(summary)
    out = ROOT / "bench" / "results"
    out.mkdir(parents=True, exist_ok=True)
    document = {"seed": seed, "per_kind": per_kind, "summary": summary, "rows": rows}
    (out / "observer_independent.json").write_text(json.dumps(document, indent=1, default=float))
    print(f"wrote {out / 'observer_independent.json'}")


if __name__ == "__main__":
    main()
