"""Fiala tyre model (Blundell & Harty 2004; method.md sec. 2), vectorised over wheels.

Inputs per wheel: vertical deflection ``deflection`` m (> 0 in contact) and its rate m/s, slip
ratio ``kappa = (omega R_e - V_x) / |V_x|`` (< 0 while the wheel is being spun up) and slip angle
``alpha = atan(V_y / |V_x|)`` rad, both in the contact frame (x forward along the wheel
heading, y left, z along the ground normal). Outputs in the same frame, on the tyre.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from models.gear.definition import TyreParameters


@dataclass(frozen=True)
class TyreArrays:
    """Fiala parameters of several tyres as arrays (n,), field names as ``TyreParameters``."""

    unloaded_radius: np.ndarray
    width: np.ndarray
    vertical_stiffness: np.ndarray
    vertical_damping: np.ndarray
    longitudinal_slip_stiffness: np.ndarray
    cornering_stiffness: np.ndarray
    rolling_resistance: np.ndarray
    friction_static: np.ndarray
    friction_sliding: np.ndarray
    longitudinal_relaxation_length: np.ndarray
    lateral_relaxation_length: np.ndarray
    camber_stiffness: np.ndarray
    cornering_stiffness_per_load: np.ndarray

    @classmethod
    def stack(cls, tyres: list[TyreParameters]) -> TyreArrays:
        """One array entry per tyre, in order."""
        return cls(**{name: np.array([getattr(t, name) for t in tyres]) for name in cls.__dataclass_fields__})


def vertical_force(
    t: TyreArrays, deflection: npt.NDArray[np.float64], deflection_rate: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """Normal force ``max(0, k d + c d')`` where in contact, N (>= 0, no adhesion)."""
    force = t.vertical_stiffness * deflection + t.vertical_damping * deflection_rate
    return np.where(deflection > 0.0, np.maximum(force, 0.0), 0.0)


def friction_limit(
    t: TyreArrays, normal_force: npt.NDArray[np.float64], kappa: npt.NDArray[np.float64], alpha: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """Friction limit ``U Fz``, N: ``U`` from ``friction_static`` down to ``friction_sliding`` with the
    combined slip ``min(1, sqrt(kappa^2 + tan^2 alpha))``."""
    tan_alpha = np.tan(alpha)
    combined_slip = np.minimum(1.0, np.sqrt(kappa * kappa + tan_alpha * tan_alpha))
    return (t.friction_static - (t.friction_static - t.friction_sliding) * combined_slip) * normal_force


def fiala_forces(
    t: TyreArrays, normal_force: npt.NDArray[np.float64], kappa: npt.NDArray[np.float64], alpha: npt.NDArray[np.float64]
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Longitudinal force Fx, lateral force Fy, aligning moment Mz (Fiala), N and N m.

    ``U`` falls from ``friction_static`` to ``friction_sliding`` with the combined slip
    ``sqrt(kappa^2 + tan^2 alpha)``; each direction saturates at ``U Fz``. Aligning moment
    ``Mz = 2 U Fz (w/2) (1 - H) H^3 sgn(alpha)`` in the adhesive region, 0 in full sliding.
    Combined slip: where the resultant of the pure-slip forces exceeds ``U Fz`` all three are
    scaled onto the friction circle ``|F_h| = U Fz`` (friction ellipse with equal friction in
    both directions; Blundell & Harty 2004, sec. 5.6).
    """
    tan_alpha = np.tan(alpha)
    abs_kappa, abs_tan_alpha = np.abs(kappa), np.abs(tan_alpha)
    limit = friction_limit(t, normal_force, kappa, alpha)
    cs, ca = t.longitudinal_slip_stiffness, t.cornering_stiffness + t.cornering_stiffness_per_load * normal_force

    fx_sliding = limit - limit * limit / (4.0 * np.maximum(abs_kappa, 1e-12) * cs)
    fx = np.where(2.0 * cs * abs_kappa < limit, cs * abs_kappa, fx_sliding) * np.sign(kappa)

    # adhesive region |alpha| <= atan(3 U Fz / C_alpha)  <=>  H >= 0
    h = np.maximum(1.0 - ca * abs_tan_alpha / (3.0 * np.maximum(limit, 1e-9)), 0.0)
    h3 = h * h * h
    sign_alpha = np.sign(alpha)
    fy = -limit * (1.0 - h3) * sign_alpha
    mz = limit * t.width * (1.0 - h) * h3 * sign_alpha
    horizontal = np.hypot(fx, fy)
    scale = np.where(horizontal > limit, limit / np.maximum(horizontal, 1e-300), 1.0)
    return fx * scale, fy * scale, mz * scale


def rolling_resistance_moment(
    t: TyreArrays,
    normal_force: npt.NDArray[np.float64],
    loaded_radius: npt.NDArray[np.float64],
    spin_rate: npt.NDArray[np.float64],
    spin_scale: float = 1.0,
) -> npt.NDArray[np.float64]:
    """Moment about the wheel axis opposing rotation, ``-f_rr Fz R tanh(omega / omega_eps)``, N m."""
    return -t.rolling_resistance * normal_force * loaded_radius * np.tanh(spin_rate / spin_scale)
