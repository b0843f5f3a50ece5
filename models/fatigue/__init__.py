"""Fatigue and remaining life of landing-gear components (Jobmann & Thielecke, §2).

Chain per flight and component: axle loads (n, 6) -> hot-spot stress by unit-load
superposition (eq. 2) -> σ_φ on planes φ in [0°, 180°) (eq. 3) -> streaming rainflow
(ASTM E1049-85) -> mean-stress correction -> S-N -> Miner damage per hot spot and plane
(eq. 1, 4) -> D_LG = max (eq. 5), FI = SF·D_LG (eq. 6), RUL (eq. 7), remaining flight cycles
(eq. 8). SI units throughout: N, N·m, Pa; cycles are counted in full cycles.

Which S-N curve: by default each hot spot's **design** curve (:mod:`models.fatigue.design`),
the material's smooth-specimen Basquin curve knocked down at the knee by
``K = k_surface · k_size / K_f`` (surface finish such as chromium-plated or cadmium-plated
300M, anodised 7075; size; a notch not already in the unit-load stresses) and unchanged at
1e3 cycles, Haibach below the knee. It is a mean curve: scatter is the scatter factor SF's
job (FI = SF·D). The hot-spot file carries each hot spot's design factors (file version 2).
The specimen curve (``FatigueModel(..., sn_basis="specimen")``) is for comparison only: a
polished 7 mm specimen outlives a plated 200 mm gear section (on the shipped gear the
specimen curve gives 7 to 1e5 times less damage per landing; see
``bench/fatigue_calibration.py``). ``model.sn_curves`` shows the curve of every hot spot::

    model = FatigueModel(HotSpotSet.load())
    curve = model.sn_curves[model.hot_spots.names.index("sliding tube lower bearing @000deg")]
    curve.knee_amplitude, curve.slope, curve.cycles_to_failure(400e6)

Counting a series (ranges and means in the series' unit, counts 1.0 or 0.5)::

    from models.fatigue import count_cycles
    c = count_cycles([-2, 1, -3, 5, -1, 3, -4, 4, -2])
    c.stress_range, c.stress_amplitude, c.mean_stress, c.count

Streaming a component flight by flight (what the worker does)::

    from models.fatigue import FatigueModel, HotSpotSet, RainflowState
    model = FatigueModel(HotSpotSet.load())             # build once, reuse
    state, damage = model.new_state(), np.zeros(model.shape)
    for loads in flights:                               # loads: (n, 6) N and N·m
        step = model.flight(state, loads)               # pure: state is not modified
        state, damage = step.state, damage + step.damage
    saved = state.to_json()                             # plain JSON, versioned, lossless
    state = RainflowState.from_json(saved)
    blob = pack_streaming_state(state, damage)          # compact bytes, versioned, lossless (what is stored)
    state, damage = unpack_streaming_state(blob)
    result = model.assess(damage, state, flight_cycles=len(flights))
    result.gear_damage, result.governing_hot_spot, result.governing_plane_deg
    result.remaining.fatigue_index, result.remaining.remaining_flight_cycles

Closed cycles are final and their damage (``step.damage``, hot spots × planes) sums flight
by flight; the residue's half cycles are added only by :meth:`FatigueModel.assess`.
Accumulating flight by flight gives the damage of the concatenated history counted at once.

Building blocks: :func:`superpose`, :func:`load_case_stress` (the paper's load cases),
:func:`plane_stress`, :func:`advance` (streaming count of any stress channels),
:func:`equivalent_amplitude` (Goodman, Gerber, Soderberg, Morrow, SWT, Walker),
:class:`SNCurve` (single slope, endurance limit, Haibach, bilinear), :func:`design_sn_curve`
with :class:`DesignFactors` and :data:`SURFACE_FINISHES`, :func:`miner_damage`,
:func:`fatigue_index`, :func:`remaining_useful_life`, :func:`remaining_flight_cycles`,
:func:`damage_rate`; a flight cycle's history from the observed touchdown:
:func:`landing_load_history` with :func:`static_axle_load`; material data in :data:`MATERIALS`;
representative hot spots of a narrow-body main gear in :data:`NARROW_BODY_MAIN_GEAR`
(see :mod:`models.fatigue.beam_model`).
"""

from models.fatigue.chain import (
    SN_BASES,
    FatigueModel,
    FlightDamage,
    GearAssessment,
    pack_streaming_state,
    unpack_streaming_state,
)
from models.fatigue.design import SURFACE_FINISHES, DesignFactors, SurfaceFinish, design_sn_curve
from models.fatigue.history import landing_load_history, static_axle_load
from models.fatigue.hotspots import NARROW_BODY_MAIN_GEAR, HotSpotSet
from models.fatigue.life import (
    RemainingLife,
    damage_rate,
    fatigue_index,
    remaining_flight_cycles,
    remaining_useful_life,
)
from models.fatigue.materials import MATERIALS, Material
from models.fatigue.meanstress import MeanStressError, equivalent_amplitude
from models.fatigue.rainflow import (
    Cycles,
    RainflowState,
    advance,
    count_cycles,
    residue_cycles,
    turning_points,
)
from models.fatigue.sn import SNCurve, miner_damage
from models.fatigue.stress import (
    LOAD_COMPONENTS,
    STRESS_COMPONENTS,
    LoadCase,
    LoadEvent,
    load_case_stress,
    plane_angles,
    plane_stress,
    superpose,
)

__all__ = [
    "LOAD_COMPONENTS",
    "MATERIALS",
    "NARROW_BODY_MAIN_GEAR",
    "SN_BASES",
    "STRESS_COMPONENTS",
    "SURFACE_FINISHES",
    "Cycles",
    "DesignFactors",
    "FatigueModel",
    "FlightDamage",
    "GearAssessment",
    "HotSpotSet",
    "LoadCase",
    "LoadEvent",
    "Material",
    "MeanStressError",
    "RainflowState",
    "RemainingLife",
    "SNCurve",
    "SurfaceFinish",
    "advance",
    "count_cycles",
    "damage_rate",
    "design_sn_curve",
    "equivalent_amplitude",
    "fatigue_index",
    "landing_load_history",
    "load_case_stress",
    "miner_damage",
    "pack_streaming_state",
    "plane_angles",
    "plane_stress",
    "remaining_flight_cycles",
    "remaining_useful_life",
    "residue_cycles",
    "static_axle_load",
    "superpose",
    "turning_points",
    "unpack_streaming_state",
]
