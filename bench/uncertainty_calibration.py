"""Calibration of the observer's own error in the uncertainty specification (issue 9, Monte Carlo bands).

Run: ``.venv/bin/python bench/uncertainty_calibration.py [scenarios] [processes] [--seed N] [--base SPEC]
[--write SPEC]`` from the repository root (default 104 scenarios of the calibration seed 20271215, 2 processes,
base ``models/observer/data/uncertainty_v2_1.json``). Prints the coverage curves and the derived ranges, writes
``bench/results/uncertainty_calibration_seed<N>.json`` and, with ``--write``, the derived specification.

The rule (version 2.2), on scenarios of the **calibration seed only** (disjoint from the study's seed 20261215,
whose coverage ``bench/observer_accuracy.py ... "MC band" --specification`` then measures):

- The band condition of ``bench/observer_accuracy.py`` ("all drawn together + MC band": truth parameters drawn
  from the specification, 200 Hz, no noise, 19 samples, the same seeds) is run once with the observer's own
  error switched off (its ranges at 1 and 0); each sample's first-impact peaks and loads are kept.
- The observer's own error of the new specification is then applied after the fact with the uniform numbers the
  specification's draw gives those terms (``draw`` is ``low + (high - low) U`` per value, so the same ``U``
  whatever the range): a factor ``1 + h (2U - 1)`` on each sample's load component (exact on a same-sign peak),
  and for My (whose error is of its own size, so a factor spanning both signs breaks a same-sign peak: 2.1's My
  band held 66.8 %; the base model's own My on free-rolling wheels is ~1 N m against ~4e5 N of Fz, its
  numerical floor) a lever ``e = L (2U - 1)`` m: the constant ``e x |Fz|max`` (the sample's peak vertical
  load) added to My(t), exact on a same-sign peak.
- Per force/moment component, half-width ``h`` = the smallest on a 0.1 % grid, not below the P95 of the ideal
  first-impact |error| on the same scenarios (version 2.1's rule, the observer's error with every parameter
  exact), whose band holds the true first-impact peak in at least ``0.9 + sqrt(0.9 x 0.1 / N)`` of the ``N``
  gear landings (90 % plus one binomial standard deviation: a margin for the sampling of the calibration set);
  My: the smallest lever ``L`` on a geometric grid (40 per decade, 1 nm to 1 mm) with that coverage.
- The damage band's coverage with the derived terms (damage through the fatigue engine from each sample's
  changed loads) is reported, not tuned.
"""

from __future__ import annotations

import argparse
import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"

import contextlib  # noqa: E402
import copy  # noqa: E402
import functools  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from multiprocessing import Pool  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import observer_accuracy as study  # noqa: E402

from models.fatigue import FatigueModel, HotSpotSet  # noqa: E402
from models.gear import (  # noqa: E402
    AXLE_LOAD_COMPONENTS,
    MAIN_GEAR_POSITIONS,
    LandingScenario,
    load_gear_definition,
    simulate_touchdown,
)
from models.observer import (  # noqa: E402
    ObserverOptions,
    load_aircraft_definition,
    observe,
    observe_uncertainty,
    prediction_band,
)
from models.observer.uncertainty import (  # noqa: E402
    OBSERVER_ERROR,
    OBSERVER_ERROR_LEVER,
    UncertaintySpecification,
    uncertainty_specification_from_dict,
)
from models.synth import draw_scenarios, load_sensor_suite  # noqa: E402
from models.synth.dataset import record_flight  # noqa: E402

#: scenario seed of the calibration (never the study's, bench/observer_accuracy.py STUDY_SEED)
CALIBRATION_SEED = 20_271_215
BASE = ROOT / "models" / "observer" / "data" / "uncertainty_v2_1.json"
#: components with a factor; My gets the lever instead
FACTOR_COMPONENTS = ("Fx", "Fy", "Fz", "Mx", "Mz")
LEVER_COMPONENT = "My"
FZ = AXLE_LOAD_COMPONENTS.index("Fz")
MY = AXLE_LOAD_COMPONENTS.index("My")
#: grids of the half-width (fraction) and the lever (m)
HALF_WIDTHS = np.round(np.arange(0.0, 0.5001, 0.001), 4)
LEVERS = np.concatenate([[0.0], [float(f"{x:.3g}") for x in 10.0 ** np.arange(-9.0, -2.99, 0.025)]])

#: the history sentence of the derived specification's description
DESCRIPTION = (
    " Version 2.0 added observer_error to 1.0 (measured on observer-1.4), 2.1 re-measured it on observer-1.6 (half-width"
    " = P95 of the ideal first-impact error); 2.2 derives its half-widths from the band coverage on calibration"
    " scenarios (bench/uncertainty_calibration.py, never the study's seed) and states My's error as an additive lever"
    " (observer_error_lever) instead of a factor spanning both signs."
)
TEMPLATE: UncertaintySpecification | None = None  # the new layout, observer error off (set per process)


def layout(base: dict, half_widths: dict[str, float], lever: float) -> dict:
    """The 2.2 document from ``base``: the observer's own error as factors on FACTOR_COMPONENTS (``1 +- h``) and a
    lever ``+-lever`` m on My (``observer_error_lever``), appended after every other parameter."""
    document = copy.deepcopy(base)
    parameters = document["parameters"]
    error = parameters.pop(OBSERVER_ERROR)
    parameters.pop(OBSERVER_ERROR_LEVER, None)
    error["components"] = {
        c: {"low": round(1.0 - half_widths[c], 4), "high": round(1.0 + half_widths[c], 4)} for c in FACTOR_COMPONENTS
    }
    parameters[OBSERVER_ERROR] = error
    parameters[OBSERVER_ERROR_LEVER] = {
        "kind": "offset",
        "error_of": "observer",
        "unit": "m",
        "components": {LEVER_COMPONENT: {"low": -lever, "high": lever, "unit": "m"}},
    }
    return document


def _off(base: dict) -> UncertaintySpecification:
    """The layout with the observer's own error switched off (factor 1, lever 0): same draw per parameter."""
    return uncertainty_specification_from_dict(layout(base, dict.fromkeys(FACTOR_COMPONENTS, 0.0), 0.0))


def _init(base: dict, seed: int) -> None:
    global TEMPLATE
    TEMPLATE = _off(base)
    study.UNCERTAINTY = TEMPLATE  # the truth draws of the study (same first values of each row as 2.1's)
    study.SEED = seed


def _window(time_: np.ndarray, t_contact: float) -> np.ndarray:
    return (time_ >= t_contact) & (time_ <= t_contact + study.IMPACT_WINDOW)


def run_scenario(job: tuple[int, dict, int]) -> dict:
    """Ideal first-impact errors, and the band condition with the observer's own error off: per gear the true
    first-impact peaks and damage, per sample the same-sign peaks, the peak |Fz| and the loads."""
    index, scenario_dict, seed = job
    assert TEMPLATE is not None
    scenario = LandingScenario.from_dict(scenario_dict)
    fatigue = FatigueModel(HotSpotSet.load())
    suite = load_sensor_suite()
    aircraft = load_aircraft_definition()
    options = ObserverOptions(ambient_temperature=scenario.ambient_temperature)
    out: dict = {"index": index, "kind": scenario.kind}

    definition = load_gear_definition()
    sim = simulate_touchdown(scenario, definition)
    flight, offset = record_flight(
        sim, scenario, suite, definition.cg_from_datum(scenario.cg_mac), rate=200.0, noise="none", bias=False
    )
    landing = observe(flight, aircraft, options).landings[0]
    out["ideal"] = {
        p: {
            c: m["first_impact_peak"]
            for c, m in study.gear_metrics(sim, offset, landing.gears[p], p, fatigue).items()
            if c in AXLE_LOAD_COMPONENTS
        }
        for p in MAIN_GEAR_POSITIONS
    }

    sample = study.truth_sample(index, TEMPLATE.truth_parameters)
    sim, flight, offset, _ = study.record_drawn_truth(scenario, sample, suite, 200.0, "none")
    start = time.process_time()
    uncertain = observe_uncertainty(flight, aircraft, TEMPLATE, study.MC_SAMPLES, seed + 100_001 + index, options)
    out["cpu_s"] = time.process_time() - start
    out["failed"] = len(uncertain.observations) - len(uncertain.observed)
    gears = {}
    for position in MAIN_GEAR_POSITIONS:
        t_true, true, t_contact = study.true_first_contact(sim, offset, position)
        nominal = uncertain.nominal.landings[0].gears[position]
        in_true, in_nominal = _window(t_true, t_contact), _window(nominal.time, t_contact)
        true_peaks = [study._signed_peak(true[in_true, k]) for k in range(6)]
        signs = [1.0 if study._signed_peak(nominal.axle_load[in_nominal, k]) >= 0 else -1.0 for k in range(6)]
        peaks: list[list[float]] = []
        fz: list[float] = []
        loads: list[np.ndarray | None] = []
        for observation in uncertain.observations:
            if observation is None:
                peaks.append([math.nan] * 6)
                fz.append(math.nan)
                loads.append(None)
                continue
            gear = observation.landings[0].gears[position]
            w = _window(gear.time, t_contact)
            peaks.append([signs[k] * float((signs[k] * gear.axle_load[w, k]).max()) for k in range(6)])
            fz.append(float(np.abs(gear.axle_load[:, FZ]).max()))
            loads.append(gear.axle_load.copy())
        on_nominal = np.stack([np.interp(nominal.time, t_true, true[:, k]) for k in range(6)], 1)
        gears[position] = {
            "true_peaks": true_peaks,
            "signs": signs,
            "true_damage": study.gear_damage(fatigue, on_nominal),
            "peaks": np.array(peaks),
            "fz": np.array(fz),
            "loads": loads,
        }
    out["gears"] = gears
    return out


def damage_holds(job: tuple) -> bool:
    """Does the damage band of one gear landing hold the true damage, each sample's loads times ``factors`` (n, 6)
    and its My plus ``e`` (n,) x its peak |Fz|."""
    loads, true_damage, factors, e = job
    fatigue = _fatigue()
    damage = []
    for s, sample in enumerate(loads):
        if sample is None:
            continue
        changed = sample * factors[s]
        changed[:, MY] += e[s] * np.abs(changed[:, FZ]).max()
        damage.append(study.gear_damage(fatigue, changed))
    return prediction_band(damage).holds(true_damage)


@functools.cache
def _fatigue() -> FatigueModel:
    return FatigueModel(HotSpotSet.load())


def unit_draws(base: dict, samples: int, seed: int, index: int) -> dict[str, np.ndarray]:
    """The uniform numbers U (n,) the specification's draw gives each observer-error term of one scenario."""
    unit = layout(base, dict.fromkeys(FACTOR_COMPONENTS, 0.0), 0.0)
    for c in FACTOR_COMPONENTS:
        unit["parameters"][OBSERVER_ERROR]["components"][c] = {"low": 0.0, "high": 1.0}
    unit["parameters"][OBSERVER_ERROR_LEVER]["components"][LEVER_COMPONENT] = {"low": 0.0, "high": 1.0, "unit": "m"}
    drawn = uncertainty_specification_from_dict(unit).draw(samples, seed + 100_001 + index)
    keys = [f"{OBSERVER_ERROR}.{c}" for c in FACTOR_COMPONENTS] + [f"{OBSERVER_ERROR_LEVER}.{LEVER_COMPONENT}"]
    return {k: np.array([s.values[k] for s in drawn]) for k in keys}


def factor(u: np.ndarray, half_width: float) -> np.ndarray:
    """The factors a range [1 - h, 1 + h] (as written, 4 decimals) draws from U: ``low + (high - low) U``."""
    low, high = round(1.0 - half_width, 4), round(1.0 + half_width, 4)
    return low + (high - low) * u


def coverage(holds: list[bool]) -> float:
    return float(np.mean(holds)) if holds else math.nan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenarios", nargs="?", type=int, default=104, help="scenarios (default %(default)s)")
    parser.add_argument("processes", nargs="?", type=int, default=2, help="processes (default %(default)s)")
    parser.add_argument("--seed", type=int, default=CALIBRATION_SEED, help="scenario seed (default %(default)s)")
    parser.add_argument("--base", type=Path, default=BASE, help="specification whose parameters are kept")
    parser.add_argument("--write", type=Path, help="write the derived specification here")
    parser.add_argument("--version", default="2.2", help="version of the derived specification")
    args = parser.parse_args()
    if args.seed == study.STUDY_SEED:
        parser.error("the calibration never uses the study's seed (its coverage is what the rule is checked on)")
    base = json.loads(args.base.read_text())
    start = time.time()
    jobs = [(i, s.to_dict(), args.seed) for i, s in enumerate(draw_scenarios(args.scenarios, args.seed))]
    if args.processes > 1:
        with Pool(args.processes, initializer=_init, initargs=(base, args.seed)) as pool:
            results = pool.map(run_scenario, jobs, chunksize=1)
    else:
        _init(base, args.seed)
        results = [run_scenario(job) for job in jobs]
    wall = time.time() - start
    cases = [(r, p) for r in results for p in MAIN_GEAR_POSITIONS]
    n = len(cases)
    target = 0.9 + math.sqrt(0.9 * 0.1 / n)
    draws = {r["index"]: unit_draws(base, study.MC_SAMPLES, args.seed, r["index"]) for r in results}

    ideal_p95 = {
        c: float(np.percentile(np.abs([r["ideal"][p][c] for r, p in cases]), 95)) for c in AXLE_LOAD_COMPONENTS
    }

    def factor_coverage(c: str, h: float) -> float:
        k = AXLE_LOAD_COMPONENTS.index(c)
        holds = []
        for r, p in cases:
            g = r["gears"][p]
            f = factor(draws[r["index"]][f"{OBSERVER_ERROR}.{c}"], h)
            holds.append(prediction_band(f * g["peaks"][:, k]).holds(g["true_peaks"][k]))
        return coverage(holds)

    half_widths, curves = {}, {}
    for c in FACTOR_COMPONENTS:
        floor = math.ceil(ideal_p95[c] * 1000 - 1e-9) / 1000
        curve = {float(h): factor_coverage(c, float(h)) for h in HALF_WIDTHS}
        curves[c] = curve
        chosen = [h for h, cov in curve.items() if h >= floor and cov >= target]
        half_widths[c] = chosen[0] if chosen else math.nan

    fz_width = half_widths["Fz"] if math.isfinite(half_widths["Fz"]) else 0.0
    fz_factor = {r["index"]: factor(draws[r["index"]][f"{OBSERVER_ERROR}.Fz"], fz_width) for r in results}

    def lever_coverage(lever: float) -> float:
        holds = []
        for r, p in cases:
            g = r["gears"][p]
            e = -lever + (lever - -lever) * draws[r["index"]][f"{OBSERVER_ERROR_LEVER}.{LEVER_COMPONENT}"]
            values = g["peaks"][:, MY] + e * fz_factor[r["index"]] * g["fz"]
            holds.append(prediction_band(values).holds(g["true_peaks"][MY]))
        return coverage(holds)

    curves[LEVER_COMPONENT] = {float(e): lever_coverage(float(e)) for e in LEVERS}
    chosen = [e for e, cov in curves[LEVER_COMPONENT].items() if cov >= target]
    lever = chosen[0] if chosen else math.nan

    # the damage band with the derived terms (reported, not tuned), and without them; in the processes
    def damage_jobs(widths: dict[str, float], lev: float) -> list[tuple]:
        jobs = []
        for r, p in cases:
            g, u = r["gears"][p], draws[r["index"]]
            factors = np.ones((study.MC_SAMPLES, 6))
            for c in FACTOR_COMPONENTS:
                factors[:, AXLE_LOAD_COMPONENTS.index(c)] = factor(u[f"{OBSERVER_ERROR}.{c}"], widths[c])
            e = -lev + (lev - -lev) * u[f"{OBSERVER_ERROR_LEVER}.{LEVER_COMPONENT}"]
            jobs.append((g["loads"], g["true_damage"], factors, e))
        return jobs

    def damage_coverage(pool: Any, widths: dict[str, float], lev: float) -> float:
        jobs = damage_jobs(widths, lev)
        return coverage(pool.map(damage_holds, jobs, chunksize=4) if pool else [damage_holds(j) for j in jobs])

    off = dict.fromkeys(FACTOR_COMPONENTS, 0.0)
    derived = math.isfinite(lever) and all(math.isfinite(h) for h in half_widths.values())
    context: Any = Pool(args.processes) if args.processes > 1 else contextlib.nullcontext()
    with context as pool:
        damage = {
            "off": damage_coverage(pool, off, 0.0),
            "derived": damage_coverage(pool, half_widths, lever) if derived else math.nan,
        }
    load = os.getloadavg()
    print(
        f"{len(results)} scenarios (seed {args.seed}), {n} gear landings, {study.MC_SAMPLES} samples, "
        f"{wall:.0f} s wall, load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}; "
        f"target coverage {100 * target:.2f} %"
    )
    print(f"{'component':10s}{'ideal P95 %':>12s}{'cov. at floor %':>16s}{'half-width %':>13s}{'coverage %':>11s}")
    for c in FACTOR_COMPONENTS:
        floor = math.ceil(ideal_p95[c] * 1000 - 1e-9) / 1000
        h = half_widths[c]
        at = curves[c].get(h, math.nan)
        print(f"{c:10s}{100 * ideal_p95[c]:12.2f}{100 * curves[c][floor]:16.1f}{100 * h:13.1f}{100 * at:11.1f}")
    print(
        f"{LEVER_COMPONENT:10s} lever {1e6 * lever:.3g} um: coverage "
        f"{100 * curves[LEVER_COMPONENT].get(lever, math.nan):.1f} % (without: {100 * curves[LEVER_COMPONENT][0.0]:.1f} %)"
    )
    print(f"damage coverage: observer error off {100 * damage['off']:.1f} %, derived {100 * damage['derived']:.1f} %")
    print("coverage % against half-width % (factor components) / lever um (My):")
    marks = [0.0, 0.01, 0.02, 0.05, 0.08, 0.1, 0.12, 0.15, 0.2, 0.3, 0.5]
    for c in FACTOR_COMPONENTS:
        print(f"  {c}: " + ", ".join(f"{100 * m:g}: {100 * curves[c][m]:.1f}" for m in marks))
    print(
        f"  {LEVER_COMPONENT}: "
        + ", ".join(
            f"{1e6 * m:.3g}: {100 * v:.1f}"
            for m, v in curves[LEVER_COMPONENT].items()
            if m == 0 or round(math.log10(m) * 4) == math.log10(m) * 4
        )
    )

    document = {
        "seed": args.seed,
        "scenarios": len(results),
        "gear_landings": n,
        "samples": study.MC_SAMPLES,
        "target_coverage": target,
        "ideal_first_impact_p95": ideal_p95,
        "half_widths": half_widths,
        "lever_m": lever,
        "damage_coverage": damage,
        "curves": {c: {f"{k:g}": v for k, v in curve.items()} for c, curve in curves.items()},
        "failed_samples": int(sum(r["failed"] for r in results)),
        "cpu_s_median": float(np.median([r["cpu_s"] for r in results])),
        "wall_s": wall,
        "load_average": load,
    }
    out = ROOT / "bench" / "results"
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"uncertainty_calibration_seed{args.seed}.json"
    path.write_text(json.dumps(document, indent=1, default=float))
    print(f"wrote {path}")
    if args.write is not None:
        if not (all(math.isfinite(h) for h in half_widths.values()) and math.isfinite(lever)):
            raise SystemExit("no range reached the target on the grid: specification not written")
        spec = layout(base, half_widths, lever)
        spec["version"] = args.version
        spec["description"] = (
            spec["description"]
            .split(" Version 2.0 added")[0]
            .replace(
                "except observer_error, which is measured",
                "except the observer's own error (observer_error, observer_error_lever), which is derived from measurements",
            )
            + DESCRIPTION
        )
        stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
        widths = ", ".join(f"{c} {100 * half_widths[c]:.1f}" for c in FACTOR_COMPONENTS)
        ideal = ", ".join(f"{c} {100 * ideal_p95[c]:.2f}" for c in AXLE_LOAD_COMPONENTS)
        spec["parameters"][OBSERVER_ERROR]["source"] = (
            f"derived: bench/uncertainty_calibration.py {len(results)} --seed {args.seed} (calibration scenarios, "
            f"disjoint from the study's seed {study.STUDY_SEED} that measures the band coverage), run of {stamp}: "
            f"per component the smallest half-width (0.1 % grid) not below the ideal first-impact |error| P95 "
            f"({ideal} %) whose band (the band condition, {study.MC_SAMPLES} samples) holds the true first-impact "
            f"peak in >= {100 * target:.2f} % of {n} gear landings (90 % + one binomial standard deviation): {widths} %"
        )
        spec["parameters"][OBSERVER_ERROR]["applies_to"] = (
            "the observed axle loads of every gear, per force and moment component but My, in the gear axle frame "
            "(and the same factor in body axes): the observer's own structural error, drawn per sample"
        )
        spec["parameters"][OBSERVER_ERROR_LEVER].update(
            {
                "applies_to": "My of every gear: the constant e x |Fz|max (the sample's peak vertical load of that "
                "gear, axle frame) added to each sample's My history (axle frame and body axes), e drawn per sample "
                "in m: the observer's own error on the spin-axis moment of free-rolling wheels (~1 N m in the base "
                "model, its numerical floor against ~4e5 N of Fz), of the moment's own size; additive, so that it "
                "cannot flip a same-sign peak as a factor spanning both signs did (version 2.1)",
                "source": f"derived by the same run and rule as observer_error: the smallest lever (40 per decade from 1 nm) whose My "
                f"band holds the true first-impact My peak in >= {100 * target:.2f} % of {n} gear landings: "
                f"{lever:.3g} m ({100 * curves[LEVER_COMPONENT][lever]:.1f} %; without it "
                f"{100 * curves[LEVER_COMPONENT][0.0]:.1f} %)",
            }
        )
        args.write.write_text(json.dumps(spec, indent=2) + "\n")
        print(f"wrote {args.write}")


if __name__ == "__main__":
    main()
