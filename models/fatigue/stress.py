"""Loads to hot-spot stress (paper eq. 2) and stress on candidate planes (eq. 3).

Loads: the six axle-midpoint components ``LOAD_COMPONENTS`` (N, N·m), shape (n, 6).
Unit-load stress: per hot spot e and load component k, the plane stress tensor
``STRESS_COMPONENTS`` (σxx, σyy, τxy) that a unit load k produces, Pa per N (forces) or
Pa per N·m (moments), shape (n_hot_spots, 6, 3).

Two ways from loads to stress:

- full linear superposition (default): ``σ(t) = Σ_k L_k(t) · σ_k,e`` (:func:`superpose`);
- the paper's load cases: the history is cut into load events, each mapped to a load case c
  whose unit stress is scaled by the case's predominant load alone,
  ``σ(t) = L_pred(c)(t) · σ_e,c`` (:func:`load_case_stress`). Events and cases are data.

Plane stress (eq. 3): ``σ_φ = (σxx+σyy)/2 + (σxx-σyy)/2·cos2φ + τxy·sin2φ``, the normal stress
on the plane whose normal is at angle φ from the hot spot's x axis, φ in [0°, 180°).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from models.compiled import kernel

LOAD_COMPONENTS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
STRESS_COMPONENTS = ("sigma_xx", "sigma_yy", "tau_xy")
DEFAULT_PLANE_STEP_DEG = 5.0


def plane_angles(step_deg: float = DEFAULT_PLANE_STEP_DEG) -> np.ndarray:
    """Plane angles φ over [0°, 180°) at ``step_deg``, rad."""
    if not 0 < step_deg <= 180:
        raise ValueError("plane step must be in (0, 180] degrees")
    return np.deg2rad(np.arange(0.0, 180.0, step_deg))


def plane_projection(angles: np.ndarray) -> np.ndarray:
    """(3, n_planes) map from (σxx, σyy, τxy) to σ_φ (eq. 3): ``σ_φ = tensor @ projection``."""
    two_phi = 2.0 * np.asarray(angles, dtype=np.float64)
    return np.stack((0.5 * (1.0 + np.cos(two_phi)), 0.5 * (1.0 - np.cos(two_phi)), np.sin(two_phi)))


def plane_stress(stress_tensor: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """σ_φ (eq. 3) from stress tensors (..., 3) = (σxx, σyy, τxy), Pa -> (..., n_planes), Pa."""
    return np.asarray(stress_tensor, dtype=np.float64) @ plane_projection(angles)


def superpose(axle_load: np.ndarray, unit_stress: np.ndarray) -> np.ndarray:
    """Stress tensors (n, n_hot_spots, 3), Pa, by superposing all six unit loads (eq. 2).

    ``axle_load`` (n, 6) N and N·m; ``unit_stress`` (n_hot_spots, 6, 3) Pa per unit load.
    """
    return np.einsum("tk,ekj->tej", np.asarray(axle_load, dtype=np.float64), unit_stress)


def plane_unit_stress(unit_stress: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """σ_φ per unit load, (n_hot_spots, n_planes, 6), Pa per N or per N·m.

    Stress is linear in the loads, so ``σ_φ(t) = plane_unit_stress @ axle_load[t]``.
    """
    return np.einsum("ekj,jp->epk", unit_stress, plane_projection(angles))


@kernel(nogil=True)
def channel_stress(weights: np.ndarray, loads_t: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``out = weights @ loads_t``: stress (channels, n), Pa, of channels with stress per unit load
    ``weights`` (channels, 6) under the six loads ``loads_t`` (6, n), N and N·m; returns ``out``.

    Compiled, one channel at a time: a BLAS product of this shape spreads over threads, which on a
    loaded machine wait for each other far longer than the product takes.
    """
    fx, fy, fz, mx, my, mz = loads_t[0], loads_t[1], loads_t[2], loads_t[3], loads_t[4], loads_t[5]
    for c in range(weights.shape[0]):
        w = weights[c]
        w0, w1, w2, w3, w4, w5 = w[0], w[1], w[2], w[3], w[4], w[5]
        row = out[c]
        for t in range(loads_t.shape[1]):
            row[t] = w0 * fx[t] + w1 * fy[t] + w2 * fz[t] + w3 * mx[t] + w4 * my[t] + w5 * mz[t]
    return out


@dataclass(frozen=True)
class LoadCase:
    """An FE load case: stress tensors per unit of its predominant load.

    ``predominant_load``: one of :data:`LOAD_COMPONENTS`; ``unit_stress`` (n_hot_spots, 3),
    Pa per N (or per N·m).
    """

    name: str
    predominant_load: str
    unit_stress: np.ndarray

    def __post_init__(self) -> None:
        if self.predominant_load not in LOAD_COMPONENTS:
            raise ValueError(f"predominant load must be one of {LOAD_COMPONENTS}")


@dataclass(frozen=True)
class LoadEvent:
    """Samples ``start`` (inclusive) to ``stop`` (exclusive) mapped to load case ``load_case``."""

    start: int
    stop: int
    load_case: str


def load_case_stress(axle_load: np.ndarray, events: list[LoadEvent], load_cases: Mapping[str, LoadCase]) -> np.ndarray:
    """Stress tensors (n, n_hot_spots, 3), Pa, the paper's way (eq. 2 per load event).

    Each event's samples are ``L_pred(t) · σ_e,c``; samples outside every event carry no
    stress. Events must not overlap.
    """
    loads = np.asarray(axle_load, dtype=np.float64)
    n_hot_spots = next(iter(load_cases.values())).unit_stress.shape[0]
    stress = np.zeros((loads.shape[0], n_hot_spots, 3))
    covered = np.zeros(loads.shape[0], dtype=bool)
    for event in events:
        case = load_cases[event.load_case]
        span = slice(event.start, event.stop)
        if covered[span].any():
            raise ValueError(f"load event {event} overlaps another")
        covered[span] = True
        k = LOAD_COMPONENTS.index(case.predominant_load)
        stress[span] = loads[span, k, None, None] * case.unit_stress
    return stress
