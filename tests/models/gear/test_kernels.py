"""The compiled gear-force and controller kernels against their reference implementations."""

import numpy as np
import pinocchio as pin
import pytest

from models.gear import LandingScenario, Runway, build_aircraft_model, load_gear_definition, rotation_from_euler
from models.gear.controllers import log3
from models.gear.dynamics import GearDynamics, integrate
from models.gear.gear_forces import GearForces
from models.gear.kinematics import cross
from models.gear.simulation import build_touchdown

D = np.radians


def crab_roll_states(runway: str):
    """A 0.25 s crab-roll touchdown integrated at ``h``: its scenario, gear model, forces, ``h`` and every
    (q, v, a) state along it."""
    scenario = LandingScenario(
        kind="side_load", mass=64500.0, cg_mac=0.25, pitch=D(6.0), roll=D(3.0), yaw=D(4.0), groundspeed=60.0,
        sink_speed=2.5, lateral_speed=1.0, duration=0.25, runway=runway,
    )  # fmt: skip
    gear_model, forces, base_forces, q0, v0 = build_touchdown(scenario, load_gear_definition())
    h, states = 5e-4, []
    dynamics = GearDynamics(forces, base_forces)
    integrate(dynamics, q0, v0, scenario.duration, h, lambda i, t, q, v, a: states.append((q, v, a)))
    return scenario, gear_model, forces, h, states


@pytest.mark.parametrize("runway", ["even", "synthetic_rough_iso_b"])
def test_compiled_gear_forces_equal_the_numpy_reference(runway):
    """tau, every contact wrench, every per-wheel and per-strut output, at each state of a crab-roll touchdown."""
    scenario, gear_model, forces, h, states = crab_roll_states(runway)
    # both implementations from fresh relaxation states along the same state sequence, one advance per state
    compiled = GearForces(gear_model, forces.runway, scenario.ambient_temperature)
    reference = GearForces(gear_model, forces.runway, scenario.ambient_temperature, backend="numpy")
    checked = []
    for i, (q, v, _) in enumerate(states):
        if i > 0:  # relaxation advanced and the strut damping linearly implicit, as in the integrator
            for implementation in (compiled, reference):
                implementation.advance(h)
                implementation.implicit_strut_damping(h)
                implementation.previous_acceleration[:] = states[i - 1][2]
        tau, fext = reference.evaluate(q, v)
        tau, wrenches, wheels = tau.copy(), np.array([f.vector for f in fext]), reference._wheel_out.copy()
        tau_c, fext_c = compiled.evaluate(q, v)
        scale = np.abs(tau).max()
        np.testing.assert_allclose(tau_c, tau, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(np.array([f.vector for f in fext_c]), wrenches, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(compiled._wheel_out, wheels, rtol=1e-12, atol=1e-12 * np.abs(wheels).max())
        np.testing.assert_allclose(compiled.force_lag, reference.force_lag, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(compiled.strut_out, reference.strut_out, rtol=1e-12, atol=1e-9)
        checked.append(compiled.normal_force.max())
    assert max(checked) > 1e5  # compared under load, not only in the air
    assert np.abs(compiled.force_lag).max() > 0.1  # and with the tyre relaxation states in use


@pytest.mark.parametrize("runway", ["even", "synthetic_rough_iso_b"])
def test_the_python_entry_kernel_is_the_observers_kernel_bit_for_bit(runway):
    """GearForces.evaluate calls kernels.gear_forces_flat (every array an argument: no tuple unboxed per call);
    the observer's compiled loops call kernels.gear_forces with the GearArrays tuple. Along a crab-roll
    touchdown, relaxation and implicit damping on, both give the same bits in every output and state."""
    from models.gear import kernels

    scenario, gear_model, forces, h, states = crab_roll_states(runway)
    flat = GearForces(gear_model, forces.runway, scenario.ambient_temperature)
    tupled = GearForces(gear_model, forces.runway, scenario.ambient_temperature)
    model, data = gear_model.model, gear_model.data

    def outputs(f: GearForces) -> list[np.ndarray]:
        return [f.tau, f.fext_array, f.force_lag, f._lag_input, f._wheel_out, f.strut_out, f._armature]

    for i, (q, v, _) in enumerate(states):
        if i > 0:
            for f in (flat, tupled):
                f.advance(h)
                f.implicit_strut_damping(h)
                f.previous_acceleration[:] = states[i - 1][2]
        flat.evaluate(q, v)
        got = [x.copy() for x in outputs(flat)]
        pin.forwardKinematics(model, data, q, v)
        kernels.gear_forces(
            q, v, tupled.tau, tupled._placements, tupled._velocities, tupled.fext_array,
            tupled.take_relaxation_step(), tupled.arrays, tupled.implicit,
        )  # fmt: skip
        for a, b in zip(got, outputs(tupled), strict=True):
            assert a.tobytes() == b.tobytes()
    assert flat.normal_force.max() > 1e5 and np.abs(flat.force_lag).max() > 0.1


def test_log3_matches_pinocchio():
    rng = np.random.default_rng(1)
    for angle in (0.0, 1e-7, 1e-3, 0.3, 2.5):
        for _ in range(5):
            axis = rng.normal(size=3)
            rotation = pin.exp3(angle * axis / np.linalg.norm(axis))
            np.testing.assert_allclose(log3(rotation), pin.log3(rotation), atol=1e-12)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_camber_thrust_of_a_rolled_free_rolling_wheel(backend):
    """Wings rolled 3 deg right-wing-down, wheels rolling freely on the ground (no slip): every loaded tyre
    pushes toward the side it leans to, F_y = -C_gamma * gamma with gamma the roll angle (world y, left > 0)."""
    definition = load_gear_definition()
    gear_model = build_aircraft_model(definition, 60000.0, 0.25)
    forces = GearForces(gear_model, Runway.even(), 288.15, backend=backend)
    model, data = gear_model.model, gear_model.data
    roll = D(3.0)
    q = pin.neutral(model)
    q[3:7] = pin.Quaternion(rotation_from_euler(roll, 0.0, 0.0)).coeffs()
    pin.forwardKinematics(model, data, q)
    centres = np.array([data.oMi[j].translation for j in forces.wheel_joints])
    q[2] = -(centres[:, 2] - forces.tyres.unloaded_radius).min() - 0.06  # lowest tyre 6 cm deflected
    v = np.zeros(model.nv)
    v[0] = 60.0  # body x = world x (no pitch, no yaw)
    forces.evaluate(q, v)
    radius = forces.tyres.unloaded_radius - np.maximum(forces.deflection, 0.0) / 3.0
    for (name, k, _), r in zip(gear_model.wheels, radius):
        v[gear_model.gears[name].wheel_v[k - 1]] = 60.0 / r  # free rolling: slip ratio 0
    forces.evaluate(q, v)
    loaded = forces.normal_force > 0.0
    assert loaded.sum() >= 2 and np.abs(forces.slip_ratio[loaded]).max() < 1e-9
    expected = -forces.tyres.camber_stiffness * roll
    np.testing.assert_allclose(forces.contact_force[1, loaded], expected[loaded], rtol=1e-6)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_side_force_and_aligning_moment_follow_the_relaxation_length(backend):
    """Free-rolling wheels given a constant slip angle (1 m/s sideways at 60 m/s) from rest: the side force
    and the aligning moment both build up as a first-order lag over the lateral relaxation length sigma
    (Pacejka 2012 sec. 7.2), ``y = c (1 - (tau/h)(e^(h/tau) - 1) e^(-t/tau))`` with ``tau = sigma / V`` for the
    input ramped over the first step (the advance's linear input)."""
    definition = load_gear_definition()
    gear_model = build_aircraft_model(definition, 60000.0, 0.25)
    forces = GearForces(gear_model, Runway.even(), 288.15, backend=backend)
    model, data = gear_model.model, gear_model.data
    q = pin.neutral(model)
    pin.forwardKinematics(model, data, q)
    centres = np.array([data.oMi[j].translation for j in forces.wheel_joints])
    q[2] = -(centres[:, 2] - forces.tyres.unloaded_radius).min() - 0.06
    v = np.zeros(model.nv)
    v[0], v[1] = 60.0, 1.0
    forces.evaluate(q, v)
    radius = forces.tyres.unloaded_radius - np.maximum(forces.deflection, 0.0) / 3.0
    for (name, k, _), r in zip(gear_model.wheels, radius):
        v[gear_model.gears[name].wheel_v[k - 1]] = 60.0 / r  # free rolling: slip ratio 0
    forces.evaluate(q, v)  # never advanced: the steady forces
    loaded = forces.normal_force > 0.0
    steady_fy = forces.contact_force[1, loaded].copy()
    steady_mz = forces.contact_moment[2, loaded].copy()
    assert np.all(steady_fy < -1e3) and np.all(steady_mz > 10.0)  # toward the slip, restoring moment
    h = 1e-3
    tau = forces.tyres.lateral_relaxation_length[loaded] / 60.0
    for step in range(1, 41):
        forces.advance(h)
        forces.evaluate(q, v)
        expected = 1.0 - tau / h * np.expm1(h / tau) * np.exp(-step * h / tau)
        np.testing.assert_allclose(forces.contact_force[1, loaded] / steady_fy, expected, rtol=1e-9)
        np.testing.assert_allclose(forces.contact_moment[2, loaded] / steady_mz, expected, rtol=1e-9)
    assert expected.min() > 0.95  # followed to the steady state


def test_cross_is_numpys_cross():
    """models.gear.kinematics.cross: the same values as np.cross, bit for bit, broadcast as np.cross."""
    rng = np.random.default_rng(3)
    for a_shape, b_shape in [((3,), (3,)), ((50, 3), (3,)), ((50, 3), (50, 3)), ((3,), (4, 50, 3))]:
        a, b = rng.normal(size=a_shape), rng.normal(size=b_shape)
        np.testing.assert_array_equal(cross(a, b), np.cross(a, b))


def test_gear_forces_share_the_tables_of_equal_parameters():
    """The shock absorbers and flexibilities are built once per parameters (and temperature): a second GearForces of
    the same gears reuses them, another temperature gets its own gas-spring tables."""
    gear_model = build_aircraft_model(load_gear_definition(), 60_000.0, 0.25)
    first, again = (GearForces(gear_model, Runway.from_spec("even"), 288.15) for _ in range(2))
    warm = GearForces(gear_model, Runway.from_spec("even"), 318.15)
    assert first.flexibilities and all(again.flexibilities[n] is f for n, f in first.flexibilities.items())
    for name, shock_absorber in first.shock_absorbers.items():
        assert again.shock_absorbers[name] is shock_absorber
        assert np.all(warm.shock_absorbers[name].spring_force_table > shock_absorber.spring_force_table)
