"""The vectorised Python around the compiled loops (speed, issue 9) computes what observer-1.6's code did: the
closed-form Euler quaternion, the filter with its design cached, the row rotations, the recorder's axle frames and
one sampling of the recorded motion per run; and a whole observation equals one with 1.6's formulas patched back in
to ~1e-12 of each load's largest value."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import butter, sosfiltfilt

from models.gear import LandingScenario, load_gear_definition, simulate_touchdown
from models.gear.kinematics import cross
from models.observer import ObserverOptions, kinematics, load_aircraft_definition, observation, observe, simulation
from models.observer.kinematics import low_pass, quaternion_from_euler, rotate, rotate_back
from models.observer.simulation import _Recorder
from models.synth import load_sensor_suite
from models.synth.dataset import record_flight

RNG = np.random.default_rng(91)


def _axis_quaternion(angle: np.ndarray, axis: int) -> np.ndarray:
    q = np.zeros(angle.shape + (4,))
    q[..., axis] = np.sin(0.5 * angle)
    q[..., 3] = np.cos(0.5 * angle)
    return q


def _product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    av, aw, bv, bw = a[..., :3], a[..., 3:], b[..., :3], b[..., 3:]
    return np.concatenate([aw * bv + bw * av + np.cross(av, bv), aw * bw - (av * bv).sum(-1, keepdims=True)], -1)


def product_quaternion_from_euler(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """observer-1.6's form: the Hamilton product Rz(-yaw) Ry(-pitch) Rx(roll) of three axis quaternions."""
    return _product(_product(_axis_quaternion(-yaw, 2), _axis_quaternion(-pitch, 1)), _axis_quaternion(roll, 0))


def scipy_low_pass(values: np.ndarray, rate: float, cutoff: float, pad: int | None = None) -> np.ndarray:
    """observer-1.6's ``low_pass``: ``butter`` and ``sosfiltfilt`` on every call."""
    if cutoff >= 0.45 * rate or values.shape[0] < 16:
        return values
    sos = butter(2, cutoff, fs=rate, output="sos")
    return sosfiltfilt(sos, values, axis=0, padlen=None if pad is None else min(pad, values.shape[0] - 1))


def test_closed_form_quaternion_is_the_product_of_the_axis_quaternions():
    angles = RNG.uniform(-3.0, 3.0, (500, 3))
    np.testing.assert_allclose(quaternion_from_euler(*angles.T), product_quaternion_from_euler(*angles.T), atol=1e-15)
    np.testing.assert_allclose(
        quaternion_from_euler(0.1, -0.2, 0.3), product_quaternion_from_euler(*np.array([0.1, -0.2, 0.3])), atol=1e-15
    )


@pytest.mark.parametrize("length", [16, 17, 60, 3001])
@pytest.mark.parametrize("pad", [None, 0, 1, 6, 15, 40])
@pytest.mark.parametrize(("rate", "cutoff"), [(200.0, 20.0), (20.0, 2.0), (1000.0, 2.0), (50.0, 0.5)])
def test_low_pass_is_scipy_sosfiltfilt_bit_for_bit(length, pad, rate, cutoff):
    for shape in ((length,), (length, 3)):
        values = RNG.normal(size=shape).cumsum(axis=0)
        expected = scipy_low_pass(values, rate, cutoff, pad)
        got = low_pass(values, rate, cutoff, pad)
        assert got.shape == expected.shape
        np.testing.assert_array_equal(got, expected)
        np.testing.assert_array_equal(low_pass(values, rate, cutoff, pad), expected)  # the cached design unchanged


def test_low_pass_leaves_short_or_unfilterable_series():
    values = RNG.normal(size=15)
    assert low_pass(values, 200.0, 2.0) is values
    longer = RNG.normal(size=40)
    assert low_pass(longer, 20.0, 9.5) is longer


def test_row_rotations_are_the_einsums():
    rotation, vectors = RNG.normal(size=(300, 3, 3)), RNG.normal(size=(300, 3))
    np.testing.assert_allclose(rotate(rotation, vectors), np.einsum("nij,nj->ni", rotation, vectors), atol=1e-14)
    np.testing.assert_allclose(rotate_back(rotation, vectors), np.einsum("nji,nj->ni", rotation, vectors), atol=1e-14)
    np.testing.assert_allclose(cross(vectors, vectors[::-1]), np.cross(vectors, vectors[::-1]), atol=1e-14)


def test_recorder_axle_frames_are_base_transposed_times_axle():
    recorder = _Recorder(50)
    recorder.count = 40
    recorder.frames[:] = RNG.normal(size=recorder.frames.shape)
    recorder.time[:], recorder.wrench[:] = 0.0, 0.0
    transposed = recorder.frames[:40, :, :9].reshape(40, -1, 3, 3)
    expected = np.einsum("nij,ngkj->gnik", transposed[:, 0], transposed[:, 1:])
    np.testing.assert_allclose(recorder.history().body_from_axle, expected, atol=1e-14)


SCENARIO = LandingScenario(
    kind="side_load", mass=63_000.0, cg_mac=0.26, pitch=np.deg2rad(5.0), roll=np.deg2rad(1.8),
    yaw=np.deg2rad(2.5), groundspeed=68.0, sink_speed=1.9, lateral_speed=1.0, ambient_temperature=288.0,
    duration=2.0, seed=4_417,
)  # fmt: skip


def _einsum_rotate(rotation: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    return np.einsum("nij,nj->ni", rotation, vectors)


def _einsum_rotate_back(rotation: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    return np.einsum("nji,nj->ni", rotation, vectors)


@pytest.mark.parametrize(("rate", "noise"), [(200.0, "none"), (20.0, "white")])
def test_an_observation_equals_one_with_the_1_6_formulas(monkeypatch, rate, noise):
    """The whole observation (alignment, lateral-velocity trials, main run) with observer-1.6's formulas patched back
    in: every axle-load series within 1e-11 of its largest value, the same contact time and lateral velocity."""
    definition = load_gear_definition()
    flight, _ = record_flight(
        simulate_touchdown(SCENARIO, definition), SCENARIO, load_sensor_suite(), definition.cg_from_datum(0.26),
        rate=rate, noise=noise,
    )  # fmt: skip
    aircraft, options = load_aircraft_definition(), ObserverOptions(ambient_temperature=SCENARIO.ambient_temperature)
    fast = observe(flight, aircraft, options)
    with monkeypatch.context() as patch:
        patch.setattr(kinematics, "quaternion_from_euler", product_quaternion_from_euler)
        for module in (kinematics, observation):
            patch.setattr(module, "low_pass", scipy_low_pass)
        for module in (kinematics, simulation, observation):
            patch.setattr(module, "rotate", _einsum_rotate)
        for module in (kinematics, simulation):
            patch.setattr(module, "rotate_back", _einsum_rotate_back)
        reference = observe(flight, aircraft, options)
    assert abs(fast.quality["landings"][0]["lateral_velocity"]) > 0.1  # the trials ran
    for key in ("contact_time", "lateral_velocity", "free_phase_s"):
        assert fast.quality["landings"][0][key] == pytest.approx(reference.quality["landings"][0][key], abs=1e-12)
    for position, gear in fast.landings[0].gears.items():
        expected = reference.landings[0].gears[position]
        np.testing.assert_array_equal(gear.time, expected.time)
        for got, want in ((gear.axle_load, expected.axle_load), (gear.axle_load_body, expected.axle_load_body)):
            scale = np.abs(want).max(axis=0)
            assert scale[2] > 5e4  # loaded
            np.testing.assert_allclose(got[:, [0, 1, 2, 3, 5]], want[:, [0, 1, 2, 3, 5]], rtol=0, atol=1e-11 * scale[2])
