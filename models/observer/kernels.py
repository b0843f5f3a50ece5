"""Compiled (numba) pieces of the observer's step: the gear-block solve and the tyres' cornering stiffness."""

from __future__ import annotations

import math

import numpy as np

from models.compiled import kernel
from models.gear.kernels import TYRE_COLUMNS, fiala
from models.gear.tyre import TyreArrays


def tyre_table(tyres: TyreArrays) -> np.ndarray:
    """Per-wheel tyre parameters (wheels, ``models.gear.kernels.TYRE_COLUMNS``) for :func:`cornering_stiffness`."""
    return np.ascontiguousarray(np.stack([getattr(tyres, c) for c in TYRE_COLUMNS], axis=1))


@kernel()
def cholesky_solve_blocks(
    mass: np.ndarray, blocks: np.ndarray, rhs: np.ndarray, out: np.ndarray, work: np.ndarray
) -> None:
    """``out[s:s+n] = M[s:s+n, s:s+n]^-1 rhs[s-6:s-6+n]`` for each diagonal block ``(s, n)`` of ``blocks``
    (the gears: independent subtrees of the base, so ``M_gg`` is block diagonal). ``M`` symmetric positive
    definite, only its upper triangle read (what ``pinocchio.crba`` fills); Cholesky factors in ``work``."""
    for b in range(blocks.shape[0]):
        start, n = blocks[b, 0], blocks[b, 1]
        r = start - 6
        for j in range(n):
            s = mass[start + j, start + j]
            for k in range(j):
                s -= work[j, k] * work[j, k]
            d = math.sqrt(s)
            work[j, j] = d
            for i in range(j + 1, n):
                s = mass[start + j, start + i]
                for k in range(j):
                    s -= work[i, k] * work[j, k]
                work[i, j] = s / d
        for i in range(n):  # L y = rhs
            s = rhs[r + i]
            for k in range(i):
                s -= work[i, k] * out[start + k]
            out[start + i] = s / work[i, i]
        for i in range(n - 1, -1, -1):  # L^T x = y
            s = out[start + i]
            for k in range(i + 1, n):
                s -= work[k, i] * out[start + k]
            out[start + i] = s / work[i, i]


@kernel()
def cornering_stiffness(
    tyres: np.ndarray, normal_force: np.ndarray, kappa: np.ndarray, alpha: np.ndarray, step: float
) -> float:
    """Summed local cornering stiffness ``-dFy/d alpha`` of the tyres (Fiala, finite difference ``step`` rad), N/rad."""
    total = 0.0
    for i in range(normal_force.shape[0]):
        if normal_force[i] > 0.0:
            total += fiala(tyres[i], normal_force[i], kappa[i], alpha[i])[1]
            total -= fiala(tyres[i], normal_force[i], kappa[i], alpha[i] + step)[1]
    return total / step
