"""Oleo-pneumatic shock absorber (paper eq. 9) as lookup tables against stroke.

``F_SA = F_spring(s, T) + F_damp(s, sgn v, v^2) + F_fric + F_limit(s, v)``; stroke ``s`` is the
closure (0 fully extended), ``v = ds/dt`` > 0 in compression, ``F_SA`` > 0 resists compression.
"""

from __future__ import annotations

import math
import warnings
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from models.gear.definition import ShockAbsorberParameters, given_fields


class PhysicalStrut(NamedTuple):
    """The gas and oil fields of a ``"physical"`` :class:`ShockAbsorberParameters`, all given (SI units)."""

    piston_area: float
    gas_pressure_extended: float
    gas_volume_extended: float
    polytropic_exponent: float
    reference_temperature: float
    atmospheric_pressure: float
    oil_density: float
    hydraulic_area: float
    discharge_coefficient: float


def physical_strut(p: ShockAbsorberParameters) -> PhysicalStrut:
    """The physical strut's fields of ``p``; ValueError naming those the definition leaves out."""
    return PhysicalStrut(**given_fields(p, PhysicalStrut._fields, "physical shock absorber"))


def polytropic_spring_force(
    p: ShockAbsorberParameters, stroke: npt.ArrayLike, temperature: float | npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """Gas-spring force ``(p0 T/T_ref (V0/(V0 - A s))^n - p_atm) A``, N; stroke m, temperature K."""
    g = physical_strut(p)
    p0 = g.gas_pressure_extended * temperature / g.reference_temperature
    volume_ratio = g.gas_volume_extended / (g.gas_volume_extended - g.piston_area * np.asarray(stroke))
    return (p0 * volume_ratio**g.polytropic_exponent - g.atmospheric_pressure) * g.piston_area


def stroke_at_spring_force(
    p: ShockAbsorberParameters, force: npt.ArrayLike, temperature: float
) -> npt.NDArray[np.float64]:
    """Inverse of :func:`polytropic_spring_force`: stroke at which the gas spring carries ``force`` N, m."""
    g = physical_strut(p)
    p0 = g.gas_pressure_extended * temperature / g.reference_temperature
    pressure_ratio = (np.asarray(force) / g.piston_area + g.atmospheric_pressure) / p0
    return g.gas_volume_extended / g.piston_area * (1.0 - pressure_ratio ** (-1.0 / g.polytropic_exponent))


def orifice_damping_coefficient(p: ShockAbsorberParameters, orifice_area: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Quadratic damping coefficient ``rho A_h^3 / (2 (C_d A_o)^2)``, N s^2/m^2."""
    g = physical_strut(p)
    return g.oil_density * g.hydraulic_area**3 / (2.0 * (g.discharge_coefficient * np.asarray(orifice_area)) ** 2)


def bearing_reactions(
    p: ShockAbsorberParameters, stroke: float, fx: float, fy: float, mx: float, my: float
) -> tuple[float, float]:
    """Upper and lower bearing normal loads (N) of the sliding tube under the axle wrench (Currey, ch. 5).

    ``fx, fy`` N, ``mx, my`` N m: load the axle applies to the sliding tube at the axle midpoint, gear axes
    (x forward, y left, z up along the strut). Lower bearing ``l = l0 - s`` above the axle, upper bearing
    ``d = d0 + s`` above the lower one; statics of the tube in both planes, each bearing's reaction the
    vector sum of the two. E.g. a side force ``Fy`` at the tyre contact a radius ``R`` below the axle
    arrives as ``fy = Fy`` and ``mx = R Fy``.
    """
    lever = p.sliding_length_extended - stroke
    separation = p.bearing_separation_extended + stroke
    upper_x, upper_y = (lever * fx - my) / separation, (mx + lever * fy) / separation
    return math.hypot(upper_x, upper_y), math.hypot(fx + upper_x, fy + upper_y)


def _extrapolated(grid: np.ndarray, stations: npt.ArrayLike, values: npt.ArrayLike) -> np.ndarray:
    """Table ``values`` at ``stations`` on ``grid``: linear between stations, linearly extrapolated beyond."""
    x, y = np.asarray(stations, dtype=float), np.asarray(values, dtype=float)
    out = np.interp(grid, x, y)
    low, high = grid < x[0], grid > x[-1]
    out[low] = y[0] + (grid[low] - x[0]) * (y[1] - y[0]) / (x[1] - x[0])
    out[high] = y[-1] + (grid[high] - x[-1]) * (y[-1] - y[-2]) / (x[-1] - x[-2])
    return out


def gas_spring_at_temperature(temperature_grid: np.ndarray, table: np.ndarray, temperature: float) -> np.ndarray:
    """Column of ``table`` (stroke x ``temperature_grid``) at ``temperature`` K, linear in T; beyond the grid
    linearly extrapolated from the two end columns with a ``RuntimeWarning`` (never clamped)."""
    grid = temperature_grid
    if grid[0] <= temperature <= grid[-1]:
        return np.array([np.interp(temperature, grid, row) for row in table])
    warnings.warn(
        f"gas-spring temperature {temperature:.2f} K outside the table {grid[0]:.2f}-{grid[-1]:.2f} K: extrapolated",
        RuntimeWarning,
        stacklevel=3,
    )
    k = (0, 1) if temperature < grid[0] else (-2, -1)
    weight = (temperature - grid[k[0]]) / (grid[k[1]] - grid[k[0]])
    return table[:, k[0]] + weight * (table[:, k[1]] - table[:, k[0]])


def _coefficients(stations: npt.ArrayLike, values: npt.ArrayLike, grid: np.ndarray) -> np.ndarray:
    """Coefficient table on ``grid``: constant for one station, else linear in stroke (held beyond the ends)."""
    table = np.asarray(values, dtype=float)
    if table.size == 1:
        return np.full(grid.size, float(table[0]))
    return np.interp(grid, np.asarray(stations, dtype=float), table)


class ShockAbsorber:
    """Tabulated strut force for one gear at a fixed ambient temperature.

    Tables (``stroke_grid`` m). Physical strut: gas spring F(s, T) sampled on ``stroke_grid`` x
    ``temperature_grid`` and interpolated (outside the grid: extrapolated with a warning) to the
    simulation temperature once; orifice coefficients per direction (square law). Tabulated strut:
    the given spring table (linear between its points, extrapolated linearly beyond them) or linear
    spring, and the given compression / rebound coefficients (``damping_exponent`` 1 or 2); the ambient
    temperature does not enter (the supplier data are at their test temperature).
    """

    stroke_points = 96
    temperature_grid = np.arange(223.15, 343.16, 10.0)  # K, -50 .. +70 degC

    def __init__(self, parameters: ShockAbsorberParameters, temperature: float):
        p = self.parameters = parameters
        grid = self.stroke_grid = np.linspace(0.0, p.stroke, self.stroke_points)
        if p.model == "physical":
            spring_table = polytropic_spring_force(p, grid[:, None], self.temperature_grid[None, :])
            self.spring_force_table = gas_spring_at_temperature(self.temperature_grid, spring_table, temperature)
            orifice_stroke = np.asarray(p.orifice_stroke)
            self.compression_coefficient = orifice_damping_coefficient(
                p, np.interp(grid, orifice_stroke, p.compression_orifice_area)
            )
            self.recoil_coefficient = orifice_damping_coefficient(
                p, np.interp(grid, orifice_stroke, p.recoil_orifice_area)
            )
            self.damping_exponent = 2
        elif p.model == "tabulated":
            if p.spring_table_force:
                self.spring_force_table = _extrapolated(grid, p.spring_table_stroke, p.spring_table_force)
            elif p.spring_preload is not None and p.spring_stiffness is not None:
                self.spring_force_table = p.spring_preload + p.spring_stiffness * grid
            else:
                raise ValueError("tabulated shock absorber: spring_table_force, or spring_preload and spring_stiffness")
            self.compression_coefficient = _coefficients(p.damping_table_stroke, p.compression_damping, grid)
            self.recoil_coefficient = _coefficients(p.damping_table_stroke, p.rebound_damping, grid)
            self.damping_exponent = {"linear": 1, "square": 2}[p.damping_law]
        else:
            raise ValueError(f"unknown shock-absorber model {p.model!r} (physical, tabulated)")
        self._spacing = grid[1]
        # plain lists: scalar indexing in the per-step lookups is cheaper than on arrays
        self._spring = self.spring_force_table.tolist()
        self._compression = self.compression_coefficient.tolist()
        self._recoil = self.recoil_coefficient.tolist()

    def _lookup(self, table: np.ndarray, stroke: float) -> float:
        """Linear interpolation on the uniform stroke grid, held constant beyond its ends."""
        position = min(max(stroke, 0.0), self.parameters.stroke) / self._spacing
        i = min(int(position), self.stroke_points - 2)
        w = position - i
        return (1.0 - w) * table[i] + w * table[i + 1]

    def spring_force(self, stroke: float) -> float:
        """Gas-spring force from the table, N."""
        return self._lookup(self._spring, stroke)

    def damping_force(self, stroke: float, stroke_rate: float) -> float:
        """Damping force ``c(s, sgn v) v |v|`` (square law) or ``c(s, sgn v) v`` (linear), N; compression
        and recoil (rebound) coefficients."""
        table = self._compression if stroke_rate > 0.0 else self._recoil
        speed_term = abs(stroke_rate) if self.damping_exponent == 2 else 1.0
        return self._lookup(table, stroke) * stroke_rate * speed_term

    def static_stroke(self, force: float) -> float:
        """Stroke at which the spring carries ``force`` N (inverse of the spring table), m."""
        return float(np.interp(force, self.spring_force_table, self.stroke_grid))

    def friction_force(
        self, stroke: float, stroke_rate: float, fx: float, fy: float = 0.0, mx: float = 0.0, my: float = 0.0
    ) -> float:
        """Bearing friction ``mu (N_upper + N_lower) tanh(v / v_eps)``, N, from the axle wrench
        ``fx, fy, mx, my`` (:func:`bearing_reactions`; a single number is a pure transverse force)."""
        p = self.parameters
        upper, lower = bearing_reactions(p, stroke, fx, fy, mx, my)
        return p.bearing_friction * (upper + lower) * math.tanh(stroke_rate / p.friction_velocity_scale)

    def limit_force(self, stroke: float, stroke_rate: float) -> float:
        """End stops as one-sided spring-dampers, N (> 0 resists compression beyond full stroke)."""
        p = self.parameters
        if stroke < 0.0:
            return min(0.0, p.stop_stiffness * stroke + p.stop_damping * stroke_rate)
        if stroke > p.stroke:
            return max(0.0, p.stop_stiffness * (stroke - p.stroke) + p.stop_damping * stroke_rate)
        return 0.0

    def stroke_rate_derivative(
        self, stroke: float, stroke_rate: float, fx: float, fy: float = 0.0, mx: float = 0.0, my: float = 0.0
    ) -> float:
        """``dF_SA/dv`` at the axle wrench held, N s/m: damping, bearing friction and an engaged end stop's
        damping (the integrator's linearly implicit strut damping, :mod:`models.gear.dynamics`)."""
        p = self.parameters
        table = self._compression if stroke_rate > 0.0 else self._recoil
        coefficient = self._lookup(table, stroke)
        derivative = 2.0 * coefficient * abs(stroke_rate) if self.damping_exponent == 2 else coefficient
        upper, lower = bearing_reactions(p, stroke, fx, fy, mx, my)
        slip = math.tanh(stroke_rate / p.friction_velocity_scale)
        derivative += p.bearing_friction * (upper + lower) * (1.0 - slip * slip) / p.friction_velocity_scale
        if self.limit_force(stroke, stroke_rate) != 0.0:
            derivative += p.stop_damping
        return derivative

    def force(
        self, stroke: float, stroke_rate: float, fx: float, fy: float = 0.0, mx: float = 0.0, my: float = 0.0
    ) -> float:
        """Total strut force ``F_SA`` (eq. 9), N, > 0 resisting compression; axle wrench as :meth:`friction_force`."""
        return (
            self.spring_force(stroke)
            + self.damping_force(stroke, stroke_rate)
            + self.friction_force(stroke, stroke_rate, fx, fy, mx, my)
            + self.limit_force(stroke, stroke_rate)
        )
