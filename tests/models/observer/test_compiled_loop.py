"""The compiled prescribed phase (models.observer.kernels.prescribed_run) against the same step loop written with
Pinocchio (forwardKinematics in GearForces.evaluate, rnea, crba, a dense solve of the gear blocks), from the states
and recorded motion of every prescribed run of a real observation (main run and lateral-velocity trial runs)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from models.gear import LandingScenario, load_gear_definition, simulate_touchdown
from models.gear.kernels import se3_array, spatial_array
from models.observer import ObserverOptions, kernels, load_aircraft_definition, observe
from models.observer.simulation import (
    CORNERING_PERTURBATION,
    MASS_MATRIX_TOLERANCE,
    LoadHistory,
    ObserverModel,
    _Recorder,
)
from models.synth import load_sensor_suite
from models.synth.dataset import record_flight

SCENARIO = LandingScenario(
    kind="side_load", mass=61_000.0, cg_mac=0.24, pitch=np.deg2rad(5.5), roll=np.deg2rad(-1.5),
    yaw=np.deg2rad(-3.0), groundspeed=66.0, sink_speed=2.2, lateral_speed=-1.2, ambient_temperature=295.0,
    duration=1.5, seed=8_812,
)  # fmt: skip


def pinocchio_prescribed_phase(
    m: ObserverModel, q: np.ndarray, v: np.ndarray, start: float, duration: float, *motion_args: Any, lateral: bool
) -> LoadHistory:
    """The prescribed phase of ObserverModel.prescribed_phase's docstring, step by step in Python on Pinocchio."""
    model, data, forces = m.model, m.data, m.gear_forces
    h, stride = m.options.time_step, m.output_stride
    n = max(int(duration / h), 1)
    motion, offset, heading, velocity = motion_args
    base_q, base_v, base_a, side = m.base_trajectory(q, v, start + offset + np.arange(n) * h, motion, heading, velocity)
    q, v, a, half = q.copy(), v.copy(), np.zeros(model.nv), np.zeros(model.nv)
    recorder = _Recorder(n // stride + 1)
    placements, wrenches = se3_array(data.oMi, model.njoints), spatial_array(data.f, model.njoints)
    forces.implicit_strut_damping(h)
    mass, mass_q = np.zeros((model.nv, model.nv)), np.full(m.shape_q.size, np.inf)
    for i in range(n):
        if i > 0:
            half[6:] = v[6:] + 0.5 * h * a[6:]
            q[7:] += h * half[6:]
            v[6:] = half[6:] + 0.5 * h * a[6:]
        q[:7], v[:6], a[:6] = base_q[i], base_v[i], base_a[i]
        forces.advance(h)
        forces.previous_acceleration[6:] = a[6:]
        tau, fext = forces.evaluate(q, v)
        a[6:] = 0.0
        bias = pin.rnea(model, data, q, v, a, fext)
        if np.abs(q[m.shape_q] - mass_q).max() > MASS_MATRIX_TOLERANCE:
            mass, mass_q = pin.crba(model, data, q).copy(), q[m.shape_q]
        for first, size in m.gear_blocks:
            block = slice(first, first + size)
            upper = np.triu(mass[block, block])
            a[block] = np.linalg.solve(upper + np.triu(upper, 1).T, tau[block] - bias[block])
        if i > 0:
            v[6:] = half[6:] + 0.5 * h * a[6:]
        if i % stride == 0:
            k = recorder.count
            if lateral:
                recorder.side_force[k] = forces.contact_force[1].sum()
                recorder.cornering[k] = kernels.cornering_stiffness(
                    m.tyre_table, forces.normal_force, forces.slip_ratio, forces.slip_angle, CORNERING_PERTURBATION
                )
                recorder.recorded_side_force[k] = side[i]
                recorder.wrench[k] = np.nan
            else:
                pin.rnea(model, data, q, v, a, fext)
                recorder.wrench[k] = wrenches[m.axle_joints]
            recorder.frames[k] = placements[m.frame_joints]
            recorder.time[k] = start + i * h
            recorder.count += 1
    forces.implicit_strut_damping(0.0)
    return recorder.history()


@pytest.fixture(scope="module")
def runs() -> list[tuple[LoadHistory, LoadHistory, bool]]:
    """(compiled, Pinocchio, lateral) histories of every prescribed run of one observation (200 Hz, no noise)."""
    definition = load_gear_definition()
    flight, _ = record_flight(
        simulate_touchdown(SCENARIO, definition),
        SCENARIO,
        load_sensor_suite(),
        definition.cg_from_datum(0.24),
        rate=200.0,
    )
    compiled = ObserverModel.prescribed_phase
    pairs = []

    def both(m: ObserverModel, q: np.ndarray, v: np.ndarray, start: float, duration: float, *args: Any) -> LoadHistory:
        tyre_states = m.gear_forces.force_lag.copy(), m.gear_forces._lag_input.copy()
        history = compiled(m, q, v, start, duration, *args)
        after = m.gear_forces.force_lag.copy(), m.gear_forces._lag_input.copy()
        m.gear_forces.force_lag[:], m.gear_forces._lag_input[:] = tyre_states
        lateral = bool(args[4]) if len(args) > 4 else False
        reference = pinocchio_prescribed_phase(m, q, v, start, duration, *args[:4], lateral=lateral)
        for state, expected in zip((m.gear_forces.force_lag, m.gear_forces._lag_input), after):
            np.testing.assert_allclose(state, expected, rtol=1e-9, atol=1e-12)  # the same relaxation states after
        pairs.append((history, reference, lateral))
        return history

    patch = pytest.MonkeyPatch()
    patch.setattr(ObserverModel, "prescribed_phase", both)
    try:
        observe(flight, load_aircraft_definition(), ObserverOptions(ambient_temperature=SCENARIO.ambient_temperature))
    finally:
        patch.undo()
    return pairs


def test_every_run_equals_the_pinocchio_loop(runs):
    """Axle loads, axle frames, trial side forces and cornering stiffness to 1e-9 of each series' largest value."""
    assert {lateral for *_, lateral in runs} == {True, False} and len(runs) >= 3
    for compiled, reference, lateral in runs:
        np.testing.assert_array_equal(compiled.time, reference.time)
        assert compiled.time.size > 500  # a real run: over 0.5 s at 1 kHz
        series = ["body_from_axle"] + (["side_force", "cornering", "recorded_side_force"] if lateral else ["axle_load"])
        for name in series:
            got, expected = getattr(compiled, name), getattr(reference, name)
            finite = np.isfinite(expected)
            np.testing.assert_array_equal(np.isfinite(got), finite)
            scale = np.abs(expected[finite]).max()
            assert scale > 0, name
            np.testing.assert_allclose(got[finite], expected[finite], rtol=0, atol=1e-9 * scale, err_msg=name)
    main = next(c for c, _, lateral in runs if not lateral)
    assert np.abs(main.axle_load[:, :, 2]).max() > 1e5  # the gears under load
