"""Gear flexibility at the wheel-axle midpoint (paper eq. 10, 11), tabulated against stroke.

The five flexibility coordinates are ``u = (ux, uy, rx, ry, rz)``: axle-midpoint translations
along the gear x (forward) and y (left) axes and small rotations about x, y, z (z along the
strut axis, up). The strut-axis translation is the stroke and is not a flexibility coordinate.

The reduced matrices are those of an Euler-Bernoulli cantilever of bending length
``L(s) = L_ext - s`` from the trunnion down to the axle, Guyan-condensed to its tip (for one
beam element the condensation is exact in stiffness; the consistent mass is condensed the
same way). Coupled bending pairs: (ux, ry) in the x-z plane and (uy, rx) in the y-z plane;
torsion rz on its own.

Mass: the condensed strut mass (diagonal of the consistent mass, :func:`cantilever_tip_mass`, at the
extended length) is a rigid body on the axle frame (``models.gear.multibody``), next to the sliding
tube and the wheels, so gravity and any airframe acceleration load it. Damping is modal: every
flexibility mode of the gear clamped at the trunnion (stroke held, wheels free to spin) gets the
damping ratio ``zeta``, ``C(s) = M Phi diag(2 zeta omega_i) Phi^T M`` with ``Phi^T M Phi = I`` and
``(K(s) - omega_i^2 M) phi_i = 0`` (Craig & Kurdila, Fundamentals of Structural Dynamics, 2006,
sec. 10.6: modal damping matrix). Unlike ``C = beta K`` it does not over-damp (and stiffen) the
high rotational modes.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt
from scipy.linalg import eigh

from models.gear.definition import FlexibilityParameters, given_fields

FLEXIBILITY_COORDINATES = ("ux", "uy", "rx", "ry", "rz")


class CantileverBeam(NamedTuple):
    """The beam fields of a ``"cantilever"`` :class:`FlexibilityParameters`, all given (SI units)."""

    bending_stiffness_fore_aft: float
    bending_stiffness_lateral: float
    torsional_stiffness: float
    structural_mass: float
    section_radius_of_gyration: float


def cantilever_beam(p: FlexibilityParameters) -> CantileverBeam:
    """The cantilever's fields of ``p``; ValueError naming those the definition leaves out."""
    return CantileverBeam(**given_fields(p, CantileverBeam._fields, "cantilever flexibility"))


def cantilever_tip_stiffness(p: FlexibilityParameters, length: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Tip stiffness matrices K (..., 5, 5) for bending lengths ``length`` m; N/m, N, N m/rad.

    Signs follow the rotation convention of the joints: a tip force +x makes ry negative
    (the downward beam tangent tilts to +x), a tip force +y makes rx positive.
    """
    beam = cantilever_beam(p)
    lengths = np.atleast_1d(np.asarray(length, dtype=float))
    k = np.zeros(lengths.shape + (5, 5))
    for ei, (iu, ir, sign) in (
        (beam.bending_stiffness_fore_aft, (0, 3, 1.0)),
        (beam.bending_stiffness_lateral, (1, 2, -1.0)),
    ):
        k[..., iu, iu] = 12.0 * ei / lengths**3
        k[..., iu, ir] = k[..., ir, iu] = sign * 6.0 * ei / lengths**2
        k[..., ir, ir] = 4.0 * ei / lengths
    k[..., 4, 4] = beam.torsional_stiffness / lengths
    return k


def cantilever_tip_mass(p: FlexibilityParameters, length: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Diagonal of the Guyan-condensed consistent mass (..., 5): kg, kg, kg m^2, kg m^2, kg m^2.

    Translations ``156/420 m``, bending rotations ``4 L^2/420 m``, torsion ``m r_g^2 / 3``; the
    off-diagonal coupling terms are neglected.
    """
    beam = cantilever_beam(p)
    lengths = np.atleast_1d(np.asarray(length, dtype=float))
    m = beam.structural_mass
    mass = np.empty(lengths.shape + (5,))
    mass[..., 0:2] = 156.0 / 420.0 * m
    mass[..., 2:4] = (4.0 * lengths**2 / 420.0 * m)[..., None]
    mass[..., 4] = m * beam.section_radius_of_gyration**2 / 3.0
    return mass


def modal_damping(mass: np.ndarray, stiffness: np.ndarray, damping_ratio: float) -> np.ndarray:
    """Damping matrix (n, n) giving ``damping_ratio`` in every mode of (``mass``, ``stiffness``)."""
    omega2, modes = eigh(stiffness, mass)  # modes.T @ mass @ modes = I
    projected = mass @ modes
    return projected @ np.diag(2.0 * damping_ratio * np.sqrt(np.clip(omega2, 0.0, None))) @ projected.T


def natural_frequencies(mass: np.ndarray, stiffness: np.ndarray) -> np.ndarray:
    """Undamped angular frequencies (n,) of (``mass``, ``stiffness``), rad/s, ascending."""
    return np.sqrt(np.clip(eigh(stiffness, mass, eigvals_only=True), 0.0, None))


def _resample(stations: np.ndarray, matrices: npt.ArrayLike, grid: np.ndarray) -> np.ndarray:
    """(stations, 5, 5) matrices linear in stroke onto ``grid`` (held beyond the end stations)."""
    table = np.asarray(matrices, dtype=float).reshape(len(stations), 25)
    return np.array([np.interp(grid, stations, column) for column in table.T]).T.reshape(grid.size, 5, 5)


class Flexibility:
    """Stroke-indexed tables K(s), C(s) for one gear (eq. 11).

    ``tip_mass`` (5, 5): mass matrix of everything below the flexibility joints in the flexibility
    coordinates (wheels free to spin), from the multibody model; it sets the modal damping.
    """

    stroke_points = 25

    def __init__(self, p: FlexibilityParameters, extended_length: float, stroke: float, tip_mass: np.ndarray):
        self.stroke_grid = np.linspace(0.0, stroke, self.stroke_points)
        self.tip_mass = np.asarray(tip_mass, dtype=float)
        if p.model == "tables":  # FE stations, linear in stroke between them, held beyond
            stations = np.asarray(p.table_stroke, dtype=float)
            self.stiffness_table = _resample(stations, p.stiffness_table, self.stroke_grid)
        elif p.model == "cantilever":
            self.stiffness_table = cantilever_tip_stiffness(p, extended_length - self.stroke_grid)
        else:
            raise ValueError(f"unknown flexibility model {p.model!r} (cantilever, tables)")
        if p.damping_table:
            self.damping_table = _resample(np.asarray(p.table_stroke, dtype=float), p.damping_table, self.stroke_grid)
        else:
            self.damping_table = np.array(
                [modal_damping(self.tip_mass, k, p.damping_ratio) for k in self.stiffness_table]
            )
        # one stacked table (n, 5, 10) = [K | C] so a lookup is one interpolation
        self._table = np.concatenate([self.stiffness_table, self.damping_table], axis=2)
        self._spacing = self.stroke_grid[1] - self.stroke_grid[0]

    def matrices(self, stroke: float) -> tuple[np.ndarray, np.ndarray]:
        """(K (5, 5), C (5, 5)) at ``stroke`` m, linear in stroke, held beyond the ends."""
        position = min(max(stroke, 0.0), self.stroke_grid[-1]) / self._spacing
        i = min(int(position), self.stroke_points - 2)
        w = position - i
        table = (1.0 - w) * self._table[i] + w * self._table[i + 1]
        return table[:, :5], table[:, 5:]
