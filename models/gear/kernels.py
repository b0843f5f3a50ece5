"""Compiled (numba) gear-force evaluation: tyre contact, contact wrenches, strut and flexibility forces.

One call per force evaluation replaces ~150 us of numpy call overhead with ~1-2 us of arithmetic.
The kernel reads the joint placements ``data.oMi`` and spatial velocities ``data.v`` of the
Pinocchio data and writes the contact wrenches into the ``fext`` vector directly, through numpy
arrays aliasing the C++ ``std::vector`` storage (:func:`se3_array`, :func:`spatial_array`), so no
Python object is created per joint. The numpy implementation in ``models.gear.tyre``,
``models.gear.shock_absorber`` and ``models.gear.flexibility`` is the reference the kernel is
tested against (``GearForces(..., backend="numpy")``).

Packed parameter layouts (columns) are the ``*_COLUMNS`` tuples below; tables are per gear,
padded to a common length.
"""

from __future__ import annotations

import ctypes
import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import numpy.typing as npt

from models.compiled import kernel

if TYPE_CHECKING:
    import pinocchio as pin

#: float64 arrays the compiled kernels take (numba reads no annotations; these are for mypy)
Floats = npt.NDArray[np.float64]
Indices = npt.NDArray[np.int64]

#: per-wheel tyre parameters, columns of ``wheel_params``
TYRE_COLUMNS = (
    "unloaded_radius",
    "width",
    "vertical_stiffness",
    "vertical_damping",
    "longitudinal_slip_stiffness",
    "cornering_stiffness",
    "rolling_resistance",
    "friction_static",
    "friction_sliding",
    "longitudinal_relaxation_length",
    "lateral_relaxation_length",
    "camber_stiffness",
    "cornering_stiffness_per_load",
)
#: per-gear integer indices, columns of ``gear_index`` (-1: none)
GEAR_INDEX_COLUMNS = ("strut_q", "strut_v", "flex_q", "flex_v", "axle_joint")
#: per-gear strut scalars, columns of ``gear_params``
STRUT_COLUMNS = (
    "stroke",
    "table_spacing",
    "bearing_friction",
    "bearing_separation_extended",
    "sliding_length_extended",
    "friction_velocity_scale",
    "stop_stiffness",
    "stop_damping",
    "flex_spacing",
    "damping_exponent",
)
#: per-wheel outputs, rows of ``wheel_out``: contact point (3), force (3), moment (3), W frame;
#: normal force, deflection, slip ratio, slip angle
WHEEL_OUT_ROWS = 13

SLIP_SPEED_FLOOR = 5.0  # m/s, see models.gear.gear_forces


class GearArrays(NamedTuple):
    """Parameters, tables and states of :func:`gear_forces` (built by ``GearForces``): ``wheel_joint`` (wheels,),
    ``wheel_params`` (wheels, ``TYRE_COLUMNS``), ``runway`` (3, m), tyre relaxation ``force_lag`` and ``lag_input``
    (3, wheels), ``wheel_out`` (``WHEEL_OUT_ROWS``, wheels), ``gear_index`` (gears, ``GEAR_INDEX_COLUMNS``),
    ``gear_params`` (gears, ``STRUT_COLUMNS``), strut tables ``spring``, ``compression``, ``recoil`` (gears, n),
    ``flex_table`` (gears, n, 5, 10), ``wheel_gear`` (wheels,), ``strut_out`` (gears, 2); see :func:`tyre_contact`
    and :func:`gear_generalized_forces`."""

    wheel_joint: Indices
    wheel_params: Floats
    runway: Floats
    force_lag: Floats
    lag_input: Floats
    wheel_out: Floats
    gear_index: Indices
    gear_params: Floats
    spring: Floats
    compression: Floats
    recoil: Floats
    flex_table: Floats
    wheel_gear: Indices
    strut_out: Floats


SPIN_SCALE = 1.0  # rad/s, tanh regularisation of the rolling-resistance moment


def _alias(address: int, rows: int, columns: int) -> np.ndarray:
    return np.ctypeslib.as_array((ctypes.c_double * (rows * columns)).from_address(address)).reshape(rows, columns)


def se3_array(placements: pin.StdVec_SE3, count: int) -> np.ndarray:
    """(count, 12) array aliasing a ``StdVec_SE3``: rotation column-major (9), translation (3).

    Valid while the owning ``pinocchio.Data`` lives (the vector is never resized)."""
    first = placements[0].rotation.ctypes.data
    if count > 1 and placements[1].rotation.ctypes.data - first != 96:
        raise RuntimeError("unexpected SE3 storage layout")
    return _alias(first, count, 12)


def spatial_array(vectors: pin.StdVec_Motion | pin.StdVec_Force, count: int) -> np.ndarray:
    """(count, 6) array aliasing a ``StdVec_Motion`` or ``StdVec_Force`` ([linear, angular])."""
    first = vectors[0].vector.ctypes.data
    if count > 1 and vectors[1].vector.ctypes.data - first != 48:
        raise RuntimeError("unexpected spatial-vector storage layout")
    return _alias(first, count, 6)


@kernel(inline="always")
def _sign(x: float) -> float:
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@kernel()
def fiala(tyre: Floats, normal_force: float, kappa: float, alpha: float) -> tuple[float, float, float]:
    """Fiala (Fx, Fy, Mz) of one tyre (``tyre``: ``TYRE_COLUMNS``) on the friction circle; as
    ``models.gear.tyre.fiala_forces``."""
    cs, ca = tyre[4], tyre[5] + tyre[12] * normal_force
    tan_alpha = math.tan(alpha)
    limit = friction_limit(tyre, normal_force, kappa, alpha)
    abs_kappa = abs(kappa)
    if 2.0 * cs * abs_kappa < limit:
        fx = cs * abs_kappa
    else:
        fx = limit - limit * limit / (4.0 * max(abs_kappa, 1e-12) * cs)
    fx *= _sign(kappa)
    h = max(1.0 - ca * abs(tan_alpha) / (3.0 * max(limit, 1e-9)), 0.0)
    h3 = h * h * h
    sign_alpha = _sign(alpha)
    fy = -limit * (1.0 - h3) * sign_alpha
    mz = limit * tyre[1] * (1.0 - h) * h3 * sign_alpha
    horizontal = math.hypot(fx, fy)
    if horizontal > limit:
        scale = limit / horizontal
        fx, fy, mz = fx * scale, fy * scale, mz * scale
    return fx, fy, mz


@kernel()
def friction_limit(tyre: Floats, normal_force: float, kappa: float, alpha: float) -> float:
    """Friction limit ``U Fz`` of one tyre, N; as ``models.gear.tyre.friction_limit``."""
    tan_alpha = math.tan(alpha)
    combined = min(1.0, math.sqrt(kappa * kappa + tan_alpha * tan_alpha))
    return (tyre[7] - (tyre[7] - tyre[8]) * combined) * normal_force


@kernel(inline="always")
def _lookup(table: Floats, spacing: float, upper: float, x: float) -> float:
    """Linear interpolation on the uniform grid ``k spacing`` of ``table``, held beyond 0 and ``upper``."""
    position = min(max(x, 0.0), upper) / spacing
    i = min(int(position), table.shape[0] - 2)
    w = position - i
    return (1.0 - w) * table[i] + w * table[i + 1]


@kernel()
def tyre_contact(
    placements: Floats, velocities: Floats, fext: Floats, wheel_joint: Indices, wheel_params: Floats, runway: Floats,
    force_lag: Floats, lag_input: Floats, step: float, wheel_out: Floats,
) -> None:  # fmt: skip
    """Tyre forces of every wheel (W frame, at the contact points) and their wrenches into ``fext``.

    ``runway``: (3, m) distance, elevation, nodal slope; m = 0 for the even runway. Tyre relaxation:
    ``force_lag`` (3, n) holds the lagged Fx/Fz, Fy/Fz and Mz/Fz used where the relaxation length is > 0 (Mz
    with the lateral length; then put back on the friction circle, Mz scaled with Fy; ``step`` < 0: relaxation
    off, steady forces); with ``step`` > 0 it first advances over ``step`` s from the steady
    Fiala values ``lag_input`` of the last advance to the current ones (:func:`relaxed`; an unloaded tyre
    relaxes to zero), which are stored.
    """
    for i in range(wheel_joint.size):
        j = wheel_joint[i]
        p = placements[j]
        t = wheel_params[i]
        r0 = t[0]
        # rotation R[r, c] = p[3 c + r]
        ax0, ax1, ax2 = p[3], p[4], p[5]  # spin axis = R[:, 1]
        c0, c1, c2 = p[9], p[10], p[11]
        lv = velocities[j]
        cv0 = p[0] * lv[0] + p[3] * lv[1] + p[6] * lv[2]
        cv1 = p[1] * lv[0] + p[4] * lv[1] + p[7] * lv[2]
        cv2 = p[2] * lv[0] + p[5] * lv[1] + p[8] * lv[2]
        spin_rate = lv[4]
        # angular velocity in W without the spin about the axle
        w0 = p[0] * lv[3] + p[3] * lv[4] + p[6] * lv[5] - spin_rate * ax0
        w1 = p[1] * lv[3] + p[4] * lv[4] + p[7] * lv[5] - spin_rate * ax1
        w2 = p[2] * lv[3] + p[5] * lv[4] + p[8] * lv[5] - spin_rate * ax2
        if runway.shape[1] == 0:
            elevation, n0, n1, n2 = 0.0, 0.0, 0.0, 1.0
        else:
            elevation = np.interp(c0, runway[0], runway[1])
            slope = 0.0
            if runway[0, 0] <= c0 <= runway[0, -1]:
                slope = np.interp(c0, runway[0], runway[2])
            norm = math.sqrt(1.0 + slope * slope)
            n0, n1, n2 = -slope / norm, 0.0, 1.0 / norm
        # heading = unit(axis x normal), lateral = normal x heading
        h0, h1, h2 = ax1 * n2 - ax2 * n1, ax2 * n0 - ax0 * n2, ax0 * n1 - ax1 * n0
        hn = math.sqrt(h0 * h0 + h1 * h1 + h2 * h2)
        h0, h1, h2 = h0 / hn, h1 / hn, h2 / hn
        l0, l1, l2 = n1 * h2 - n2 * h1, n2 * h0 - n0 * h2, n0 * h1 - n1 * h0
        na = n0 * ax0 + n1 * ax1 + n2 * ax2
        d0, d1, d2 = n0 - na * ax0, n1 - na * ax1, n2 - na * ax2
        dn = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        d0, d1, d2 = d0 / dn, d1 / dn, d2 / dn
        cos_radial = n0 * d0 + n1 * d1 + n2 * d2
        loaded_radius = n2 * (c2 - elevation) / cos_radial
        deflection = r0 - loaded_radius
        lev0, lev1, lev2 = -loaded_radius * d0, -loaded_radius * d1, -loaded_radius * d2
        # contact-point velocity without the spin: centre velocity + (roll, yaw, ... rates) x lever
        s0 = cv0 + w1 * lev2 - w2 * lev1
        s1 = cv1 + w2 * lev0 - w0 * lev2
        s2 = cv2 + w0 * lev1 - w1 * lev0
        vx = h0 * s0 + h1 * s1 + h2 * s2
        vy = l0 * s0 + l1 * s1 + l2 * s2
        vn = n0 * cv0 + n1 * cv1 + n2 * cv2
        fz = 0.0
        if deflection > 0.0:
            fz = max(t[2] * deflection + t[3] * (-vn / cos_radial), 0.0)
        speed = max(abs(vx), SLIP_SPEED_FLOOR)
        kappa = (spin_rate * (r0 - max(deflection, 0.0) / 3.0) - vx) / speed
        alpha = math.atan(vy / speed)
        fx, fy, mz = fiala(t, fz, kappa, alpha)
        if fz > 0.0:  # camber thrust toward the lean (camber angle asin(n . axis)), while rolling
            fy -= t[11] * math.asin(min(max(na, -1.0), 1.0)) * min(1.0, abs(vx) / SLIP_SPEED_FLOOR)
        if (t[9] > 0.0 or t[10] > 0.0) and step >= 0.0:
            steady = (fx, fy, mz)
            for d in range(3):
                length = t[9 + min(d, 1)]  # the aligning moment lags with the lateral relaxation length
                if step > 0.0:
                    coefficient = steady[d] / fz if fz > 0.0 else 0.0
                    if fz <= 0.0:
                        force_lag[d, i] = 0.0
                    elif length > 0.0:
                        force_lag[d, i] = relaxed(force_lag[d, i], lag_input[d, i], coefficient, speed, length, step)
                    lag_input[d, i] = coefficient
            if t[9] > 0.0:
                fx = force_lag[0, i] * fz
            if t[10] > 0.0:
                fy = force_lag[1, i] * fz
                mz = force_lag[2, i] * fz
        limit = friction_limit(t, fz, kappa, alpha)
        horizontal = math.hypot(fx, fy)
        if horizontal > limit:
            scale = limit / horizontal
            fx, fy, mz = fx * scale, fy * scale, mz * scale
        my = -t[6] * fz * min(loaded_radius, r0) * math.tanh(spin_rate / SPIN_SCALE)
        f0 = h0 * fx + l0 * fy + n0 * fz
        f1 = h1 * fx + l1 * fy + n1 * fz
        f2 = h2 * fx + l2 * fy + n2 * fz
        cm0, cm1, cm2 = mz * n0 + my * ax0, mz * n1 + my * ax1, mz * n2 + my * ax2
        out = wheel_out
        out[0, i], out[1, i], out[2, i] = c0 + lev0, c1 + lev1, c2 + lev2
        out[3, i], out[4, i], out[5, i] = f0, f1, f2
        out[6, i], out[7, i], out[8, i] = cm0, cm1, cm2
        out[9, i], out[10, i], out[11, i], out[12, i] = fz, deflection, kappa, alpha
        m0 = lev1 * f2 - lev2 * f1 + cm0
        m1 = lev2 * f0 - lev0 * f2 + cm1
        m2 = lev0 * f1 - lev1 * f0 + cm2
        w = fext[j]
        # local = R^T (world): column c of R dotted with the vector
        w[0] = p[0] * f0 + p[1] * f1 + p[2] * f2
        w[1] = p[3] * f0 + p[4] * f1 + p[5] * f2
        w[2] = p[6] * f0 + p[7] * f1 + p[8] * f2
        w[3] = p[0] * m0 + p[1] * m1 + p[2] * m2
        w[4] = p[3] * m0 + p[4] * m1 + p[5] * m2
        w[5] = p[6] * m0 + p[7] * m1 + p[8] * m2


@kernel(inline="always")
def relaxed(lagged: float, previous: float, current: float, speed: float, length: float, step: float) -> float:
    """``y`` after ``step`` s of ``length / V dy/dt = x - y`` from ``lagged``, with the input ``x`` linear from
    ``previous`` to ``current`` over the step (exact solution; second order in the step)."""
    tau = length / speed
    decay = math.exp(-step / tau)
    rate_term = (current - previous) * tau / step
    return current - rate_term + (lagged - previous + rate_term) * decay


@kernel()
def strut_force(
    g: Floats, spring: Floats, compression: Floats, recoil: Floats, stroke: float, stroke_rate: float,
    fx: float, fy: float, mx: float, my: float,
) -> tuple[float, float]:  # fmt: skip
    """Strut force ``F_SA`` (eq. 9) of gear parameters ``g`` (``STRUT_COLUMNS``) under the axle wrench
    ``fx, fy, mx, my`` on the sliding tube, N, and its derivative with respect to the stroke rate (axle
    wrench held), N s/m; as ``ShockAbsorber.force`` and ``ShockAbsorber.stroke_rate_derivative``."""
    full, spacing = g[0], g[1]
    force = _lookup(spring, spacing, full, stroke)
    table = compression if stroke_rate > 0.0 else recoil
    coefficient = _lookup(table, spacing, full, stroke)
    if g[9] == 2.0:
        force += coefficient * stroke_rate * abs(stroke_rate)
        derivative = 2.0 * coefficient * abs(stroke_rate)
    else:
        force += coefficient * stroke_rate
        derivative = coefficient
    lever = g[4] - stroke
    separation = g[3] + stroke
    upper_x, upper_y = (lever * fx - my) / separation, (mx + lever * fy) / separation
    bearings = math.hypot(upper_x, upper_y) + math.hypot(fx + upper_x, fy + upper_y)
    slip = math.tanh(stroke_rate / g[5])
    force += g[2] * bearings * slip
    derivative += g[2] * bearings * (1.0 - slip * slip) / g[5]
    if stroke < 0.0:
        stop = g[6] * stroke + g[7] * stroke_rate
        if stop < 0.0:
            force += stop
            derivative += g[7]
    elif stroke > full:
        stop = g[6] * (stroke - full) + g[7] * stroke_rate
        if stop > 0.0:
            force += stop
            derivative += g[7]
    return force, derivative


@kernel()
def gear_generalized_forces(
    q: Floats, v: Floats, tau: Floats, placements: Floats, gear_index: Indices, gear_params: Floats, spring: Floats,
    compression: Floats, recoil: Floats, flex_table: Floats, wheel_gear: Indices, wheel_out: Floats, strut_out: Floats,
    implicit: tuple[float, Floats, Floats],
) -> None:  # fmt: skip
    """Strut force and flexibility forces ``-(K u + C u')`` into ``tau`` (``flex_table`` (gears, n, 5, 10) [K | C]);
    ``strut_out`` (gears, 2): ``F_SA`` N and ``dF_SA/dv`` N s/m.

    The bearing friction takes the axle wrench on the sliding tube: the flexibility joint forces (flexible
    gears) or the tyre wrench about the axle midpoint from ``wheel_out`` (rigid gears).
    ``implicit`` = (half step ``h/2`` s, armature (nv,), previous acceleration (nv,)): with ``h/2`` > 0 the strut
    damping is made linearly implicit (:meth:`models.gear.gear_forces.GearForces.implicit_strut_damping`):
    armature ``h/2 dF_SA/dv`` on each strut coordinate and ``h/2 dF_SA/dv a_prev`` added to its force."""
    for k in range(gear_index.shape[0]):
        g = gear_params[k]
        sq, sv, fq, fv = gear_index[k, 0], gear_index[k, 1], gear_index[k, 2], gear_index[k, 3]
        stroke, stroke_rate = q[sq], v[sv]
        if fv < 0:
            p = placements[gear_index[k, 4]]
            f = np.zeros(3)
            m = np.zeros(3)
            for i in range(wheel_gear.size):
                if wheel_gear[i] == k:
                    r0, r1, r2 = wheel_out[0, i] - p[9], wheel_out[1, i] - p[10], wheel_out[2, i] - p[11]
                    f0, f1, f2 = wheel_out[3, i], wheel_out[4, i], wheel_out[5, i]
                    f[0] += f0
                    f[1] += f1
                    f[2] += f2
                    m[0] += r1 * f2 - r2 * f1 + wheel_out[6, i]
                    m[1] += r2 * f0 - r0 * f2 + wheel_out[7, i]
                    m[2] += r0 * f1 - r1 * f0 + wheel_out[8, i]
            # axle axes: R^T (column c of R is p[3c:3c+3])
            fx = p[0] * f[0] + p[1] * f[1] + p[2] * f[2]
            fy = p[3] * f[0] + p[4] * f[1] + p[5] * f[2]
            mx = p[0] * m[0] + p[1] * m[1] + p[2] * m[2]
            my = p[3] * m[0] + p[4] * m[1] + p[5] * m[2]
        else:
            table = flex_table[k]
            upper = g[8] * (table.shape[0] - 1)
            position = min(max(stroke, 0.0), upper) / g[8]
            i0 = min(int(position), table.shape[0] - 2)
            w = position - i0
            joint_force = np.zeros(5)
            for r in range(5):
                total = 0.0
                for c in range(5):
                    kk = (1.0 - w) * table[i0, r, c] + w * table[i0 + 1, r, c]
                    cc = (1.0 - w) * table[i0, r, 5 + c] + w * table[i0 + 1, r, 5 + c]
                    total += kk * q[fq + c] + cc * v[fv + c]
                tau[fv + r] = -total
                joint_force[r] = total
            fx, fy, mx, my = joint_force[0], joint_force[1], joint_force[2], joint_force[3]
        force, derivative = strut_force(g, spring[k], compression[k], recoil[k], stroke, stroke_rate, fx, fy, mx, my)
        strut_out[k, 0], strut_out[k, 1] = force, derivative
        tau[sv] = -force
        half_step, armature, previous = implicit
        if half_step > 0.0:
            armature[sv] = half_step * derivative
            tau[sv] += half_step * derivative * previous[sv]


@kernel()
def gear_forces(
    q: Floats, v: Floats, tau: Floats, placements: Floats, velocities: Floats, fext: Floats, step: float,
    gear: GearArrays, implicit: tuple[float, Floats, Floats],
) -> None:  # fmt: skip
    """One compiled gear-force evaluation at the joint ``placements`` (joints, 12) and spatial ``velocities``
    (joints, 6) of (q, v): :func:`tyre_contact` (wrenches into ``fext``, relaxation over ``step`` s), then ``tau``
    zeroed and :func:`gear_generalized_forces` (one dispatch from Python instead of two)."""
    g = gear
    tyre_contact(
        placements, velocities, fext, g.wheel_joint, g.wheel_params, g.runway, g.force_lag, g.lag_input, step,
        g.wheel_out,
    )  # fmt: skip
    tau[:] = 0.0
    gear_generalized_forces(
        q, v, tau, placements, g.gear_index, g.gear_params, g.spring, g.compression, g.recoil, g.flex_table,
        g.wheel_gear, g.wheel_out, g.strut_out, implicit,
    )  # fmt: skip


@kernel()
def gear_forces_flat(
    q: Floats, v: Floats, tau: Floats, placements: Floats, velocities: Floats, fext: Floats, step: float,
    wheel_joint: Indices, wheel_params: Floats, runway: Floats, force_lag: Floats, lag_input: Floats,
    wheel_out: Floats, gear_index: Indices, gear_params: Floats, spring: Floats, compression: Floats, recoil: Floats,
    flex_table: Floats, wheel_gear: Indices, strut_out: Floats, half_step: float, armature: Floats,
    previous: Floats,
) -> None:  # fmt: skip
    """:func:`gear_forces` for a call from Python: every array a positional argument of its own. numba's
    dispatcher types plain arrays and floats in C, but a tuple (the :class:`GearArrays`, the implicit-damping
    triple) element by element in Python on every call (16.5 against 9.6 us an evaluation); the tuples are
    made here, in compiled code, and the same :func:`gear_forces` runs on them."""
    gear = GearArrays(
        wheel_joint, wheel_params, runway, force_lag, lag_input, wheel_out, gear_index, gear_params, spring,
        compression, recoil, flex_table, wheel_gear, strut_out,
    )  # fmt: skip
    gear_forces(q, v, tau, placements, velocities, fext, step, gear, (half_step, armature, previous))
