"""Airframe motion from the record: attitude, body rates, angular and CG accelerations (vectorised).

Frames as ``models.gear``: world W (x along the ground track at contact, y left, z up), body B
(x forward, y left, z up, origin at the CG). Recorded accelerations are the specific force at the
IMU in aerospace axes (normal positive up, lateral positive right), rates are aerospace p, q, r;
both convert with ``models.synth.kinematics.FLU_TO_FRD``. The CG acceleration follows from the IMU's
by removing ``alpha x r + omega x (omega x r)`` (``r`` IMU offset from the CG).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from scipy.signal import butter, savgol_filter, sosfilt, sosfilt_zi

from models.flight_data import parameters as names
from models.gear.kinematics import cross, rotation_from_quaternion
from models.observer.channels import BODY_RATES, FlightChannels, Series
from models.observer.result import ObserverError
from models.synth.kinematics import FLU_TO_FRD, GRAVITY_WORLD, point_acceleration


def quaternion_from_euler(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Quaternions (n, 4) (x, y, z, w) of ``R_WB = Rz(-yaw) Ry(-pitch) Rx(roll)`` (aerospace angles, rad): the
    Hamilton product of the three axis quaternions written out (was three products of (n, 4) arrays, ~0.6 ms a
    call on 3000 instants; same values to rounding)."""
    roll, pitch, yaw = (np.asarray(a, dtype=float) for a in (roll, pitch, yaw))
    sx, cx = np.sin(0.5 * roll), np.cos(0.5 * roll)
    sy, cy = np.sin(-0.5 * pitch), np.cos(0.5 * pitch)
    sz, cz = np.sin(-0.5 * yaw), np.cos(0.5 * yaw)
    q = np.empty(roll.shape + (4,))
    q[..., 0] = cz * cy * sx - cx * sz * sy
    q[..., 1] = cx * cz * sy + cy * sz * sx
    q[..., 2] = cx * cy * sz - cz * sy * sx
    q[..., 3] = cz * cy * cx + sz * sy * sx
    return q


def rotate(rotation: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """``R v`` per row: ``rotation`` (n, 3, 3), ``vectors`` (n, 3) -> (n, 3) (as ``einsum("nij,nj->ni")``, at half
    its cost)."""
    return (
        rotation[:, :, 0] * vectors[:, 0:1] + rotation[:, :, 1] * vectors[:, 1:2] + rotation[:, :, 2] * vectors[:, 2:3]
    )


def rotate_back(rotation: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """``R^T v`` per row: ``rotation`` (n, 3, 3), ``vectors`` (n, 3) -> (n, 3) (as ``einsum("nji,nj->ni")``)."""
    return (
        rotation[:, 0, :] * vectors[:, 0:1] + rotation[:, 1, :] * vectors[:, 1:2] + rotation[:, 2, :] * vectors[:, 2:3]
    )


def body_rates_from_euler(
    roll: np.ndarray, pitch: np.ndarray, roll_dot: np.ndarray, pitch_dot: np.ndarray, yaw_dot: np.ndarray
) -> np.ndarray:
    """Aerospace body rates p, q, r (n, 3), rad/s, from Euler angles and their derivatives (ZYX kinematics)."""
    sr, cr, sp, cp = np.sin(roll), np.cos(roll), np.sin(pitch), np.cos(pitch)
    return np.stack(
        [roll_dot - yaw_dot * sp, pitch_dot * cr + yaw_dot * sr * cp, -pitch_dot * sr + yaw_dot * cr * cp], -1
    )


def euler_rates_from_body(roll: np.ndarray, pitch: np.ndarray, rates: np.ndarray) -> np.ndarray:
    """Euler angle rates (n, 3) (roll, pitch, heading), rad/s, from aerospace body rates (n, 3); inverse of
    :func:`body_rates_from_euler`."""
    p, q, r = rates.T
    sr, cr = np.sin(roll), np.cos(roll)
    turn = q * sr + r * cr
    return np.stack([p + turn * np.tan(pitch), q * cr - r * sr, turn / np.cos(pitch)], -1)


def cumulative_trapezoid(values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Running trapezoidal integral of ``values`` (n, ...) over ``t`` (n,), starting at 0."""
    steps = 0.5 * (values[1:] + values[:-1]) * np.diff(t).reshape((-1,) + (1,) * (values.ndim - 1))
    return np.concatenate([np.zeros_like(values[:1]), np.cumsum(steps, axis=0)])


#: scipy's default padding of ``sosfiltfilt`` for one 2nd-order section: 3 x (2 x 1 + 1) taps
DEFAULT_PAD = 9


def low_pass(values: np.ndarray, rate: float, cutoff: float, pad: int | None = None) -> np.ndarray:
    """Zero-phase 2nd-order Butterworth low-pass of ``values`` (n, ...) sampled at ``rate`` Hz along axis 0
    (``pad`` samples of odd extension at the ends, at most n - 1; None: scipy's default); unchanged when
    ``cutoff`` is at or above 0.45 ``rate`` or the series is too short to filter.

    ``scipy.signal.sosfiltfilt(sos, values, axis=0, padlen=pad)`` written out with the filter and its initial
    state designed once per cutoff and rate (``butter`` and ``sosfilt_zi`` cost ~2 ms a call, ~7 calls an
    observation; same arithmetic, same values: tested)."""
    if cutoff >= 0.45 * rate or values.shape[0] < 16:
        return values
    sos, zi = _butter_sos(float(cutoff), float(rate))
    x = np.asarray(values, dtype=float)
    edge = DEFAULT_PAD if pad is None else min(pad, x.shape[0] - 1)
    if edge > 0:  # odd extension, as scipy.signal's odd_ext
        x = np.concatenate([2 * x[:1] - x[edge:0:-1], x, 2 * x[-1:] - x[-2 : -(edge + 2) : -1]])
    state = zi.reshape((1, 2) + (1,) * (x.ndim - 1))
    y, _ = sosfilt(sos, x, axis=0, zi=state * x[:1])
    y, _ = sosfilt(sos, y[::-1], axis=0, zi=state * y[-1:])
    y = y[::-1]
    return y[edge:-edge] if edge > 0 else y


@lru_cache(maxsize=64)
def _butter_sos(cutoff: float, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """2nd-order Butterworth low-pass section (1, 6) and its steady-state initial condition (1, 2), designed once
    per cutoff and rate (not to be written to: shared)."""
    sos = butter(2, cutoff, fs=rate, output="sos")
    return sos, sosfilt_zi(sos)


#: body-rate derivative (angular acceleration) low-passed at this frequency, Hz: rate noise differentiated at
#: 200 Hz shook the gears (white noise, 8 scenarios: Fy impact P95 17 % -> 11 %, Mz 15 % -> 7 %, Fz 3.1 % -> 0.8 %;
#: ideal records unchanged; 10 Hz cut into the spin-up pitch response, Fy P95 8 % -> 14 %)
RATE_DERIVATIVE_CUTOFF = 20.0


def _derivative(series: Series) -> Series:
    """Time derivative of ``series`` after :func:`low_pass` at :data:`RATE_DERIVATIVE_CUTOFF` (padded by three
    filter time constants of odd extension, so the ends keep their trend)."""
    pad = 3 * int(np.ceil(series.frequency / RATE_DERIVATIVE_CUTOFF))
    smooth = low_pass(series.values, series.frequency, RATE_DERIVATIVE_CUTOFF, pad)
    return Series(series.name, series.time, np.gradient(smooth, series.time), series.frequency)


#: complementary filter crossover between integrated body rates and recorded attitude, Hz
ATTITUDE_CROSSOVER = 0.5
#: Savitzky-Golay (cubic) window smoothing the recorded attitude (and giving its derivative when no body
#: rates are recorded), s; passes the de-rotation and roll-on (< 2 Hz), keeps polynomial trends at the ends
ATTITUDE_WINDOW = 0.25


#: degree of the polynomial in time fitted to the integrated velocity's deviation from groundspeed and
#: vertical speed (0: constant offset; 1: offset and accelerometer bias)
VELOCITY_FIT_DEGREE = 1


class MotionSamples(NamedTuple):
    """Recorded motion at instants (n,): attitude quaternions W<-B (n, 4), rotations (n, 3, 3), body rates
    ``omega`` (n, 3) rad/s, angular accelerations ``alpha`` (n, 3) rad/s^2, classical CG accelerations (n, 3)
    m/s^2, body axes (:meth:`RecordedMotion.samples`)."""

    quaternion: np.ndarray
    rotation: np.ndarray
    omega: np.ndarray
    alpha: np.ndarray
    cg_acceleration: np.ndarray


@dataclass(frozen=True)
class CgVelocity:
    """CG velocity in W (n, 3), m/s, at ``time`` (n,) s on the record: drift-corrected integral of the
    recorded accelerations (:meth:`RecordedMotion.fused_cg_velocity`)."""

    time: np.ndarray
    velocity: np.ndarray

    def at(self, t: np.ndarray | float) -> np.ndarray:
        """Velocity at record instants ``t`` (linear interpolation), (n, 3) or (3,)."""
        return np.stack([np.interp(t, self.time, self.velocity[:, k]) for k in range(3)], -1)


class RecordedMotion:
    """Recorded airframe motion as functions of record time; ``imu_offset`` (3,) m from the CG, body axes."""

    def __init__(self, channels: FlightChannels, imu_offset: np.ndarray):
        self.channels = channels
        self.imu_offset = np.asarray(imu_offset, dtype=float)
        self.rates_derived = not all(name in channels for name in BODY_RATES)
        self.attitude_series, self.rates = self._fuse_attitude()
        self.rate_derivatives = [_derivative(s) for s in self.rates]

    def _fuse_attitude(self) -> tuple[list[Series], list[Series]]:
        """Roll, pitch, heading and p, q, r series on the fastest attitude/rate channel's grid.

        With body rates recorded: complementary filter, the Euler angles integrated from the rates
        above :data:`ATTITUDE_CROSSOVER` and the recorded angles below it (rate noise integrates to
        little, angle noise would shake the gears by millimetres). Without: the recorded angles
        smoothed over :data:`ATTITUDE_WINDOW` and the rates from their smoothed derivative.
        """
        names_ = (names.ROLL, names.PITCH, names.HEADING) + (() if self.rates_derived else BODY_RATES)
        used = [self.channels[n] for n in names_]
        rate = max(s.frequency for s in used)
        t = np.arange(max(s.time[0] for s in used), min(s.end for s in used), 1.0 / rate)
        recorded = np.stack([self.channels[n].at(t) for n in names_[:3]], -1)
        window = max(5, 2 * int(round(0.5 * ATTITUDE_WINDOW * rate)) + 1)
        if recorded.shape[0] < window:
            raise ObserverError(f"attitude channels cover fewer than {window} samples")
        smooth = savgol_filter(recorded, window, 3, axis=0, mode="interp")
        if self.rates_derived:
            derivative = savgol_filter(recorded, window, 3, deriv=1, delta=1.0 / rate, axis=0, mode="interp")
            body = body_rates_from_euler(smooth[:, 0], smooth[:, 1], *derivative.T)
            angles = smooth
        else:
            body = np.stack([self.channels[n].at(t) for n in BODY_RATES], -1)
            integrated = cumulative_trapezoid(euler_rates_from_body(smooth[:, 0], smooth[:, 1], body), t)
            angles = integrated + low_pass(recorded - integrated, rate, ATTITUDE_CROSSOVER)
        attitude = [Series(n, t, angles[:, k], rate) for k, n in enumerate(names_[:3])]
        return attitude, [Series(n, t, body[:, k], rate) for k, n in enumerate(BODY_RATES)]

    def heading(self, t: float) -> float:
        """Heading at record time ``t``, rad, from the fused attitude: the world x axis of a run (the recorded
        channel's noise, 0.05 deg, turned the world frame between runs and so the estimated crab)."""
        return float(self.attitude_series[2].at(t))

    def attitude(self, t: np.ndarray, heading_reference: float) -> np.ndarray:
        """Quaternions W<-B (n, 4) at record instants ``t``; world x along ``heading_reference`` rad."""
        roll, pitch, heading = (s.at(t) for s in self.attitude_series)
        return quaternion_from_euler(roll, pitch, heading - heading_reference)

    def angular_velocity(self, t: np.ndarray) -> np.ndarray:
        """Body angular velocity (n, 3), rad/s, body axes (x fwd, y left, z up)."""
        return np.stack([s.at(t) for s in self.rates], -1) * FLU_TO_FRD

    def angular_acceleration(self, t: np.ndarray) -> np.ndarray:
        """Body angular acceleration (n, 3), rad/s^2, body axes."""
        return np.stack([s.at(t) for s in self.rate_derivatives], -1) * FLU_TO_FRD

    def specific_force(self, t: np.ndarray) -> np.ndarray:
        """Specific force at the IMU (n, 3), m/s^2, body axes."""
        c = self.channels
        frd = [c[names.ACCELERATION_LONGITUDINAL].at(t), c[names.ACCELERATION_LATERAL].at(t)]
        return np.stack([*frd, -c[names.ACCELERATION_NORMAL].at(t)], -1) * FLU_TO_FRD

    def cg_acceleration(self, t: np.ndarray, quaternion: np.ndarray) -> np.ndarray:
        """Classical CG acceleration (n, 3), m/s^2, body axes, at ``t`` with attitudes ``quaternion``."""
        rotation = rotation_from_quaternion(quaternion)
        return self._cg_acceleration(t, rotation, self.angular_velocity(t), self.angular_acceleration(t))

    def _cg_acceleration(self, t: np.ndarray, rotation: np.ndarray, omega: np.ndarray, alpha: np.ndarray) -> np.ndarray:
        imu = self.specific_force(t) + GRAVITY_WORLD @ rotation
        return imu - (point_acceleration(np.zeros_like(imu), omega, alpha, self.imu_offset))

    def samples(self, t: np.ndarray, heading_reference: float) -> MotionSamples:
        """Attitude, rotation, body rates, angular and CG accelerations at record instants ``t`` (each computed once:
        :meth:`attitude`, :meth:`angular_velocity`, :meth:`angular_acceleration`, :meth:`cg_acceleration`)."""
        quaternion = self.attitude(t, heading_reference)
        rotation = rotation_from_quaternion(quaternion)
        omega, alpha = self.angular_velocity(t), self.angular_acceleration(t)
        return MotionSamples(quaternion, rotation, omega, alpha, self._cg_acceleration(t, rotation, omega, alpha))

    def velocity_correction(
        self, t: np.ndarray, rotation: np.ndarray, omega: np.ndarray, velocity: np.ndarray
    ) -> np.ndarray:
        """World-velocity correction (n, 3) m/s, a polynomial in time of degree :data:`VELOCITY_FIT_DEGREE`
        (constant offset and accelerometer bias), that best fits the integrated CG ``velocity`` (n, 3) to the
        recorded groundspeed (along x) and vertical speed at the IMU over ``t`` (least squares)."""
        c = self.channels
        imu = velocity + rotate(rotation, cross(omega, self.imu_offset))
        correction = np.zeros_like(velocity)
        span = t - t[0]
        for axis, residual in (
            (0, c[names.GROUNDSPEED].at(t) - np.hypot(imu[:, 0], imu[:, 1])),
            (2, c[names.VERTICAL_SPEED].at(t) - imu[:, 2]),
        ):
            degree = min(VELOCITY_FIT_DEGREE, t.size - 1)
            correction[:, axis] = np.polyval(np.polyfit(span, residual, degree), span)
        return correction

    def fused_cg_velocity(
        self, start: float, end: float, contact: float, heading_reference: float, rate: float = 1000.0
    ) -> CgVelocity:
        """CG velocity over [start, end] s: the recorded CG acceleration integrated (trapezoid, ``rate`` Hz)
        and corrected by :meth:`velocity_correction` against groundspeed and vertical speed over the whole
        span (the approach before ``contact`` lengthens the baseline of the bias estimate); the lateral
        component is relative to its value at ``contact`` (crab is estimated separately)."""
        t = np.arange(start, end + 0.5 / rate, 1.0 / rate)
        motion = self.samples(t, heading_reference)
        velocity = cumulative_trapezoid(rotate(motion.rotation, motion.cg_acceleration), t)
        velocity[:, 1] -= np.interp(contact, t, velocity[:, 1])
        velocity += self.velocity_correction(t, motion.rotation, motion.omega, velocity)
        return CgVelocity(t, velocity)

    def cg_velocity_world(self, t: float, quaternion: np.ndarray) -> np.ndarray:
        """CG velocity (3,) in W at record time ``t``: IMU groundspeed (x) and vertical speed less ``omega x r``."""
        c = self.channels
        imu = np.array([c[names.GROUNDSPEED].at(t), 0.0, c[names.VERTICAL_SPEED].at(t)])
        omega = self.angular_velocity(np.array([t]))[0]
        return imu - rotation_from_quaternion(quaternion) @ cross(omega, self.imu_offset)


#: radio-altitude height anchor: recorded heights used up to this long before the estimated contact, s (the
#: altimeter must not see the strut closing)
RADIO_ALTITUDE_MARGIN = 0.1


def radio_altitude_contact(
    motion: RecordedMotion,
    velocity: CgVelocity,
    altitude: Series,
    heading_reference: float,
    antenna: np.ndarray,
    wheel_centres: np.ndarray,
    radius: float,
    zero_height: float,
    guess: float,
) -> float | None:
    """First contact time, s, from the height anchored by the radio altimeter (beyond the paper).

    The CG height is the integral of the fused vertical ``velocity`` plus the constant that best fits the
    recorded ``altitude`` (antenna height above the runway less ``zero_height``, m) over the approach up to
    :data:`RADIO_ALTITUDE_MARGIN` before ``guess``; contact is when the lowest main tyre (``wheel_centres`` (k, 3)
    with the struts extended, m from the CG, body axes; unloaded ``radius`` m) reaches the runway at the
    recorded attitude. ``antenna`` (3,) m from the CG. None when the altimeter has fewer than 2 samples there.
    """
    t = velocity.time
    window = (altitude.time >= t[0]) & (altitude.time <= guess - RADIO_ALTITUDE_MARGIN)
    if window.sum() < 2:
        return None
    height = cumulative_trapezoid(velocity.velocity[:, 2], t)
    samples = altitude.time[window]
    rotation = rotation_from_quaternion(motion.attitude(samples, heading_reference))
    antenna_cg = (rotation @ antenna)[:, 2]
    offset = float(np.mean(altitude.values[window] + zero_height - antenna_cg - np.interp(samples, t, height)))
    rotation = rotation_from_quaternion(motion.attitude(t, heading_reference))
    clearance = height + offset + np.einsum("nj,kj->nk", rotation[:, 2, :], wheel_centres).min(axis=1) - radius
    touching = np.flatnonzero((clearance <= 0.0) & (t >= samples[-1]))
    if touching.size == 0 or touching[0] == 0:
        return None
    k = touching[0]
    return float(t[k - 1] + clearance[k - 1] / (clearance[k - 1] - clearance[k]) * (t[k] - t[k - 1]))
