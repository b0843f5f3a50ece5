"""Compiled (numba) dynamics of the kinematic tree that :mod:`models.gear.multibody` builds with Pinocchio.

Pinocchio builds the model and is the test oracle (tests/models/gear/test_tree.py: these kernels against
``pinocchio.forwardKinematics``, ``rnea`` and ``crba`` on random states); the kernels let a whole
integration loop run in one compiled call, without a Python call per step. :func:`kinematic_tree` reads the
tree's constants from a ``pinocchio.Model`` once. Joints: the free flyer (``q`` = position, quaternion
(x, y, z, w); ``v`` = body-frame linear and angular velocity) and the 1-DoF prismatic and revolute joints
about a frame axis (PX, PY, PZ, RX, RY, RZ); any other joint is refused.

Conventions are Pinocchio's: spatial vectors [linear, angular] in the joint frame; ``liMi`` the placement of
joint ``i`` in its parent's frame (``jointPlacements[i]`` times the joint transform), ``oMi`` in the world;
placements stored as 12 floats, the rotation column-major then the translation (the layout of
:func:`models.gear.kernels.se3_array`, so the arrays may alias ``pinocchio.Data``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from models.compiled import kernel
from models.gear.kernels import Floats, Indices

#: joint kinds of :class:`KinematicTree` (``kind``)
FREE_FLYER, PRISMATIC, REVOLUTE = 0, 1, 2
_ONE_DOF = {
    f"JointModel{t}{a}": (kind, k) for t, kind in (("P", PRISMATIC), ("R", REVOLUTE)) for k, a in enumerate("XYZ")
}


class KinematicTree(NamedTuple):
    """Constants of a Pinocchio model's tree, joint 0 the universe: ``parent``, ``kind`` (:data:`FREE_FLYER`,
    :data:`PRISMATIC`, :data:`REVOLUTE`), ``axis`` (0/1/2 = x/y/z of the joint frame), ``idx_q``, ``idx_v``, ``nv``
    (per joint, int); ``placement`` (joints, 12) ``jointPlacements``; the bodies on each joint, joint frame: ``inertia``
    (joints, 6, 6) their spatial inertia (:func:`spatial_inertia`), ``mass`` (joints,) kg, ``lever`` (joints, 3) m
    their centre of mass, ``rotational_inertia`` (joints, 3, 3) kg m^2 about it; ``gravity`` (6,) m/s^2 (world)."""

    parent: Indices
    kind: Indices
    axis: Indices
    idx_q: Indices
    idx_v: Indices
    nv: Indices
    placement: Floats
    inertia: Floats
    mass: Floats
    lever: Floats
    rotational_inertia: Floats
    gravity: Floats


def spatial_inertia(inertia: pin.Inertia) -> np.ndarray:
    """(6, 6) matrix of a Pinocchio inertia (mass m, centre of mass c, rotational inertia I_c about it):
    ``[[m E, -m [c]x], [m [c]x, I_c - m [c]x [c]x]]``, mapping [linear, angular] accelerations to forces."""
    m, c = inertia.mass, np.asarray(inertia.lever)
    cross = pin.skew(c)
    return np.block([[m * np.eye(3), -m * cross], [m * cross, np.asarray(inertia.inertia) - m * cross @ cross]])


def kinematic_tree(model: pin.Model) -> KinematicTree:
    """The tree constants of ``model``; ValueError for a joint other than the free flyer and PX..RZ."""
    kind, axis = np.zeros(model.njoints, dtype=np.int64), np.zeros(model.njoints, dtype=np.int64)
    for j in range(1, model.njoints):
        name = model.joints[j].shortname()
        if name == "JointModelFreeFlyer":
            kind[j] = FREE_FLYER
        elif name in _ONE_DOF:
            kind[j], axis[j] = _ONE_DOF[name]
        else:
            raise ValueError(
                f"joint {model.names[j]!r} is a {name}: the compiled tree supports the free flyer and the prismatic "
                "and revolute joints about a frame axis (PX, PY, PZ, RX, RY, RZ) only"
            )
    placement = np.zeros((model.njoints, 12))
    for j in range(model.njoints):
        m = model.jointPlacements[j]
        placement[j, :9] = m.rotation.ravel(order="F")
        placement[j, 9:] = m.translation
    return KinematicTree(
        parent=np.array(model.parents, dtype=np.int64),
        kind=kind,
        axis=axis,
        idx_q=np.array([max(j.idx_q, 0) for j in model.joints], dtype=np.int64),
        idx_v=np.array([max(j.idx_v, 0) for j in model.joints], dtype=np.int64),
        nv=np.array([j.nv if i else 0 for i, j in enumerate(model.joints)], dtype=np.int64),
        placement=placement,
        inertia=np.array([spatial_inertia(i) for i in model.inertias]),
        mass=np.array([i.mass for i in model.inertias]),
        lever=np.array([i.lever for i in model.inertias]),
        rotational_inertia=np.array([i.inertia for i in model.inertias]),
        gravity=np.asarray(model.gravity.vector, dtype=float).copy(),
    )


@kernel(inline="always")
def _compose(a: Floats, b: Floats, out: Floats) -> None:
    """Placement ``out = a b`` (12-float layout): ``R = R_a R_b``, ``p = p_a + R_a p_b``."""
    for c in range(3):
        for r in range(3):
            out[3 * c + r] = a[r] * b[3 * c] + a[3 + r] * b[3 * c + 1] + a[6 + r] * b[3 * c + 2]
    for r in range(3):
        out[9 + r] = a[9 + r] + a[r] * b[9] + a[3 + r] * b[10] + a[6 + r] * b[11]


@kernel(inline="always")
def _act_inverse(m: Floats, x: Floats, out: Floats) -> None:
    """Motion ``x`` of the parent frame in the frame of placement ``m``: ``w' = R^T w``, ``v' = R^T (v - p x w)``."""
    p0, p1, p2 = m[9], m[10], m[11]
    l0 = x[0] - (p1 * x[5] - p2 * x[4])
    l1 = x[1] - (p2 * x[3] - p0 * x[5])
    l2 = x[2] - (p0 * x[4] - p1 * x[3])
    for c in range(3):
        out[c] = m[3 * c] * l0 + m[3 * c + 1] * l1 + m[3 * c + 2] * l2
        out[3 + c] = m[3 * c] * x[3] + m[3 * c + 1] * x[4] + m[3 * c + 2] * x[5]


@kernel(inline="always")
def _act_force(m: Floats, f: Floats, out: Floats) -> None:
    """Force ``f`` of the frame of placement ``m`` in its parent's frame, added to ``out``: ``f' = R f``,
    ``n' = R n + p x R f``."""
    r0 = m[0] * f[0] + m[3] * f[1] + m[6] * f[2]
    r1 = m[1] * f[0] + m[4] * f[1] + m[7] * f[2]
    r2 = m[2] * f[0] + m[5] * f[1] + m[8] * f[2]
    out[0] += r0
    out[1] += r1
    out[2] += r2
    out[3] += m[0] * f[3] + m[3] * f[4] + m[6] * f[5] + m[10] * r2 - m[11] * r1
    out[4] += m[1] * f[3] + m[4] * f[4] + m[7] * f[5] + m[11] * r0 - m[9] * r2
    out[5] += m[2] * f[3] + m[5] * f[4] + m[8] * f[5] + m[9] * r1 - m[10] * r0


@kernel()
def joint_placements(tree: KinematicTree, q: Floats, limi: Floats) -> None:
    """``liMi`` (joints, 12) at ``q``: ``jointPlacements[i]`` times the joint transform (free flyer: the quaternion's
    rotation as Eigen's ``toRotationMatrix``; prismatic: ``q`` along the axis; revolute: ``q`` rad about it)."""
    joint = np.zeros(12)
    for i in range(1, tree.parent.size):
        joint[:] = 0.0
        k, iq = tree.axis[i], tree.idx_q[i]
        if tree.kind[i] == FREE_FLYER:
            x, y, z, w = q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6]
            tx, ty, tz = 2.0 * x, 2.0 * y, 2.0 * z
            twx, twy, twz = tx * w, ty * w, tz * w
            txx, txy, txz = tx * x, ty * x, tz * x
            tyy, tyz, tzz = ty * y, tz * y, tz * z
            joint[0], joint[3], joint[6] = 1.0 - (tyy + tzz), txy - twz, txz + twy
            joint[1], joint[4], joint[7] = txy + twz, 1.0 - (txx + tzz), tyz - twx
            joint[2], joint[5], joint[8] = txz - twy, tyz + twx, 1.0 - (txx + tyy)
            joint[9], joint[10], joint[11] = q[iq], q[iq + 1], q[iq + 2]
        elif tree.kind[i] == PRISMATIC:
            joint[0], joint[4], joint[8] = 1.0, 1.0, 1.0
            joint[9 + k] = q[iq]
        else:
            s, c = np.sin(q[iq]), np.cos(q[iq])
            a, b = (k + 1) % 3, (k + 2) % 3  # rotation about k: the (a, b) plane turns
            joint[4 * k] = 1.0
            joint[4 * a], joint[4 * b] = c, c
            joint[3 * a + b], joint[3 * b + a] = s, -s  # R[b, a] = s, R[a, b] = -s (column-major)
        _compose(tree.placement[i], joint, limi[i])


@kernel()
def forward_kinematics(tree: KinematicTree, q: Floats, v: Floats, limi: Floats, omi: Floats, velocity: Floats) -> None:
    """``liMi``, ``oMi`` (joints, 12) and the joint spatial velocities (joints, 6), joint frames, at (q, v);
    as ``pinocchio.forwardKinematics(model, data, q, v)`` (``data.liMi``, ``data.oMi``, ``data.v``)."""
    joint_placements(tree, q, limi)
    for i in range(1, tree.parent.size):
        parent = tree.parent[i]
        if parent > 0:
            _compose(omi[parent], limi[i], omi[i])
            _act_inverse(limi[i], velocity[parent], velocity[i])
        else:
            omi[i, :] = limi[i]
            velocity[i, :] = 0.0
        _add_joint_motion(tree, i, v, velocity[i])


@kernel(inline="always")
def _add_joint_motion(tree: KinematicTree, i: int, x: Floats, out: Floats) -> None:
    """``out += S_i x_i``: the joint's motion subspace times its velocity (or acceleration) coordinates."""
    iv = tree.idx_v[i]
    if tree.kind[i] == FREE_FLYER:
        for k in range(6):
            out[k] += x[iv + k]
    elif tree.kind[i] == PRISMATIC:
        out[tree.axis[i]] += x[iv]
    else:
        out[3 + tree.axis[i]] += x[iv]


@kernel(inline="always")
def _inertia_times(tree: KinematicTree, i: int, x: Floats, out: Floats) -> None:
    """``out = I_i x``, the spatial inertia of joint ``i``'s bodies times a motion: ``f = m (v - c x w)``,
    ``n = I_c w + c x f`` (mass m, centre of mass c, rotational inertia I_c about it)."""
    m, c, inertia = tree.mass[i], tree.lever[i], tree.rotational_inertia[i]
    f0 = m * (x[0] - (c[1] * x[5] - c[2] * x[4]))
    f1 = m * (x[1] - (c[2] * x[3] - c[0] * x[5]))
    f2 = m * (x[2] - (c[0] * x[4] - c[1] * x[3]))
    out[0], out[1], out[2] = f0, f1, f2
    out[3] = inertia[0, 0] * x[3] + inertia[0, 1] * x[4] + inertia[0, 2] * x[5] + c[1] * f2 - c[2] * f1
    out[4] = inertia[1, 0] * x[3] + inertia[1, 1] * x[4] + inertia[1, 2] * x[5] + c[2] * f0 - c[0] * f2
    out[5] = inertia[2, 0] * x[3] + inertia[2, 1] * x[4] + inertia[2, 2] * x[5] + c[0] * f1 - c[1] * f0


@kernel()
def rnea(
    tree: KinematicTree, limi: Floats, velocity: Floats, v: Floats, a: Floats, fext: Floats, armature: Floats,
    acceleration: Floats, f: Floats, tau: Floats,
) -> None:  # fmt: skip
    """Generalized forces ``tau`` (nv,) at the velocity ``v`` for the accelerations ``a`` under gravity and the
    external wrenches ``fext`` (joints, 6; joint frames), ``armature`` (nv,) times ``a`` included, at the ``liMi``
    and velocities of :func:`forward_kinematics`; as ``pinocchio.rnea`` with ``fext``. ``f`` (joints, 6): the
    wrench each parent transmits to the subtree of a joint, its frame, N and N m (``data.f``); ``acceleration``
    (joints, 6) the spatial accelerations less the gravity's (``data.a_gf``)."""
    joint_velocity, momentum, inertial = np.zeros(6), np.zeros(6), np.zeros(6)
    for i in range(1, tree.parent.size):
        parent, vi, ai = tree.parent[i], velocity[i], acceleration[i]
        _act_inverse(limi[i], acceleration[parent] if parent > 0 else -tree.gravity, ai)
        joint_velocity[:] = 0.0
        _add_joint_motion(tree, i, v, joint_velocity)
        # v_i x (S_i qd_i): [w x jv_lin + v_lin x jv_ang, w x jv_ang] (zero for the free flyer: v x v)
        j0, j1, j2, j3, j4, j5 = (
            joint_velocity[0],
            joint_velocity[1],
            joint_velocity[2],
            joint_velocity[3],
            joint_velocity[4],
            joint_velocity[5],
        )
        ai[0] += vi[4] * j2 - vi[5] * j1 + (vi[1] * j5 - vi[2] * j4)
        ai[1] += vi[5] * j0 - vi[3] * j2 + (vi[2] * j3 - vi[0] * j5)
        ai[2] += vi[3] * j1 - vi[4] * j0 + (vi[0] * j4 - vi[1] * j3)
        ai[3] += vi[4] * j5 - vi[5] * j4
        ai[4] += vi[5] * j3 - vi[3] * j5
        ai[5] += vi[3] * j4 - vi[4] * j3
        _add_joint_motion(tree, i, a, ai)
        _inertia_times(tree, i, ai, inertial)
        _inertia_times(tree, i, vi, momentum)
        h0, h1, h2, h3, h4, h5 = momentum[0], momentum[1], momentum[2], momentum[3], momentum[4], momentum[5]
        # f = I a + v x* (I v) - fext, v x* h = [w x h_lin, w x h_ang + v_lin x h_lin]
        fi, fe = f[i], fext[i]
        fi[0] = inertial[0] + (vi[4] * h2 - vi[5] * h1) - fe[0]
        fi[1] = inertial[1] + (vi[5] * h0 - vi[3] * h2) - fe[1]
        fi[2] = inertial[2] + (vi[3] * h1 - vi[4] * h0) - fe[2]
        fi[3] = inertial[3] + (vi[4] * h5 - vi[5] * h4 + vi[1] * h2 - vi[2] * h1) - fe[3]
        fi[4] = inertial[4] + (vi[5] * h3 - vi[3] * h5 + vi[2] * h0 - vi[0] * h2) - fe[4]
        fi[5] = inertial[5] + (vi[3] * h4 - vi[4] * h3 + vi[0] * h1 - vi[1] * h0) - fe[5]
    for i in range(tree.parent.size - 1, 0, -1):
        iv = tree.idx_v[i]
        if tree.kind[i] == FREE_FLYER:
            tau[iv : iv + 6] = f[i]
        else:
            tau[iv] = f[i, _direction(tree, i, 0)]
        if tree.parent[i] > 0:
            _act_force(limi[i], f[i], f[tree.parent[i]])
    for k in range(tau.size):
        tau[k] += armature[k] * a[k]


@kernel()
def crba(tree: KinematicTree, limi: Floats, armature: Floats, composite: Floats, mass: Floats) -> None:
    """Upper triangle of the joint-space inertia matrix ``mass`` (nv, nv) at the ``liMi`` of
    :func:`joint_placements`, ``armature`` (nv,) on its diagonal (as ``pinocchio.crba``, which fills the upper
    triangle); ``composite`` (joints, 6, 6) work: the composite inertia of each subtree, its joint frame."""
    nj = tree.parent.size
    composite[:] = tree.inertia
    force = np.zeros((6, 6))  # row c: I_c S_i column c, carried to the frame of each ancestor
    moved = np.zeros(6)
    transform = np.zeros((6, 6))
    product = np.zeros((6, 6))
    for i in range(nj - 1, 0, -1):
        iv, n = tree.idx_v[i], tree.nv[i]
        for c in range(n):
            force[c] = composite[i][:, _direction(tree, i, c)]
        for c in range(n):
            for r in range(c + 1):
                mass[iv + r, iv + c] = force[c, _direction(tree, i, r)]
        child, j = i, tree.parent[i]
        while j > 0:
            for c in range(n):
                moved[:] = 0.0
                _act_force(limi[child], force[c], moved)
                force[c] = moved
            jv = tree.idx_v[j]
            for c in range(n):
                for r in range(tree.nv[j]):
                    mass[jv + r, iv + c] = force[c, _direction(tree, j, r)]
            child, j = j, tree.parent[j]
        parent = tree.parent[i]
        if parent > 0:  # I_parent += X* I_i X*^T, X* the force transform child -> parent
            _force_transform(limi[i], transform)
            for r in range(6):
                for c in range(6):
                    s = 0.0
                    for k in range(6):
                        s += transform[r, k] * composite[i, k, c]
                    product[r, c] = s
            for r in range(6):
                for c in range(6):
                    s = 0.0
                    for k in range(6):
                        s += product[r, k] * transform[c, k]
                    composite[parent, r, c] += s
    for k in range(mass.shape[0]):
        mass[k, k] += armature[k]


@kernel(inline="always")
def _direction(tree: KinematicTree, i: int, c: int) -> int:
    """Row of the spatial vector that column ``c`` of joint ``i``'s motion subspace selects."""
    if tree.kind[i] == FREE_FLYER:
        return c
    if tree.kind[i] == PRISMATIC:
        return tree.axis[i]
    return 3 + tree.axis[i]


@kernel(inline="always")
def _force_transform(m: Floats, out: Floats) -> None:
    """(6, 6) matrix of :func:`_act_force`: ``[[R, 0], [[p]x R, R]]``."""
    out[:] = 0.0
    for r in range(3):
        for c in range(3):
            rc = m[3 * c + r]
            out[r, c] = rc
            out[3 + r, 3 + c] = rc
    for c in range(3):
        r0, r1, r2 = m[3 * c], m[3 * c + 1], m[3 * c + 2]
        out[3, c] = m[10] * r2 - m[11] * r1
        out[4, c] = m[11] * r0 - m[9] * r2
        out[5, c] = m[9] * r1 - m[10] * r0


#: Pinocchio's switch to the Taylor expansions of the exponential map: machine epsilon ^ (1/4)
_TAYLOR_PRECISION = float(np.finfo(float).eps ** 0.25)
_EPS = float(np.finfo(float).eps)


@kernel()
def integrate(tree: KinematicTree, q: Floats, dv: Floats, out: Floats) -> None:
    """``out = q (+) dv`` (``out`` may be ``q``), as ``pinocchio.integrate``: the 1-DoF joints ``q + dv``; the free
    flyer ``M exp6(dv)`` with Pinocchio's quaternion exponential (Taylor expansions below eps^(1/4)), the
    quaternion product's sign kept in ``q``'s hemisphere and first-order normalised."""
    for i in range(1, tree.parent.size):
        iq, iv = tree.idx_q[i], tree.idx_v[i]
        if tree.kind[i] != FREE_FLYER:
            out[iq] = q[iq] + dv[iv]
            continue
        p0, p1, p2, qx, qy, qz, qw = q[iq], q[iq + 1], q[iq + 2], q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6]
        v0, v1, v2, w0, w1, w2 = dv[iv], dv[iv + 1], dv[iv + 2], dv[iv + 3], dv[iv + 4], dv[iv + 5]
        squared = w0 * w0 + w1 * w1 + w2 * w2
        t2 = squared + _EPS * _EPS
        t = np.sqrt(t2)
        if t < _TAYLOR_PRECISION:
            alpha_wxv, alpha_w2 = 0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0
        else:
            alpha_wxv, alpha_w2 = (1.0 - np.cos(t)) * (1.0 / t2), (t - np.sin(t)) * (1.0 / t2) / t
        c0, c1, c2 = w1 * v2 - w2 * v1, w2 * v0 - w0 * v2, w0 * v1 - w1 * v0  # w x v
        d0, d1, d2 = w1 * c2 - w2 * c1, w2 * c0 - w0 * c2, w0 * c1 - w1 * c0  # w x (w x v)
        l0, l1, l2 = (
            v0 + alpha_wxv * c0 + alpha_w2 * d0,
            v1 + alpha_wxv * c1 + alpha_w2 * d1,
            v2 + alpha_wxv * c2 + alpha_w2 * d2,
        )
        angle = np.sqrt(squared + _EPS * _EPS)
        if squared > _TAYLOR_PRECISION:
            sine = np.sin(0.5 * angle)
            ex, ey, ez, ew = sine * (w0 / angle), sine * (w1 / angle), sine * (w2 / angle), np.cos(0.5 * angle)
        else:
            quarter = squared / 4.0
            scale = 0.5 * (1.0 - quarter / 6.0 + quarter * quarter / 120.0)
            ex, ey, ez, ew = scale * w0, scale * w1, scale * w2, 1.0 - quarter / 2.0 + quarter * quarter / 24.0
        # translation: the rotation of q applied to the exponential's (Eigen's quaternion times vector), plus q's
        u0, u1, u2 = qy * l2 - qz * l1, qz * l0 - qx * l2, qx * l1 - qy * l0
        u0, u1, u2 = u0 + u0, u1 + u1, u2 + u2
        out[iq] = l0 + qw * u0 + (qy * u2 - qz * u1) + p0
        out[iq + 1] = l1 + qw * u1 + (qz * u0 - qx * u2) + p1
        out[iq + 2] = l2 + qw * u2 + (qx * u1 - qy * u0) + p2
        rw = qw * ew - qx * ex - qy * ey - qz * ez
        rx = qw * ex + qx * ew + qy * ez - qz * ey
        ry = qw * ey + qy * ew + qz * ex - qx * ez
        rz = qw * ez + qz * ew + qx * ey - qy * ex
        if rx * qx + ry * qy + rz * qz + rw * qw < 0.0:
            rx, ry, rz, rw = -rx, -ry, -rz, -rw
        alpha = (3.0 - (rx * rx + ry * ry + rz * rz + rw * rw)) / 2.0
        out[iq + 3], out[iq + 4], out[iq + 5], out[iq + 6] = rx * alpha, ry * alpha, rz * alpha, rw * alpha
