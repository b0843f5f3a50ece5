"""Fatigue calibration: design S-N curves, static plausibility at design limit loads, and the
damage of simulated touchdowns on the representative narrow-body main gear.

Run: ``.venv/bin/python bench/fatigue_calibration.py`` from the repository root (about 30 s:
nine 3 s touchdowns). Prints tables and writes ``bench/results/fatigue_calibration.json``.

1. Design S-N curve of every component (:mod:`models.fatigue.design`) next to the specimen curve.
2. Static check at design limit loads (CS 25.303: ultimate = 1.5 x limit): peak von Mises
   stress at each component, elastic (with the beam model's Kt) and nominal (Kt removed),
   against σy at limit (CS 25.305(a)) and σu at ultimate (CS 25.305(b)). Limit loads, one main
   gear at the maximum landing weight (MLW, 64.5 t, *representative* A320):
   - limit landing: the base model's CS 25.473 touchdown, 3.05 m/s sink at MLW, lift = weight,
     whole load history (spin-up and spring-back included);
   - side load (CS 25.485): half the limit landing's peak vertical load, side load 0.8 of it;
   - braked roll (CS 25.493): vertical 1.2 x static, drag 0.8 x vertical at the ground (axle
     torque = drag x static rolling radius, both signs);
   - pivoting (CS 25.503): static vertical load, friction 0.8, both wheels scrubbing about the
     strut: torque 0.8 x static x half the wheel spacing.
3. Touchdowns drawn by ``models.synth.draw_scenarios`` (paper Table 1 ranges, seed 2026): D_LG of
   each main gear under the design and the specimen curves, governing hot spot, peak hot-spot
   stress, and the landings of that kind to FI = 1 at SF = 3 (``1 / (SF · D_LG)``).

Plausibility target (documented, not a pass mark): touchdown impacts alone should neither use
a certified life of ~60,000-90,000 flight cycles much faster than service does, nor be
negligible by orders of magnitude. Touchdown only: taxi, braking, turning and towing are not
in these loads.
"""

from __future__ import annotations

import argparse
import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from models.fatigue import FatigueModel, HotSpotSet, superpose  # noqa: E402
from models.fatigue.beam_model import LUGS, SECTIONS  # noqa: E402
from models.fatigue.sn import SNCurve  # noqa: E402
from models.flight_data.parameters import G0  # noqa: E402
from models.gear import (  # noqa: E402
    MAXIMUM_LANDING_WEIGHT,
    LandingScenario,
    limit_landing,
    load_gear_definition,
    simulate_touchdown,
)
from models.synth import draw_scenarios  # noqa: E402

RESULTS = ROOT / "bench" / "results" / "fatigue_calibration.json"
SCATTER_FACTOR = 3.0
ULTIMATE_FACTOR = 1.5  # CS 25.303

CG_MAC = 0.25
#: seed whose draw spans the sink-speed range (0.67-2.93 m/s): typical and severe touchdowns
SCENARIO_SEED, N_LANDINGS = 2026, 8
#: sink-speed bins of the summary, m/s (service touchdowns are mostly in the first)
SINK_BINS = ((0.0, 1.0), (1.0, 2.0), (2.0, 3.05))
LIMIT_LANDING = limit_landing(cg_mac=CG_MAC)
GEAR = "MLG-L"


def von_mises(stress: np.ndarray) -> np.ndarray:
    """von Mises stress of plane stress tensors (..., 3) = (σxx, σyy, τxy), Pa."""
    sxx, syy, txy = np.moveaxis(stress, -1, 0)
    return np.sqrt(sxx**2 + syy**2 - sxx * syy + 3 * txy**2)


def component_peaks(spots: HotSpotSet, axle_load: np.ndarray) -> dict[str, float]:
    """Peak von Mises stress (Pa) over the load rows (n, 6), per component."""
    peak = von_mises(superpose(np.atleast_2d(axle_load), spots.unit_stress)).max(axis=0)
    return {
        c: float(peak[[i for i, x in enumerate(spots.components) if x == c]].max())
        for c in dict.fromkeys(spots.components)
    }


def static_limit_cases(limit_landing: np.ndarray) -> dict[str, np.ndarray]:
    """Representative CS-25 limit load sets (rows of Fx..Mz, N and N·m), see module doc."""
    definition = load_gear_definition()
    static = definition.static_load_shares(CG_MAC)[GEAR] * MAXIMUM_LANDING_WEIGHT * G0
    gear = definition.main_gears[GEAR]
    radius = gear.static_rolling_radius(0.5 * static)
    side_vertical = 0.5 * limit_landing[:, 2].max()
    braked_vertical = 1.2 * static
    drag = -0.8 * braked_vertical
    return {
        "limit landing, CS 25.473 (simulated)": limit_landing,
        "side load, CS 25.485": np.array([[0, s * 0.8 * side_vertical, side_vertical, 0, 0, 0] for s in (1, -1)]),
        "braked roll, CS 25.493": np.array([[drag, 0, braked_vertical, 0, s * drag * radius, 0] for s in (1, -1)]),
        "pivoting, CS 25.503": np.array(
            [[0, 0, static, 0, 0, s * 0.8 * static * gear.wheel_half_spacing] for s in (1, -1)]
        ),
    }


def stress_concentrations() -> dict[str, float]:
    return {part.name: part.stress_concentration for part in (*SECTIONS, *LUGS)}


def static_check(model: FatigueModel, cases: dict[str, np.ndarray]) -> dict:
    spots, kt = model.hot_spots, stress_concentrations()
    material = {c: model.materials[m] for c, m in zip(spots.components, spots.materials)}
    out = {}
    for name, loads in cases.items():
        rows = {}
        for component, peak in component_peaks(spots, loads).items():
            m, nominal = material[component], peak / kt[component]
            rows[component] = {
                "material": m.name,
                "kt": kt[component],
                "limit_peak_MPa": peak / 1e6,
                "limit_nominal_MPa": nominal / 1e6,
                "ultimate_peak_over_su": ULTIMATE_FACTOR * peak / m.ultimate_strength,
                "ultimate_nominal_over_su": ULTIMATE_FACTOR * nominal / m.ultimate_strength,
                "limit_nominal_over_sy": nominal / m.yield_strength,
            }
        out[name] = {"peak_loads_kN": (np.abs(loads).max(axis=0) / 1e3).round(1).tolist(), "components": rows}
    return out


def design_curves(model: FatigueModel) -> dict:
    spots, out = model.hot_spots, {}
    for component, material, design, curve in zip(spots.components, spots.materials, spots.design, model.sn_curves):
        if component in out:
            continue
        m = model.materials[material]
        specimen = SNCurve.for_material(m, model.sn_kind)
        out[component] = {
            "material": material,
            "surface": design.surface,
            "surface_factor": model.finishes[design.surface].factor(m),
            "size_factor": design.size_factor,
            "fatigue_notch_factor": design.fatigue_notch_factor,
            "knock_down": design.knock_down(m, model.finishes),
            "specimen_knee_MPa": specimen.knee_amplitude / 1e6,
            "design_knee_MPa": curve.knee_amplitude / 1e6,
            "knee_cycles": curve.knee_cycles,
            "design_slope": curve.slope,
            "specimen_slope": specimen.slope,
            "design_amplitude_1e5_MPa": float(curve.stress_amplitude(1e5)) / 1e6,
            "specimen_amplitude_1e5_MPa": float(specimen.stress_amplitude(1e5)) / 1e6,
        }
    return out


def landing_damage(model: FatigueModel, axle_load: np.ndarray) -> tuple[float, str]:
    step = model.flight(model.new_state(), axle_load)
    result = model.assess(step.damage, step.state, flight_cycles=1)
    return result.gear_damage, result.governing_hot_spot


def simulate(scenarios: list[LandingScenario]) -> list[tuple[LandingScenario, dict, float]]:
    """(scenario, axle loads by gear, CPU s) of each touchdown."""
    out = []
    for scenario in scenarios:
        t0 = time.process_time()
        sim = simulate_touchdown(scenario)
        out.append((scenario, sim.axle_load, time.process_time() - t0))
    return out


def landings(design: FatigueModel, specimen: FatigueModel, sims: list) -> list[dict]:
    rows = []
    for i, (scenario, axle_load, cpu) in enumerate(sims):
        for gear, loads in axle_load.items():
            d, spot = landing_damage(design, loads)
            d_specimen, _ = landing_damage(specimen, loads)
            peak = von_mises(superpose(loads, design.hot_spots.unit_stress)).max()
            rows.append(
                {
                    "landing": "CS 25.473 limit" if scenario is LIMIT_LANDING else str(i),
                    "kind": scenario.kind,
                    "gear": gear,
                    "sink_speed": scenario.sink_speed,
                    "mass_kg": scenario.mass,
                    "simulation_cpu_s": cpu,
                    "Fz_max_kN": loads[:, 2].max() / 1e3,
                    "Fx_absmax_kN": np.abs(loads[:, 0]).max() / 1e3,
                    "peak_von_mises_MPa": peak / 1e6,
                    "damage_design": d,
                    "governing_hot_spot": spot,
                    "damage_specimen": d_specimen,
                    "landings_to_fi_1": 1.0 / (SCATTER_FACTOR * d) if d > 0 else None,
                }
            )
    return rows


def summary(rows: list[dict]) -> dict:
    """Mean damage per gear landing and landings to FI = 1, over all drawn landings and per
    sink-speed bin (Table 1 draws sink speed uniformly in 0.3-3 m/s, far harsher than service)."""
    drawn = [r for r in rows if r["landing"] != "CS 25.473 limit"]

    def stats(selected: list[dict]) -> dict:
        d = np.array([r["damage_design"] for r in selected])
        d_specimen = np.array([r["damage_specimen"] for r in selected])
        return {
            "gear_landings": len(selected),
            "mean_damage_design": float(d.mean()),
            "mean_damage_specimen": float(d_specimen.mean()),
            "landings_to_fi_1_design": 1.0 / (SCATTER_FACTOR * d.mean()),
            "landings_to_fi_1_specimen": 1.0 / (SCATTER_FACTOR * d_specimen.mean()),
        }

    bins = {f"sink {lo:g}-{hi:g} m/s": [r for r in drawn if lo <= r["sink_speed"] < hi] for lo, hi in SINK_BINS}
    return {"all drawn": stats(drawn)} | {k: stats(v) for k, v in bins.items() if v}


def print_curves(curves: dict) -> None:
    print("Design S-N curves (Haibach), knock-down K = k_surface x k_size / K_f on the knee")
    print(
        f"{'component':31s} {'mat':8s} {'k_surf':>6s} {'k_size':>6s} {'K':>5s} "
        f"{'knee MPa spec->des':>18s} {'k spec->des':>12s} {'σa(1e5) MPa':>14s}  surface"
    )
    for c, r in curves.items():
        print(
            f"{c:31s} {r['material']:8s} {r['surface_factor']:6.3f} {r['size_factor']:6.3f} "
            f"{r['knock_down']:5.3f} {r['specimen_knee_MPa']:8.0f} -> "
            f"{r['design_knee_MPa']:5.0f} "
            f"{r['specimen_slope']:5.2f} -> {r['design_slope']:4.2f} "
            f"{r['specimen_amplitude_1e5_MPa']:6.0f}->{r['design_amplitude_1e5_MPa']:4.0f}  "
            f"{r['surface']}"
        )
    print()


def print_static(check: dict) -> None:
    print("Static check at design limit loads (peak von Mises over the case; elastic with Kt, nominal without)")
    print(
        f"{'case / component':44s} {'Kt':>4s} {'limit MPa':>10s} {'nominal':>8s} "
        f"{'ult/σu':>7s} {'ult nom/σu':>10s} {'lim nom/σy':>10s}"
    )
    for case, c in check.items():
        print(f"{case}  (peak |loads| {c['peak_loads_kN']} kN, kN·m)")
        for component, r in c["components"].items():
            flag = (
                "  ULTIMATE EXCEEDED"
                if r["ultimate_nominal_over_su"] > 1
                else ("  elastic peak > σu" if r["ultimate_peak_over_su"] > 1 else "")
            )
            print(
                f"  {component:42s} {r['kt']:4.1f} {r['limit_peak_MPa']:10.0f} "
                f"{r['limit_nominal_MPa']:8.0f} {r['ultimate_peak_over_su']:7.2f} "
                f"{r['ultimate_nominal_over_su']:10.2f} {r['limit_nominal_over_sy']:10.2f}{flag}"
            )
    print()


def print_landings(rows: list[dict], summ: dict) -> None:
    print(
        f"Touchdowns (draw_scenarios({N_LANDINGS}, seed={SCENARIO_SEED}) and the CS 25.473 "
        f"limit landing), SF = {SCATTER_FACTOR:g}"
    )
    print(
        f"{'landing':16s} {'kind':9s} {'gear':5s} {'sink':>5s} {'mass t':>6s} {'Fz kN':>6s} "
        f"{'|Fx| kN':>7s} {'σvM MPa':>7s} {'D design':>9s} {'D specimen':>10s} "
        f"{'to FI=1':>9s}  governing hot spot (design)"
    )
    for r in rows:
        to_fi = f"{r['landings_to_fi_1']:9.3g}" if r["landings_to_fi_1"] else f"{'-':>9s}"
        print(
            f"{r['landing']:16s} {r['kind']:9s} {r['gear']:5s} {r['sink_speed']:5.2f} "
            f"{r['mass_kg'] / 1e3:6.1f} {r['Fz_max_kN']:6.0f} {r['Fx_absmax_kN']:7.0f} "
            f"{r['peak_von_mises_MPa']:7.0f} {r['damage_design']:9.2e} "
            f"{r['damage_specimen']:10.2e} {to_fi}  {r['governing_hot_spot']}"
        )
    print(
        f"\n{'summary':22s} {'gear landings':>13s} {'mean D design':>13s} "
        f"{'to FI=1':>9s} {'mean D specimen':>15s} {'to FI=1':>9s}"
    )
    for label, r in summ.items():
        print(
            f"{label:22s} {r['gear_landings']:13d} {r['mean_damage_design']:13.2e} "
            f"{r['landings_to_fi_1_design']:9.3g} {r['mean_damage_specimen']:15.2e} "
            f"{r['landings_to_fi_1_specimen']:9.3g}"
        )


def main() -> None:
    argparse.ArgumentParser(description=__doc__.split("\n\n")[0]).parse_args()  # no options; --help
    spots = HotSpotSet.load()
    design = FatigueModel(spots)
    specimen = FatigueModel(spots, sn_basis="specimen")
    curves = design_curves(design)
    sims = simulate([*draw_scenarios(N_LANDINGS, SCENARIO_SEED), LIMIT_LANDING])
    rows = landings(design, specimen, sims)
    check = static_check(design, static_limit_cases(sims[-1][1][GEAR]))
    summ = summary(rows)
    print_curves(curves)
    print_static(check)
    print_landings(rows, summ)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(
        json.dumps(
            {
                "scatter_factor": SCATTER_FACTOR,
                "max_landing_weight_kg": MAXIMUM_LANDING_WEIGHT,
                "scenario_seed": SCENARIO_SEED,
                "design_curves": curves,
                "static_check": check,
                "landings": rows,
                "summary": summ,
            },
            indent=1,
        )
        + "\n"
    )
    print(f"wrote {RESULTS.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
