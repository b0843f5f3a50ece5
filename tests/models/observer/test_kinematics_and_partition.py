"""Airframe motion from recorded channels, and the prescribed-motion partition of the equations of motion."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

from models.flight_data import parameters as names
from models.gear import GearDynamics
from models.gear.dynamics import integrate
from models.gear.kernels import se3_array, spatial_array
from models.gear.kinematics import rotation_from_euler, rotation_from_quaternion
from models.observer import ObserverOptions, load_aircraft_definition, simulation
from models.observer.channels import FlightChannels, Series
from models.observer.kinematics import RecordedMotion, body_rates_from_euler, quaternion_from_euler
from models.observer.simulation import AlignmentEvent, ObserverModel, _Recorder
from models.synth.kinematics import FLU_TO_FRD, point_acceleration, specific_force

RNG = np.random.default_rng(5)


def test_quaternion_from_euler_is_the_model_convention():
    angles = RNG.uniform(-0.5, 0.5, (20, 3))
    q = quaternion_from_euler(*angles.T)
    for angle, rotation in zip(angles, rotation_from_quaternion(q)):
        np.testing.assert_allclose(rotation, rotation_from_euler(*angle), atol=1e-12)


def test_body_rates_from_euler_match_the_rotation_derivative():
    t = np.linspace(0.0, 1.0, 2001)
    roll, pitch, yaw = 0.1 * np.sin(3 * t), 0.08 + 0.05 * t**2, -0.2 * np.cos(2 * t)
    rotation = np.array([rotation_from_euler(*a) for a in zip(roll, pitch, yaw)])
    k = 1000
    skew = rotation[k].T @ (rotation[k + 1] - rotation[k - 1]) / (t[k + 1] - t[k - 1])
    omega_flu = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
    derivative = [np.gradient(x, t)[k] for x in (roll, pitch, yaw)]
    rates = body_rates_from_euler(roll[k], pitch[k], *derivative)
    np.testing.assert_allclose(rates * FLU_TO_FRD, omega_flu, atol=1e-5)


def channels_of(t: np.ndarray, values: dict[str, np.ndarray]) -> FlightChannels:
    return FlightChannels({n: Series(n, t, v, 1.0 / (t[1] - t[0])) for n, v in values.items()})


def test_cg_acceleration_recovers_the_rigid_body_motion():
    """IMU specific force of a rotating, accelerating airframe (models.synth formula) back to the CG."""
    t = np.arange(0.0, 1.0, 1e-3)
    roll, pitch, yaw = 0.05 * np.sin(4 * t), 0.1 + 0.2 * t**2, 0.02 * t
    rates_frd = body_rates_from_euler(roll, pitch, 0.2 * np.cos(4 * t), 0.4 * t, np.full_like(t, 0.02))
    omega = rates_frd * FLU_TO_FRD
    alpha = np.gradient(omega, t, axis=0)
    rotation = np.array([rotation_from_euler(*a) for a in zip(roll, pitch, yaw)])
    accel_cg = np.stack([0.3 * np.ones_like(t), np.sin(5 * t), -2.0 + t], -1)  # body, classical
    offset = np.array([12.0, 0.5, -1.0])
    imu = specific_force(point_acceleration(accel_cg, omega, alpha, offset), rotation) * FLU_TO_FRD
    values = {
        names.ACCELERATION_LONGITUDINAL: imu[:, 0],
        names.ACCELERATION_LATERAL: imu[:, 1],
        names.ACCELERATION_NORMAL: -imu[:, 2],
        names.ROLL: roll,
        names.PITCH: pitch,
        names.HEADING: yaw,
        names.ROLL_RATE: rates_frd[:, 0],
        names.PITCH_RATE: rates_frd[:, 1],
        names.YAW_RATE: rates_frd[:, 2],
    }
    motion = RecordedMotion(channels_of(t, values), offset)
    inner = slice(10, -10)
    recovered = motion.cg_acceleration(t[inner], motion.attitude(t[inner], 0.0))
    # the angular acceleration is low-passed at 20 Hz: exact inside, within 60 ms of the ends up to 5 mm/s^2 off
    np.testing.assert_allclose(recovered[50:-50], accel_cg[inner][50:-50], atol=2e-4)
    np.testing.assert_allclose(recovered, accel_cg[inner], atol=1e-2)
    derived = RecordedMotion(channels_of(t, {k: v for k, v in values.items() if "Rate" not in k}), offset)
    assert derived.rates_derived
    np.testing.assert_allclose(derived.angular_velocity(t), omega, atol=1e-3)  # 0.06 deg/s, ends included


@pytest.fixture(scope="module")
def observer_model() -> ObserverModel:
    return ObserverModel(load_aircraft_definition(), 58_000.0, 0.25, ObserverOptions())


def test_prescribed_partition_reproduces_forward_dynamics(observer_model):
    """With the base acceleration that aba gives, the partitioned solve returns aba's gear accelerations."""
    m = observer_model
    quaternion = Rotation.from_euler("xyz", [0.03, -0.08, 0.01]).as_quat()
    q, v = m.initial_state(quaternion, np.array([0.01, -0.02, 0.005]), np.array([60.0, 0.5, -1.5]))
    q[2] -= 0.08  # tyres and struts loaded
    q[7:] += RNG.uniform(-0.01, 0.01, m.model.nq - 7)
    v[6:] = RNG.uniform(-1.0, 1.0, m.model.nv - 6)
    tau, fext = m.gear_forces.evaluate(q, v)
    tau[:6] = RNG.normal(0.0, 1e4, 6)
    expected = pin.aba(m.model, m.data, q, v, tau, fext).copy()
    assert np.abs(expected[6:]).max() > 10.0  # a real test: the gears accelerate
    a = np.zeros(m.model.nv)
    a[:6] = expected[:6]
    m.gear_acceleration(q, v, a)
    np.testing.assert_allclose(a[6:], expected[6:], rtol=1e-8, atol=1e-6 * np.abs(expected[6:]).max())


def test_initial_state_just_above_the_runway(observer_model):
    m = observer_model
    q, v = m.initial_state(quaternion_from_euler(*np.array([[0.04], [0.1], [0.0]]))[0], np.zeros(3), np.zeros(3))
    m.gear_forces.evaluate(q, v)
    assert np.all(m.gear_forces.normal_force == 0.0)
    lowered = q.copy()
    lowered[2] -= 2 * m.options.initial_clearance + 0.002  # 1 mm under: one main tyre touches, not the nose
    m.gear_forces.evaluate(lowered, v)
    touching = m.gear_forces.normal_force > 0
    assert touching.sum() >= 1 and not touching[-2:].any()


def test_recorded_history_is_the_load_on_the_gear_in_axle_and_body_axes(observer_model):
    """_Recorder.history: the axle loads are the joint wrenches negated (the wheels' load on the gear), the frames the
    rotation of each axle against the base, from Pinocchio's data."""
    m = observer_model
    q, v = m.initial_state(Rotation.from_euler("xyz", [0.05, -0.1, 0.3]).as_quat(), np.zeros(3), np.zeros(3))
    q[7:] += RNG.uniform(-0.05, 0.05, m.model.nq - 7)  # flexed axles: axle frames rotate against the body
    pin.rnea(m.model, m.data, q, v, RNG.normal(0.0, 1.0, m.model.nv))
    recorder = _Recorder(1)
    recorder.wrench[0] = wrenches = spatial_array(m.data.f, m.model.njoints)[m.axle_joints]
    recorder.frames[0] = se3_array(m.data.oMi, m.model.njoints)[m.frame_joints]
    recorder.time[0], recorder.count = 0.0, 1
    history = recorder.history()
    base = m.data.oMi[m.base_joint].rotation
    assert np.abs(wrenches).max() > 1e3
    for k, joint in enumerate(m.axle_joints.tolist()):
        np.testing.assert_allclose(history.axle_load[k, 0], -m.data.f[joint].vector)
        np.testing.assert_allclose(history.body_from_axle[k, 0], base.T @ m.data.oMi[joint].rotation, atol=1e-14)


def test_free_phase_is_the_base_models_velocity_verlet(observer_model):
    """The free phase steps as ``models.gear.dynamics.integrate`` (velocity Verlet, linearly implicit strut damping):
    from the same touching state under the same body force, the same state after 40 steps (semi-implicit Euler,
    observer-1.4's, is first order and differs by ~1e-3 m/s in the strut velocities)."""
    m = observer_model
    h, steps = m.options.time_step, 40
    q0, v0 = m.initial_state(quaternion_from_euler(*np.array([[0.01], [0.1], [0.0]]))[0], np.zeros(3), np.zeros(3))
    v0[:3] = rotation_from_quaternion(q0[3:7]).T @ np.array([65.0, 0.3, -2.0])
    force = np.array([0.0, 0.0, 0.9 * m.mass * 9.81])

    def base_forces(tau: np.ndarray, q_: np.ndarray, v_: np.ndarray, t_: float) -> None:
        tau[:6] = np.concatenate([force, np.zeros(3)])

    def reference(duration: float, on_step: Callable[..., None]) -> tuple[np.ndarray, np.ndarray]:
        m.gear_forces.reset_tyre_relaxation()
        return integrate(GearDynamics(m.gear_forces, base_forces), q0, v0, duration, h, on_step)

    strokes: list[float] = []
    reference((steps + 5) * h, lambda i, t, q_, v_, a_: strokes.append(q_[m.main_strut_q].max()))
    threshold = 0.5 * (strokes[steps - 1] + strokes[steps])
    assert max(strokes[:steps]) < threshold < strokes[steps]  # the event comes at the 40th step

    def run() -> tuple[np.ndarray, np.ndarray, float]:
        q, v, time, _, _ = m.free_phase(q0, v0, force, AlignmentEvent("stroke", threshold))
        return q, v, time

    q, v, time = run()
    assert time == pytest.approx(steps * h)
    assert m.gear_forces.normal_force.max() > 1e4  # a real test: the tyres are loaded and the struts move
    again = run()  # a second run does not start from the first one's tyre relaxation states
    np.testing.assert_array_equal(again[0], q)
    np.testing.assert_array_equal(again[1], v)
    expected_q, expected_v = reference(steps * h, lambda *_: None)
    assert np.abs(expected_v[m.main_strut_q - 1]).max() > 0.1
    np.testing.assert_allclose(q, expected_q, atol=1e-12)
    np.testing.assert_allclose(v, expected_v, atol=1e-9)


def test_gear_mass_matrix_is_reused_only_while_the_gear_shape_holds(observer_model):
    """``crba`` is skipped while no gear coordinate but a wheel angle moved more than the tolerance: the wheels
    are axisymmetric (their angle leaves M exactly), a sub-millimetre stroke leaves it within 1e-3. The compiled
    crba is Pinocchio's."""
    m = observer_model
    q, v = m.initial_state(Rotation.from_euler("xyz", [0.02, -0.1, 0.3]).as_quat(), np.zeros(3), np.zeros(3))
    q[7:] += RNG.uniform(-0.05, 0.05, m.model.nq - 7)
    wheels = np.setdiff1d(np.arange(7, m.model.nq), m.shape_q)
    assert wheels.size == 6  # two per gear
    a = np.zeros(m.model.nv)

    def gear_mass(q_: np.ndarray, reuse: bool) -> np.ndarray:
        m.gear_acceleration(q_, v, a, reuse_mass=reuse)
        return np.triu(m.tree_state.mass).copy()

    def pinocchio_mass(q_: np.ndarray) -> np.ndarray:
        return np.triu(pin.crba(m.model, m.data, q_))

    first = gear_mass(q, False)
    scale = np.abs(first).max()
    np.testing.assert_allclose(first, pinocchio_mass(q), rtol=0, atol=1e-12 * scale)
    spun = q.copy()
    spun[wheels] += 1.0
    np.testing.assert_allclose(pinocchio_mass(spun), first, rtol=0, atol=1e-12 * scale)
    spun[m.main_strut_q] += 0.5 * simulation.MASS_MATRIX_TOLERANCE
    np.testing.assert_array_equal(gear_mass(spun, True), first)  # reused
    np.testing.assert_allclose(first, pinocchio_mass(spun), atol=1e-3 * scale)
    moved = q.copy()
    moved[m.main_strut_q] += 5.0 * simulation.MASS_MATRIX_TOLERANCE
    recomputed = gear_mass(moved, True)
    np.testing.assert_allclose(recomputed, pinocchio_mass(moved), rtol=0, atol=1e-12 * scale)
    assert np.abs(recomputed - first).max() > 0


def test_heading_follows_the_rates_not_the_heading_noise():
    """The world x axis of a run is the fused heading: recorded rates plus the recorded heading below 0.5 Hz, so the
    heading channel's noise (0.05 deg, the suite's) moves it by a few hundredths of that (observer-1.5)."""
    t = np.arange(0.0, 6.0, 1.0 / 50.0)
    pitch = np.full_like(t, 0.1)
    heading = 0.3 + 0.02 * t
    noise = np.random.default_rng(11).normal(0.0, np.deg2rad(0.05), t.size)
    values = {
        names.ROLL: np.zeros_like(t),
        names.PITCH: pitch,
        names.HEADING: heading + noise,
        names.ROLL_RATE: np.zeros_like(t),
        names.PITCH_RATE: np.zeros_like(t),
        names.YAW_RATE: 0.02 * np.cos(pitch),  # heading rate r cos(roll) / cos(pitch)
    }
    motion = RecordedMotion(channels_of(t, values), np.zeros(3))
    inner = (t > 1.0) & (t < 5.0)
    error = np.array([motion.heading(x) for x in t[inner]]) - heading[inner]
    assert np.abs(noise[inner]).max() > np.deg2rad(0.1)
    assert np.abs(error).max() < np.deg2rad(0.02)
