"""Loads-observer accuracy study (issue 9): observed vs true axle loads over generated Table 1 touchdowns.

Run: ``.venv/bin/python bench/observer_accuracy.py [scenarios] [processes] [conditions]`` from the repository
root (default 52 scenarios, 2 processes, all conditions; ``conditions``: comma-separated words, the conditions
whose name contains one are run; ``--seed N``: another scenario set, disjoint from the study's, e.g. to measure
the observer's own error that the uncertainty specification then states; ``--specification PATH``: another
uncertainty specification). Prints tables and writes ``bench/results/observer_accuracy*.json``.

Truth: the base model (``models.gear.simulate_touchdown``) of scenarios drawn with
``models.synth.draw_scenarios`` (seed :data:`SEED`, which no test uses; the four kinds in turn), recorded
by the synthetic sensor suite (``models.synth.record_flight``). The observer sees the QAR record only.
Conditions: rates 200 / 50 / 20 Hz, with and without the suite's white noise; the paper's plain step 3
(``kinematics="paper"``, ``lateral_velocity="zero"``) on the ideal record; single uncertainties: strut
temperature +10 K, IMU position +0.5 m forward in the observer's definition, the suite's sensor biases,
truth tyre friction -10 %. "Ideal" = 200 Hz, no noise, even runway, exact parameters (the observer is
given the scenario's ambient temperature).

Per gear and load component: peak error on the first impact (largest |F| within 0.5 s of that gear's
first tyre contact against the observed extreme of the same sign in that window), on the whole record, normalised RMS error (RMS of the
difference over the max |true|) over the observed window, and the damage ratio (gear damage of the
observed over the true loads through ``models.fatigue.FatigueModel`` and the shipped hot spots, the
true loads interpolated on the observed time base). Median, P95 and worst of the absolute errors.
"""

from __future__ import annotations

import argparse
import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"

import dataclasses  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from multiprocessing import Pool  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.stats import beta  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from models.fatigue import FatigueModel, HotSpotSet  # noqa: E402
from models.flight_data import parameters as names  # noqa: E402
from models.flight_data.parameters import to_si_factor  # noqa: E402
from models.gear import AXLE_LOAD_COMPONENTS, MAIN_GEAR_POSITIONS, load_gear_definition, simulate_touchdown  # noqa: E402
from models.observer import (  # noqa: E402
    ObserverOptions,
    ParameterSample,
    aircraft_definition_from_dict,
    load_aircraft_definition,
    load_uncertainty_specification,
    observe,
    observe_uncertainty,
    prediction_band,
)
from models.synth import draw_scenarios, load_sensor_suite  # noqa: E402
from models.synth.dataset import record_flight  # noqa: E402

#: scenario seed of the study (tests use hand-built scenarios, never this seed)
STUDY_SEED = 20_261_215
#: the seed in force (``--seed``; another gives a disjoint scenario set, e.g. to measure what the study then checks)
SEED = STUDY_SEED
#: first-impact window after a gear's first tyre contact, s
IMPACT_WINDOW = 0.5
#: the observer's uncertainty specification; truth parameters per scenario drawn from it with seed
#: SEED + 1 + index, the Monte Carlo samples with SEED + 100_001 + index (independent draws)
UNCERTAINTY = load_uncertainty_specification()
MC_SAMPLES = 19
MC_CONDITION = "all drawn together + MC band"
#: rough runway profile of the truth (models/gear/data/runways)
ROUGH = "synthetic_rough_iso_b"

#: name -> (rate Hz, noise, bias, observer option changes, observer definition change, truth change)
CONDITIONS: dict[str, tuple[float, str, bool, dict, dict, dict]] = {
    "ideal 200 Hz": (200.0, "none", False, {}, {}, {}),
    "paper step 3, 200 Hz": (200.0, "none", False, {"kinematics": "paper", "lateral_velocity": "zero"}, {}, {}),
    "200 Hz white noise": (200.0, "white", False, {}, {}, {}),
    "50 Hz": (50.0, "none", False, {}, {}, {}),
    "50 Hz white noise": (50.0, "white", False, {}, {}, {}),
    "20 Hz": (20.0, "none", False, {}, {}, {}),
    "20 Hz white noise": (20.0, "white", False, {}, {}, {}),
    "strut temperature +10 K": (200.0, "none", False, {"ambient_temperature": 10.0}, {}, {}),
    "IMU position +0.5 m x": (200.0, "none", False, {}, {"imu_dx": 0.5}, {}),
    "sensor biases": (200.0, "none", True, {}, {}, {}),
    "tyre friction -10 % (truth)": (200.0, "none", False, {}, {}, {"friction": 0.9}),
    # radio-altitude height anchor instead of the spin-up alignment
    "radio-altitude anchor, 200 Hz": (200.0, "none", False, {"contact_alignment": "radio_altitude"}, {}, {}),
    "radio-altitude anchor, 50 Hz noise": (50.0, "white", False, {"contact_alignment": "radio_altitude"}, {}, {}),
    # rough runway truth (ISO 8608 class B, ~9 mm RMS): observer on an even runway, with the known profile at the
    # scenario's touchdown distance, and with that distance 5 m off
    "rough runway, observer even": (200.0, "none", False, {}, {}, {"runway": ROUGH}),
    "rough runway, profile known": (
        200.0,
        "none",
        False,
        {"runway": ROUGH, "touchdown_distance": 0.0},
        {},
        {"runway": ROUGH},
    ),
    "rough runway, profile at +5 m": (
        200.0,
        "none",
        False,
        {"runway": ROUGH, "touchdown_distance": 5.0},
        {},
        {"runway": ROUGH},
    ),
    # time-step convergence: truth at 0.1 ms (base model default 0.4 ms), observer at 0.5 / 0.25 ms
    "truth 0.1 ms, observer 0.5 ms": (200.0, "none", False, {}, {}, {"time_step": 1e-4}),
    "truth 0.1 ms, observer 0.25 ms": (200.0, "none", False, {"time_step": 2.5e-4}, {}, {"time_step": 1e-4}),
    # truth parameters drawn from the uncertainty specification (one parameter, then all), observer nominal
    # (the observer's own error, "error_of": "observer", is no property of the truth: drawn by the bands only)
    **{f"drawn {p}": (200.0, "none", False, {}, {}, {"drawn": [p]}) for p in UNCERTAINTY.truth_parameters},
    MC_CONDITION: (200.0, "none", False, {"monte_carlo": MC_SAMPLES}, {}, {"drawn": UNCERTAINTY.truth_parameters}),
}
METRICS = ("first_impact_peak", "record_peak", "nrms")
#: two-sided confidence level of the interval stated with each band coverage
COVERAGE_CONFIDENCE = 0.9


def _truth_definition(change: dict):
    definition = load_gear_definition()
    if "friction" not in change:
        return definition
    f = change["friction"]
    mains = {
        p: dataclasses.replace(
            g,
            tyre=dataclasses.replace(
                g.tyre, friction_static=g.tyre.friction_static * f, friction_sliding=g.tyre.friction_sliding * f
            ),
        )
        for p, g in definition.main_gears.items()
    }
    return dataclasses.replace(definition, main_gears=mains)


def truth_sample(index: int, parameters: list[str]) -> ParameterSample:
    """The scenario's truth deviations from the observer's nominal parameters (all drawn once per scenario,
    ``parameters`` kept: single-parameter rows use the same values as the all-together row)."""
    (sample,) = UNCERTAINTY.draw(1, SEED + 1 + index)
    keep = {v.key for v in UNCERTAINTY.only(*parameters).values}
    return ParameterSample({k: v for k, v in sample.values.items() if k in keep})


def record_drawn_truth(scenario, sample: ParameterSample, suite, rate: float, noise: str):
    """Truth simulated and recorded with ``sample``'s parameters: gear definition, strut gas temperature,
    accelerometer position, channel biases (only the drawn ones), recorded gross weight = true / scale,
    recorded CG = true - offset. Returns (simulation, record, time offset, truth scenario)."""
    definition = sample.gear_definition(load_gear_definition())
    truth = dataclasses.replace(
        scenario, ambient_temperature=scenario.ambient_temperature + sample.offset("strut_temperature")
    )
    sim = simulate_touchdown(truth, definition)
    units = {v.key: v.unit for v in UNCERTAINTY.values}
    channels = tuple(
        dataclasses.replace(c, bias=sample.channel_biases(units).get(c.name, 0.0) / to_si_factor(c.units))
        for c in suite.channels
    )
    suite = dataclasses.replace(suite, imu_position=suite.imu_position + sample.imu_shift, channels=channels)
    flight, offset = record_flight(
        sim, truth, suite, definition.cg_from_datum(truth.cg_mac), rate=rate, noise=noise, bias=True
    )
    weight, cg = flight[names.GROSS_WEIGHT], flight[names.CENTER_OF_GRAVITY]
    flight.parameters[weight.name] = dataclasses.replace(weight, data=weight.data / sample.scale("gross_weight"))
    cg_shift = sample.offset("center_of_gravity") / to_si_factor(cg.units)
    flight.parameters[cg.name] = dataclasses.replace(cg, data=cg.data - cg_shift)
    return sim, flight, offset, truth


def true_first_contact(sim, offset: float, position: str) -> tuple[np.ndarray, np.ndarray, float]:
    """The truth of ``position`` on the record's time base: time (s), axle loads, and its first tyre contact (s;
    the first sample when the gear never touches)."""
    t_true, true = sim.time + offset, sim.axle_load[position]
    contact_force = sim.tyre_vertical_force[(position, 1)] + sim.tyre_vertical_force[(position, 2)]
    touched = np.flatnonzero(contact_force > 0.0)
    return t_true, true, float(t_true[touched[0]] if touched.size else t_true[0])


def band_metrics(sim, offset: float, uncertain, fatigue: FatigueModel) -> dict:
    """Per gear: does the Monte Carlo band (:func:`models.observer.prediction_band`) hold the true first-impact
    peak of each component and the true damage; band width and P50 error relative to the true value."""
    out = {}
    for position in MAIN_GEAR_POSITIONS:
        t_true, true, t_contact = true_first_contact(sim, offset, position)
        nominal = uncertain.nominal.landings[0].gears[position]
        observed = [o.landings[0].gears[position] for o in uncertain.observed]
        entry = {}
        for k, component in enumerate(AXLE_LOAD_COMPONENTS):
            window = (t_true >= t_contact) & (t_true <= t_contact + IMPACT_WINDOW)
            true_peak = _signed_peak(true[window, k])
            in_nominal = (nominal.time >= t_contact) & (nominal.time <= t_contact + IMPACT_WINDOW)
            sign = 1.0 if _signed_peak(nominal.axle_load[in_nominal, k]) >= 0 else -1.0
            peaks = []
            for gear in observed:
                w = (gear.time >= t_contact) & (gear.time <= t_contact + IMPACT_WINDOW)
                peaks.append(sign * float((sign * gear.axle_load[w, k]).max()))
            band = prediction_band(peaks)
            entry[component] = {
                "holds": band.holds(true_peak),
                "width": (band.p95 - band.p5) / abs(true_peak),
                "p50_error": (band.p50 - true_peak) / abs(true_peak),
            }

        true_damage = gear_damage(fatigue, np.stack([np.interp(nominal.time, t_true, true[:, k]) for k in range(6)], 1))
        band = prediction_band(gear_damage(fatigue, gear.axle_load) for gear in observed)
        entry["damage"] = {
            "holds": band.holds(true_damage),
            "width": (band.p95 - band.p5) / true_damage,
            "p50_error": band.p50 / true_damage - 1.0,
        }
        out[position] = entry
    return out


def _aircraft(change: dict):
    aircraft = load_aircraft_definition()
    if not change:
        return aircraft
    document = json.loads(json.dumps(aircraft.document))
    document["sensors"]["imu_position"][0] += change["imu_dx"]
    return aircraft_definition_from_dict(document)


def _signed_peak(values: np.ndarray) -> float:
    return float(values[np.abs(values).argmax()]) if values.size else float("nan")


def _peak_error(observed: np.ndarray, true: np.ndarray) -> tuple[float, float]:
    """(relative error, true peak): the true signed peak against the observed extreme of the same sign
    (two peaks of opposite sign and similar size, e.g. spin-up and spring-back, do not swap)."""
    peak = _signed_peak(true)
    extreme = observed.max() if peak >= 0 else observed.min()
    return (float(extreme) - peak) / abs(peak), peak


def gear_damage(fatigue: FatigueModel, loads: np.ndarray) -> float:
    """Damage of one flight of axle ``loads`` (n, 6) at the gear's governing hot spot."""
    step = fatigue.flight(fatigue.new_state(), loads)
    return fatigue.assess(step.damage, step.state, flight_cycles=1).gear_damage


def gear_metrics(sim, offset: float, observed, position: str, fatigue: FatigueModel) -> dict:
    """Errors of one observed gear against the truth (record time base)."""
    t_true, true, t_contact = true_first_contact(sim, offset, position)
    t_obs, obs = observed.time, observed.axle_load
    on_obs = np.stack([np.interp(t_obs, t_true, true[:, k]) for k in range(6)], axis=1)
    result = {}
    for k, component in enumerate(AXLE_LOAD_COMPONENTS):
        true_window = (t_true >= t_contact) & (t_true <= t_contact + IMPACT_WINDOW)
        obs_window = (t_obs >= t_contact) & (t_obs <= t_contact + IMPACT_WINDOW)
        impact_error, true_impact = _peak_error(obs[obs_window, k], true[true_window, k])
        in_record = (t_true >= t_obs[0]) & (t_true <= t_obs[-1])
        record_error, true_record = _peak_error(obs[:, k], true[in_record, k])
        scale = np.abs(on_obs[:, k]).max()
        result[component] = {
            "first_impact_peak": impact_error,
            "record_peak": record_error,
            "nrms": float(np.sqrt(np.mean((obs[:, k] - on_obs[:, k]) ** 2)) / scale),
            "true_first_impact_peak": true_impact,
            "true_record_peak": true_record,
        }

    true_damage = gear_damage(fatigue, on_obs)
    result["damage_ratio"] = gear_damage(fatigue, obs) / true_damage if true_damage > 0 else float("nan")
    result["true_damage"] = true_damage
    return result


def run_scenario(args: tuple[int, dict]) -> dict:
    """All conditions of one scenario: per condition and gear the metrics, plus the CPU time per observation."""
    index, scenario_dict = args
    from models.gear import LandingScenario

    scenario = LandingScenario.from_dict(scenario_dict)
    fatigue = FatigueModel(HotSpotSet.load())
    suite = load_sensor_suite()
    sims = {}
    out = {"index": index, "kind": scenario.kind, "scenario": scenario_dict, "conditions": {}}
    for name, (rate, noise, bias, option_change, aircraft_change, truth_change) in CONDITIONS.items():
        if "drawn" in truth_change:
            sample = truth_sample(index, truth_change["drawn"])
            sim, flight, offset, _ = record_drawn_truth(scenario, sample, suite, rate, noise)
        else:
            key = json.dumps(truth_change, sort_keys=True)
            if key not in sims:
                definition = _truth_definition(truth_change)
                truth = dataclasses.replace(scenario, runway=truth_change.get("runway", scenario.runway))
                sims[key] = (simulate_touchdown(truth, definition, time_step=truth_change.get("time_step")), definition)
            sim, definition = sims[key]
            flight, offset = record_flight(
                sim, scenario, suite, definition.cg_from_datum(scenario.cg_mac), rate=rate, noise=noise, bias=bias
            )
        options = {"ambient_temperature": scenario.ambient_temperature}
        options.update({k: v for k, v in option_change.items() if k not in ("ambient_temperature", "monte_carlo")})
        options["ambient_temperature"] += option_change.get("ambient_temperature", 0.0)
        if "touchdown_distance" in option_change:  # the scenario's distance + the stated error, m
            options["touchdown_distance"] = scenario.touchdown_distance + option_change["touchdown_distance"]
        samples = option_change.get("monte_carlo", 0)
        start = time.process_time()
        try:
            if samples:
                uncertain = observe_uncertainty(
                    flight,
                    _aircraft(aircraft_change),
                    UNCERTAINTY,
                    samples,
                    SEED + 100_001 + index,
                    ObserverOptions(**options),
                )
                loads = uncertain.nominal
            else:
                loads = observe(flight, _aircraft(aircraft_change), ObserverOptions(**options))
        except ValueError as exc:
            out["conditions"][name] = {"error": str(exc)}
            continue
        cpu = time.process_time() - start
        if not loads.landings:
            out["conditions"][name] = {"error": "no landing found"}
            continue
        landing = loads.landings[0]
        out["conditions"][name] = {
            "cpu_s": cpu - (uncertain.cpu_s if samples else 0.0),
            "contact_error_s": landing.contact_time - (sim.first_contact_time + offset),
            "gears": {p: gear_metrics(sim, offset, landing.gears[p], p, fatigue) for p in MAIN_GEAR_POSITIONS},
        }
        if samples:
            out["conditions"][name]["monte_carlo"] = {
                "samples": samples,
                "failed": len(uncertain.observations) - len(uncertain.observed),
                "cpu_s": uncertain.cpu_s,
                "gears": band_metrics(sim, offset, uncertain, fatigue),
            }
    return out


def summarise(results: list[dict]) -> dict:
    """Median, P95 and worst of |error| per condition, metric and component; damage ratio stats."""
    summary = {}
    for name in CONDITIONS:
        rows = [r["conditions"][name] for r in results if "gears" in r["conditions"][name]]
        failures = len(results) - len(rows)
        entry = {"scenarios": len(rows), "failures": failures, "metrics": {}}
        for metric in METRICS:
            entry["metrics"][metric] = {}
            for component in AXLE_LOAD_COMPONENTS:
                errors = np.abs([row["gears"][p][component][metric] for row in rows for p in MAIN_GEAR_POSITIONS])
                errors = errors[np.isfinite(errors)]
                entry["metrics"][metric][component] = (
                    {
                        "median": float(np.median(errors)),
                        "p95": float(np.percentile(errors, 95)),
                        "worst": float(errors.max()),
                    }
                    if errors.size
                    else None
                )
        ratios = np.array([row["gears"][p]["damage_ratio"] for row in rows for p in MAIN_GEAR_POSITIONS])
        ratios = ratios[np.isfinite(ratios)]
        deviation = np.abs(ratios - 1.0)
        entry["damage_ratio"] = (
            {
                "median": float(np.median(ratios)),
                "p5": float(np.percentile(ratios, 5)),
                "p95": float(np.percentile(ratios, 95)),
                "worst_deviation": float(deviation.max()),
            }
            if ratios.size
            else None
        )
        entry["cpu_s_median"] = float(np.median([row["cpu_s"] for row in rows])) if rows else None
        entry["contact_error_ms_p95"] = (
            float(np.percentile(np.abs([row["contact_error_s"] for row in rows]), 95) * 1e3) if rows else None
        )
        bands = [row["monte_carlo"] for row in rows if "monte_carlo" in row]
        if bands:
            entry["band"] = {
                quantity: {
                    **coverage_interval([b["gears"][p][quantity]["holds"] for b in bands for p in MAIN_GEAR_POSITIONS]),
                    "width_median": float(
                        np.median([b["gears"][p][quantity]["width"] for b in bands for p in MAIN_GEAR_POSITIONS])
                    ),
                    "p50_error_median": float(
                        np.median(
                            np.abs([b["gears"][p][quantity]["p50_error"] for b in bands for p in MAIN_GEAR_POSITIONS])
                        )
                    ),
                }
                for quantity in (*AXLE_LOAD_COMPONENTS, "damage")
            }
            entry["monte_carlo_samples"] = bands[0]["samples"]
            entry["monte_carlo_failed_samples"] = int(sum(b["failed"] for b in bands))
            entry["monte_carlo_cpu_s_median"] = float(np.median([b["cpu_s"] for b in bands]))
            entry["monte_carlo_cpu_ratio_median"] = float(
                np.median([b["cpu_s"] / r["cpu_s"] for b, r in zip(bands, rows)])
            )
        summary[name] = entry
    return summary


def coverage_interval(holds: list[bool]) -> dict:
    """Band coverage of ``holds`` (one bool per gear landing) with its exact binomial (Clopper-Pearson)
    confidence interval at :data:`COVERAGE_CONFIDENCE`: the range of true coverages the count is consistent
    with (94 of 104: 84-95 %, 188 of 208: 86-94 %). The two gears of one touchdown are counted as
    independent cases; they are not quite (same parameter draw), so the interval is, if anything, too narrow."""
    n, k = len(holds), int(sum(holds))
    tail = (1.0 - COVERAGE_CONFIDENCE) / 2.0
    return {
        "coverage": k / n,
        "cases": n,
        "coverage_low": float(beta.ppf(tail, k, n - k + 1)) if k > 0 else 0.0,
        "coverage_high": float(beta.ppf(1.0 - tail, k + 1, n - k)) if k < n else 1.0,
    }


def print_tables(summary: dict) -> None:
    for metric in METRICS:
        print(f"\n{metric} |error| %, median / P95 / worst over scenarios x 2 main gears")
        print(f"{'condition':30s}" + "".join(f"{c:>22s}" for c in AXLE_LOAD_COMPONENTS))
        for name, entry in summary.items():
            cells = []
            for component in AXLE_LOAD_COMPONENTS:
                s = entry["metrics"][metric][component]
                cells.append(f"{100 * s['median']:6.2f}/{100 * s['p95']:6.2f}/{100 * s['worst']:7.2f}" if s else "-")
            print(f"{name:30s}" + "".join(f"{c:>22s}" for c in cells))
    print("\ndamage ratio (observed / true), contact time error, CPU per observation")
    print(
        f"{'condition':30s}{'median':>8s}{'P5':>8s}{'P95':>8s}{'worst|r-1|':>11s}{'contact P95 ms':>15s}{'CPU s':>8s}{'failed':>7s}"
    )
    for name, entry in summary.items():
        d = entry["damage_ratio"]
        print(
            f"{name:30s}{d['median']:8.3f}{d['p5']:8.3f}{d['p95']:8.3f}{d['worst_deviation']:11.3f}"
            f"{entry['contact_error_ms_p95']:15.2f}{entry['cpu_s_median']:8.3f}{entry['failures']:7d}"
        )
    for name, entry in summary.items():
        if "band" not in entry:
            continue
        print(
            f"\nMonte Carlo band ({name}): {entry['monte_carlo_samples']} samples per flight, "
            f"{entry['monte_carlo_failed_samples']} failed; CPU {entry['monte_carlo_cpu_s_median']:.2f} s per flight "
            f"= {entry['monte_carlo_cpu_ratio_median']:.1f} x one nominal observation (medians)"
        )
        confidence = f"{100 * COVERAGE_CONFIDENCE:.0f} % CI"
        print(
            f"{'quantity':10s}{'coverage %':>12s}{confidence:>14s}{'cases':>7s}{'width % med':>13s}"
            f"{'|P50 err| % med':>17s}"
        )
        for quantity, b in entry["band"].items():
            interval = f"{100 * b['coverage_low']:.1f}-{100 * b['coverage_high']:.1f}"
            print(
                f"{quantity:10s}{100 * b['coverage']:12.1f}{interval:>14s}{b['cases']:7d}"
                f"{100 * b['width_median']:13.2f}{100 * b['p50_error_median']:17.2f}"
            )


def main() -> None:
    global SEED, UNCERTAINTY  # read by the scenario runs (forked processes inherit them)
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "scenarios", nargs="?", type=int, default=52, help="Table 1 scenarios, the kinds in turn (default %(default)s)"
    )
    parser.add_argument(
        "processes", nargs="?", type=int, default=2, help="processes (1: all in this one; default %(default)s)"
    )
    parser.add_argument(
        "conditions", nargs="?", help="comma-separated words: only the conditions whose name contains one (default all)"
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=SEED,
        help="scenario seed (default %(default)s: the study's; another gives a disjoint set)",
    )
    parser.add_argument("--specification", type=Path, help="uncertainty specification JSON (default: the shipped one)")
    args = parser.parse_args()
    SEED = args.seed
    if args.specification is not None:
        UNCERTAINTY = load_uncertainty_specification(args.specification)
    count, processes = args.scenarios, args.processes
    if args.conditions is not None:
        wanted = args.conditions.split(",")
        for name in [n for n in CONDITIONS if not any(w in n for w in wanted)]:
            del CONDITIONS[name]
    scenarios = draw_scenarios(count, SEED)
    start = time.time()
    jobs = [(i, s.to_dict()) for i, s in enumerate(scenarios)]
    if processes > 1:
        with Pool(processes) as pool:
            results = pool.map(run_scenario, jobs, chunksize=1)
    else:
        results = [run_scenario(job) for job in jobs]
    summary = summarise(results)
    print(
        f"{count} scenarios (seed {SEED}), {len(CONDITIONS)} conditions, uncertainty {UNCERTAINTY.name} "
        f"v{UNCERTAINTY.version}, {time.time() - start:.0f} s wall, load average {os.getloadavg()[0]:.1f}"
    )
    print_tables(summary)
    out = ROOT / "bench" / "results"
    out.mkdir(parents=True, exist_ok=True)
    document = {
        "seed": SEED,
        "specification": f"{UNCERTAINTY.name} v{UNCERTAINTY.version}",
        "scenarios": count,
        "summary": summary,
        "results": results,
    }
    stem = "observer_accuracy" if args.conditions is None else f"observer_accuracy_{args.conditions.replace(',', '_')}"
    if args.seed != STUDY_SEED:
        stem += f"_seed{args.seed}"
    if args.specification is not None:
        stem += f"_{args.specification.stem}"
    path = out / f"{stem}.json"
    path.write_text(json.dumps(document, indent=1, default=float))
    print(f"\nwrote {path}")


if __name__ == "__main__":
    main()
