"""Stress superposition, critical plane, hot-spot data and the per-flight chain."""

from __future__ import annotations

import json

import numpy as np
import pytest

from models.fatigue import (
    FatigueModel,
    HotSpotSet,
    LoadCase,
    LoadEvent,
    RainflowState,
    count_cycles,
    load_case_stress,
    pack_streaming_state,
    plane_angles,
    plane_stress,
    superpose,
    unpack_streaming_state,
)
from models.fatigue.beam_model import SECTIONS, narrow_body_main_gear
from models.fatigue.design import DesignFactors
from models.fatigue.hotspots import NARROW_BODY_MAIN_GEAR
from models.fatigue.life import remaining_flight_cycles
from models.fatigue.rainflow import advance
from models.gear import load_gear_definition

MPA = 1e6


def tensor_from_principal(s1: float, s2: float, theta: float) -> np.ndarray:
    c, s = np.cos(2 * theta), np.sin(2 * theta)
    return np.array([(s1 + s2) / 2 + (s1 - s2) / 2 * c, (s1 + s2) / 2 - (s1 - s2) / 2 * c, (s1 - s2) / 2 * s])


def test_plane_stress_is_the_rotated_normal_stress():
    tensor = np.array([120.0, -40.0, 65.0])
    matrix = np.array([[tensor[0], tensor[2]], [tensor[2], tensor[1]]])
    angles = plane_angles(5.0)
    normals = np.column_stack([np.cos(angles), np.sin(angles)])
    expected = np.einsum("pi,ij,pj->p", normals, matrix, normals)
    np.testing.assert_allclose(plane_stress(tensor, angles), expected, rtol=1e-13, atol=1e-12)
    assert angles.size == 36 and np.rad2deg(angles[-1]) == pytest.approx(175.0)


def test_critical_plane_under_proportional_loading_is_principal():
    s1, s2, theta = 300 * MPA, -100 * MPA, np.deg2rad(30.0)
    tensor = tensor_from_principal(s1, s2, theta)
    scale = np.cumsum(np.random.default_rng(2).standard_normal(400))
    history = plane_stress(scale[:, None] * tensor, plane_angles(5.0))  # (n, planes)
    largest = np.array([count_cycles(history[:, p]).stress_amplitude.max() for p in range(history.shape[1])])
    scale_amplitude = count_cycles(scale).stress_amplitude.max()
    assert largest.max() == pytest.approx(abs(s1) * scale_amplitude, rel=1e-12)
    assert np.rad2deg(plane_angles(5.0)[largest.argmax()]) == pytest.approx(30.0)


def single_spot_model(tensor_per_fz: np.ndarray, **kwargs) -> FatigueModel:
    unit = np.zeros((1, 6, 3))
    unit[0, 2] = tensor_per_fz
    spots = HotSpotSet(("spot",), ("test part",), ("300M",), unit, design=(DesignFactors("machined, shot peened"),))
    return FatigueModel(spots, **kwargs)


def test_governing_plane_of_the_model_matches_principal_direction():
    tensor = tensor_from_principal(2000.0, -500.0, np.deg2rad(65.0))  # Pa per N of Fz
    model = single_spot_model(tensor)
    loads = np.zeros((200, 6))
    loads[:, 2] = 2e5 * np.sin(np.linspace(0, 20 * np.pi, 200)) + 2.5e5
    step = model.flight(model.new_state(), loads)
    result = model.assess(step.damage, step.state, flight_cycles=1)
    assert result.governing_plane_deg == pytest.approx(65.0)
    assert result.gear_damage > 0
    # defaults: SF = 3 and an unchanged damage rate (eq. 7, 8 with d = 1)
    expected = remaining_flight_cycles(result.gear_damage, 1, 3.0, 1.0)
    assert result.remaining == expected and result.remaining.fatigue_index == 3.0 * result.gear_damage


def test_superposition_matches_explicit_sum():
    rng = np.random.default_rng(4)
    unit = rng.standard_normal((5, 6, 3))
    loads = rng.standard_normal((20, 6)) * 1e5
    expected = sum(loads[:, k, None, None] * unit[None, :, k, :] for k in range(6))
    np.testing.assert_allclose(superpose(loads, unit), expected, rtol=1e-12)


def test_load_case_mode_scales_by_the_predominant_load_only():
    rng = np.random.default_rng(8)
    unit = rng.standard_normal((3, 6, 3))
    loads = rng.standard_normal((30, 6)) * 1e5
    cases = {"impact": LoadCase("impact", "Fz", unit[:, 2]), "spin-up": LoadCase("spin-up", "Fx", unit[:, 0])}
    events = [LoadEvent(0, 10, "impact"), LoadEvent(10, 25, "spin-up")]
    stress = load_case_stress(loads, events, cases)
    np.testing.assert_allclose(stress[:10], loads[:10, 2, None, None] * unit[None, :, 2])
    np.testing.assert_allclose(stress[10:25], loads[10:25, 0, None, None] * unit[None, :, 0])
    assert not stress[25:].any()
    with pytest.raises(ValueError, match="overlaps"):
        load_case_stress(loads, events + [LoadEvent(5, 12, "impact")], cases)
    with pytest.raises(ValueError, match="overlaps"):  # overlaps late in the history are seen too
        load_case_stress(
            loads, [LoadEvent(0, 10, "impact"), LoadEvent(12, 20, "impact"), LoadEvent(19, 30, "spin-up")], cases
        )


def test_plane_step_and_predominant_load_are_validated():
    assert plane_angles(180.0).tolist() == [0.0]
    assert plane_angles(90.0).size == 2
    for step in (0.0, -5.0, 180.5):
        with pytest.raises(ValueError, match="plane step"):
            plane_angles(step)
    assert LoadCase("moment case", "Mz", np.zeros((2, 3))).predominant_load == "Mz"
    with pytest.raises(ValueError, match="predominant load"):
        LoadCase("bad", "Fq", np.zeros((2, 3)))


def test_load_case_model_equals_superposition_for_single_load_events():
    spots = narrow_body_main_gear()
    loads = np.zeros((300, 6))
    loads[:, 2] = 3e5 * np.abs(np.sin(np.linspace(0, 6 * np.pi, 300)))
    cases = {"landing": LoadCase("landing", "Fz", spots.unit_stress[:, 2])}
    by_case = FatigueModel(spots, load_cases=cases)
    superposed = FatigueModel(spots)
    a = by_case.flight(by_case.new_state(), loads, [LoadEvent(0, 300, "landing")])
    b = superposed.flight(superposed.new_state(), loads)
    np.testing.assert_allclose(a.damage, b.damage, rtol=1e-12, atol=0)
    with pytest.raises(ValueError, match="load_events"):
        by_case.flight(by_case.new_state(), loads)


def landing_loads(n: int, rng: np.random.Generator) -> np.ndarray:
    t = np.arange(n) / 1000.0
    after = np.clip(t - 0.2, 0, None)
    rebound = 1 + 0.3 * np.exp(-after / 0.3) * np.sin(19 * after)
    fz = 3.0e5 * (1 - np.exp(-after / 0.08)) * rebound
    spin_up = -1.5e5 * np.exp(-(((t - 0.3) / 0.05) ** 2))
    fx = spin_up + 4e4 * np.exp(-after / 0.4) * np.sin(75 * after)
    fy = 2e4 * np.sin(9.4 * t) * np.exp(-after)
    loads = np.column_stack([fx, fy, fz, 0.1 * fz * np.sin(4.4 * t), -0.5 * fx, 1e3 * np.sin(50 * t)])
    return loads + rng.standard_normal(loads.shape) * [200, 100, 500, 50, 50, 10]


def test_flight_by_flight_damage_equals_whole_history():
    spots = narrow_body_main_gear()
    model = FatigueModel(spots)
    rng = np.random.default_rng(12)
    flights = [landing_loads(int(rng.integers(200, 600)), rng) for _ in range(4)]
    for f in flights:
        f[:20] = 0.0  # airborne, exactly zero loads (plateaus)
    state, damage = model.new_state(), np.zeros(model.shape)
    for loads in flights:
        step = model.flight(state, loads)
        state = RainflowState.from_json(json.dumps(step.state.to_json()))
        damage = damage + step.damage
    streamed = model.assess(damage, state, flight_cycles=len(flights))
    whole = model.flight(model.new_state(), np.concatenate(flights))
    batch = model.assess(whole.damage, whole.state, flight_cycles=len(flights))
    np.testing.assert_allclose(streamed.damage, batch.damage, rtol=1e-12, atol=0)
    assert streamed.gear_damage > 0
    assert streamed.governing_hot_spot == batch.governing_hot_spot


def test_chain_damage_matches_independent_per_channel_count():
    spots = narrow_body_main_gear()
    model = FatigueModel(spots, sn_basis="specimen", mean_stress_method="goodman")
    loads = landing_loads(400, np.random.default_rng(1))
    step = model.flight(model.new_state(), loads)
    result = model.assess(step.damage, step.state, flight_cycles=1)
    e, p = 16, 0  # sliding tube lower bearing, front point, plane 0
    history = loads @ spots.unit_stress[e, :, 0]  # σ_φ at φ = 0 is σxx
    cycles = count_cycles(history)
    material = model.materials[spots.materials[e]]
    from models.fatigue.meanstress import equivalent_amplitude
    from models.fatigue.sn import SNCurve, miner_damage

    amplitude = equivalent_amplitude(cycles.stress_amplitude, cycles.mean_stress, material)
    expected = miner_damage(amplitude, cycles.count, SNCurve.for_material(material, "haibach"))
    assert result.damage[e, p] == pytest.approx(expected, rel=1e-12)


def test_flight_is_pure_and_rejects_foreign_state():
    model = FatigueModel(narrow_body_main_gear())
    loads = landing_loads(300, np.random.default_rng(3))
    state = model.flight(model.new_state(), loads).state
    saved = state.to_json()
    a = model.flight(state, loads)
    b = model.flight(state, loads)
    assert state.to_json() == saved
    np.testing.assert_array_equal(a.damage, b.damage)
    with pytest.raises(ValueError, match="state"):
        model.flight(RainflowState.empty(3), loads)


def test_advance_matches_chain_plane_stress():
    model = FatigueModel(narrow_body_main_gear(), plane_step_deg=30.0)
    loads = landing_loads(250, np.random.default_rng(6))
    history = model.plane_stress(loads).reshape(loads.shape[0], -1)
    s1, c1 = advance(RainflowState.empty(history.shape[1]), history)
    step = model.flight(model.new_state(), loads)
    np.testing.assert_array_equal(s1.residue_values, step.state.residue_values)
    np.testing.assert_allclose(model.cycle_damage(c1), step.damage, rtol=1e-12, atol=0)


def test_shipped_hot_spot_file_is_the_beam_model():
    shipped = HotSpotSet.load(NARROW_BODY_MAIN_GEAR)
    built = narrow_body_main_gear()
    assert shipped.names == built.names and shipped.materials == built.materials
    np.testing.assert_array_equal(shipped.unit_stress, built.unit_stress)
    assert len(shipped) == 50
    again = HotSpotSet.from_json(json.loads(json.dumps(shipped.to_json())))
    np.testing.assert_array_equal(again.unit_stress, shipped.unit_stress)


def test_beam_model_sections_by_hand():
    spots = narrow_body_main_gear()
    tube = next(s for s in SECTIONS if s.name == "sliding tube lower bearing")
    front = spots.names.index("sliding tube lower bearing @000deg")
    kt, r, h = tube.stress_concentration, tube.outer_diameter / 2, tube.centre[2]
    # unit Fz (up) compresses the tube; unit Fx (forward) at the axle bends it, front fibre
    # in compression: σ = -Fx·h·R/I
    assert spots.unit_stress[front, 2, 0] == pytest.approx(-kt / tube.area, rel=1e-12)
    assert spots.unit_stress[front, 0, 0] == pytest.approx(-kt * h * r / tube.second_moment, rel=1e-12)
    # around the circumference bending cancels: the mean σxx is the axial stress for every load
    ring = [i for i, n in enumerate(spots.names) if n.startswith("sliding tube lower bearing")]
    mean = spots.unit_stress[ring, :, 0].mean(axis=0)
    np.testing.assert_allclose(mean, [0, 0, -kt / tube.area, 0, 0, 0], atol=1e-9)
    lug = spots.names.index("upper torque-link lug")
    assert spots.unit_stress[lug, 5, 0] == pytest.approx(2.5 / (0.25 * 2.1e-3), rel=1e-12)


def test_beam_model_wheels_at_the_gear_definition_spacing():
    # The wheel force acts at a = wheel_half_spacing of the gear definition, outboard of the
    # hub bearing at y = 0.30 m: unit Fz bends the bearing with 0.5·(a - 0.30), unit Mx (wheel
    # forces ±Mx/(2a)) with (a - 0.30)/(2a); σ at the bottom fibre = M·R/I·Kt.
    a = load_gear_definition().main_gears["MLG-L"].wheel_half_spacing
    spots = narrow_body_main_gear()
    hub = next(s for s in SECTIONS if s.name == "axle-L hub inboard bearing")
    bottom = spots.names.index("axle-L hub inboard bearing @090deg")
    per_moment = hub.stress_concentration * (hub.outer_diameter / 2) / hub.second_moment
    arm = a - hub.centre[1]
    assert spots.unit_stress[bottom, 2, 0] == pytest.approx(per_moment * 0.5 * arm, rel=1e-12)
    assert spots.unit_stress[bottom, 3, 0] == pytest.approx(per_moment * arm / (2 * a), rel=1e-12)


def test_hot_spot_file_rejects_wrong_format():
    doc = narrow_body_main_gear().to_json()
    with pytest.raises(ValueError):
        HotSpotSet.from_json({**doc, "version": 3})
    with pytest.raises(ValueError):
        HotSpotSet.from_json({**doc, "load_components": ["Fz", "Fx", "Fy", "Mx", "My", "Mz"]})


def test_flights_starting_on_the_last_value_stream_like_the_whole_history():
    # Flights that begin and end airborne at exactly zero load: every channel's next samples
    # start on its residue's last value.
    model = FatigueModel(narrow_body_main_gear(), plane_step_deg=15.0)
    rng = np.random.default_rng(21)
    flights = []
    for _ in range(3):
        loads = landing_loads(int(rng.integers(150, 300)), rng)
        loads[:10] = 0.0
        loads[-10:] = 0.0
        flights.append(loads)
    state, damage = model.new_state(), np.zeros(model.shape)
    for loads in flights:
        step = model.flight(state, loads)
        state, damage = step.state, damage + step.damage
    whole = model.flight(model.new_state(), np.concatenate(flights))
    np.testing.assert_array_equal(state.residue_values, whole.state.residue_values)
    streamed = model.assess(damage, state, 3).damage
    np.testing.assert_allclose(streamed, model.assess(whole.damage, whole.state, 3).damage, rtol=1e-12, atol=0)


def test_noisy_flights_damage_every_channel_as_the_rainflow_package_counts_it():
    """Two noisy flights in a row (a resumed state, buffers reused): the damage of every channel of a few hot
    spots equals Miner's sum over the ``rainflow`` package's cycles of that channel's whole history."""
    import rainflow

    from models.fatigue.meanstress import equivalent_amplitude

    spots = narrow_body_main_gear()
    model = FatigueModel(spots, plane_step_deg=30.0)
    rng = np.random.default_rng(31)
    flights = [landing_loads(1500, rng), landing_loads(1500, rng)]
    first = model.flight(model.new_state(), flights[0])
    second = model.flight(first.state, flights[1])
    kept = first.damage.copy()
    assert second.n_closed_cycles > 10_000  # noise: many small cycles per channel
    np.testing.assert_array_equal(first.damage, kept)  # the second flight reused the buffers, not the result
    assessed = model.assess(first.damage + second.damage, second.state, flight_cycles=2).damage
    stress = model.plane_stress(np.concatenate(flights))
    for e in (0, 16, len(spots) - 1):
        material = model.materials[spots.materials[e]]
        for p in range(model.shape[1]):
            cycles = np.array([c[:3] for c in rainflow.extract_cycles(stress[:, e, p])])
            amplitude = equivalent_amplitude(cycles[:, 0] / 2, cycles[:, 1], material)
            expected = np.sum(model.sn_curves[e].damage(amplitude, cycles[:, 2]))
            assert assessed[e, p] == pytest.approx(expected, rel=1e-12), (e, p)


def test_plane_stress_blocks_are_the_unit_stress_product_reused_or_fresh():
    model = FatigueModel(narrow_body_main_gear())
    loads = landing_loads(700, np.random.default_rng(8))
    expected = model.plane_stress(loads).reshape(loads.shape[0], -1).T
    direct = np.einsum("epk,tk->ept", plane_unit_stress_of(model), loads).reshape(expected.shape)
    np.testing.assert_allclose(expected, direct, rtol=1e-13, atol=1e-6)
    at = 0
    for block in model.plane_stress_blocks(loads, reuse=True):  # one array, overwritten block by block
        np.testing.assert_array_equal(block, expected[at : at + block.shape[0]])
        at += block.shape[0]
    assert at == expected.shape[0]


def plane_unit_stress_of(model: FatigueModel) -> np.ndarray:
    from models.fatigue.stress import plane_unit_stress

    return plane_unit_stress(model.hot_spots.unit_stress, plane_angles(model.plane_step_deg))


def test_packed_streaming_state_round_trips_exactly_and_refuses_what_it_did_not_write():
    spots = narrow_body_main_gear()
    model = FatigueModel(spots)
    rng = np.random.default_rng(3)
    step = model.flight(model.new_state(), landing_loads(400, rng))
    closed = step.damage + rng.random(model.shape) * 1e-300  # subnormal-scale bits must survive too
    blob = pack_streaming_state(step.state, closed)
    assert len(blob) < 0.6 * len(json.dumps(step.state.to_json()))  # what the JSON column held
    state, damage = unpack_streaming_state(blob)
    assert state.offsets.tobytes() == step.state.offsets.tobytes()
    assert state.residue_values.tobytes() == step.state.residue_values.tobytes()
    assert damage.tobytes() == closed.tobytes() and damage.flags.writeable
    assert pack_streaming_state(state, damage) == blob
    # the state carries on counting as if it had never been stored
    later = landing_loads(300, rng)
    np.testing.assert_array_equal(model.flight(state, later).damage, model.flight(step.state, later).damage)
    empty, nothing = unpack_streaming_state(pack_streaming_state(model.new_state(), np.zeros(model.shape)))
    assert empty.n_channels == model.shape[0] * model.shape[1] and empty.residue_values.size == 0
    assert not nothing.any()
    for bad in (blob[:-8], blob + b"\0" * 8, b"GLSX" + blob[4:], blob[:10], blob[:4] + b"\2" + blob[5:]):
        with pytest.raises(ValueError):
            unpack_streaming_state(bad)
