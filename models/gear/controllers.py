"""Airframe forces at the CG: lift (schedule and angle-of-attack change) and the approach controllers.

Before first main-gear contact the controllers hold the approach: Euler angles (PD moments
about the body axes on the rotation error), groundspeed, lateral and sink speed (forces that
also balance weight minus lift). From first contact:

- vertical: no controller force; the airframe moves vertically under weight, lift and the gear
  forces only (the sink-speed hold is a flight-path controller, it has no authority on the
  ground);
- lift: the scheduled lift (lift dump) times ``1 + lift_curve_slope_ratio * (alpha - alpha_0)``,
  the angle of attack ``alpha = theta - gamma`` changing with pitch ``theta`` (de-rotation) and
  flight-path angle ``gamma`` (arrested sink: ``gamma`` rises from the approach value towards 0);
- attitude and lateral controllers fade linearly to zero over ``release_duration``, so roll-on
  and side load come from the gear; groundspeed hold (thrust = drag) stays; fractions of the
  pitch-rate damping (pilot-controlled de-rotation) and of the roll-rate damping (wing roll
  damping and aileron) stay.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from models.compiled import kernel
from models.flight_data.parameters import G0
from models.gear.definition import ControllerParameters

#: float64 arrays the compiled kernels take (numba reads no annotations; these are for mypy)
Floats = npt.NDArray[np.float64]


@kernel()
def lift_ratio(
    ratio_initial: float, ratio_final: float, delay: float, duration: float, time: float, contact_time: float
) -> float:
    """Scheduled lift / weight at ``time`` s; ``contact_time`` NaN before first contact."""
    if math.isnan(contact_time):
        return ratio_initial
    ramp = min(max((time - contact_time - delay) / max(duration, 1e-9), 0.0), 1.0)
    return ratio_initial + (ratio_final - ratio_initial) * ramp


@dataclass(frozen=True)
class LiftSchedule:
    """Lift / weight from ``ratio_initial`` to ``ratio_final``, ramp starting ``delay`` s after contact."""

    weight: float  # N
    ratio_initial: float
    ratio_final: float
    delay: float  # s
    duration: float  # s

    def lift(self, time: float, contact_time: float | None) -> float:
        """Scheduled lift force at ``time`` s (world z, approach angle of attack), N.

        ``contact_time`` is None before first contact."""
        contact = math.nan if contact_time is None else contact_time
        return lift_ratio(self.ratio_initial, self.ratio_final, self.delay, self.duration, time, contact) * self.weight


@kernel()
def pitch_and_flight_path(rotation: Floats, velocity_world: Floats) -> tuple[float, float]:
    """Pitch angle of the body x axis and flight-path angle of ``velocity_world`` (W, m/s), rad."""
    pitch = math.asin(min(max(rotation[2, 0], -1.0), 1.0))
    gamma = math.atan2(velocity_world[2], math.hypot(velocity_world[0], velocity_world[1]))
    return pitch, gamma


@kernel()
def log3(rotation: Floats) -> Floats:
    """Rotation vector (3,) of a rotation matrix (angle < pi), rad; as ``pinocchio.log3``."""
    cos_angle = min(max(0.5 * (rotation[0, 0] + rotation[1, 1] + rotation[2, 2] - 1.0), -1.0), 1.0)
    angle = math.acos(cos_angle)
    skew = np.array([rotation[2, 1] - rotation[1, 2], rotation[0, 2] - rotation[2, 0], rotation[1, 0] - rotation[0, 1]])
    if angle < 1e-4:
        return 0.5 * (1.0 + angle * angle / 6.0) * skew
    return angle / (2.0 * math.sin(angle)) * skew


#: layout of the packed controller parameters (``AirframeController.packed``)
_PACKED = (
    "mass",
    "weight",
    "ratio_initial",
    "ratio_final",
    "delay",
    "duration",
    "release_duration",
    "lift_curve_slope_ratio",
    "approach_angle_of_attack",
)


@kernel()
def base_wrench_kernel(
    scalars: Floats, stiffness: Floats, damping: Floats, ground_fraction: Floats, gains: Floats,
    target_rotation: Floats, target_velocity: Floats, rotation: Floats, v_base: Floats, time: float,
    contact_time: float, wrench: Floats,
) -> None:  # fmt: skip
    """Compiled :meth:`AirframeController.base_wrench` (``scalars`` laid out as ``_PACKED``)."""
    mass, weight = scalars[0], scalars[1]
    on_ground = not math.isnan(contact_time)
    a = max(0.0, 1.0 - (time - contact_time) / scalars[6]) if on_ground else 1.0
    velocity_world = rotation @ v_base[:3]
    speed_force = mass * gains * (target_velocity - velocity_world)
    if not on_ground:
        vertical = mass * G0 + speed_force[2]  # sink-speed hold balances weight
    else:
        pitch, gamma = pitch_and_flight_path(rotation, velocity_world)
        change = pitch - gamma - scalars[8]
        scheduled = lift_ratio(scalars[2], scalars[3], scalars[4], scalars[5], time, contact_time) * weight
        vertical = max(0.0, scheduled * (1.0 + scalars[7] * change))
    force_world = np.array([speed_force[0], a * speed_force[1], vertical])
    attitude_error = log3(rotation.T @ target_rotation)
    wrench[:3] = rotation.T @ force_world
    for k in range(3):
        rate_damping = damping[k] * v_base[3 + k]
        wrench[3 + k] = a * stiffness[k] * attitude_error[k] - (a + (1.0 - a) * ground_fraction[k]) * rate_damping


class AirframeController:
    """Wrench on the airframe at the CG in body axes, ``[F (3), M (3)]``, N and N m."""

    def __init__(
        self,
        params: ControllerParameters,
        mass: float,
        inertia: np.ndarray,
        target_rotation: np.ndarray,
        target_velocity: np.ndarray,
        lift: LiftSchedule,
    ):
        self.params = params
        self.mass = mass
        wn, zeta = params.attitude_frequency, params.attitude_damping_ratio
        self.attitude_stiffness = np.asarray(inertia, dtype=float) * wn**2
        self.attitude_damping = np.asarray(inertia, dtype=float) * 2.0 * zeta * wn
        #: fraction of the rate damping kept on the ground (roll, pitch, yaw)
        self.ground_damping_fraction = np.array([params.roll_damping_fraction, params.derotation_damping_fraction, 0.0])
        self.target_rotation = np.ascontiguousarray(target_rotation, dtype=float)
        self.target_velocity = np.asarray(target_velocity, dtype=float)  # W, m/s
        self.approach_angle_of_attack = float(np.subtract(*pitch_and_flight_path(target_rotation, target_velocity)))
        self.speed_gains = np.array(
            [params.longitudinal_speed_gain, params.lateral_speed_gain, params.vertical_speed_gain]
        )
        self.lift = lift
        self.wrench = np.zeros(6)
        values = dict(
            mass=mass,
            weight=lift.weight,
            ratio_initial=lift.ratio_initial,
            ratio_final=lift.ratio_final,
            delay=lift.delay,
            duration=lift.duration,
            release_duration=params.release_duration,
            lift_curve_slope_ratio=params.lift_curve_slope_ratio,
            approach_angle_of_attack=self.approach_angle_of_attack,
        )
        self._scalars = np.array([values[k] for k in _PACKED])

    def base_wrench(
        self, rotation: np.ndarray, v_base: np.ndarray, time: float, contact_time: float | None
    ) -> np.ndarray:
        """Wrench (6,) in body axes from attitude ``rotation`` (R_WB) and base velocity (body, 6); reused buffer.

        Before contact (``contact_time`` None) the controllers hold the approach; from contact the attitude
        and lateral controllers fade to zero over ``release_duration`` (see the module docstring)."""
        base_wrench_kernel(
            self._scalars, self.attitude_stiffness, self.attitude_damping, self.ground_damping_fraction,
            self.speed_gains, self.target_rotation, self.target_velocity, rotation, v_base, float(time),
            math.nan if contact_time is None else float(contact_time), self.wrench,
        )  # fmt: skip
        return self.wrench
