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
    (per joint, int); ``placement`` (joints, 12) ``jointPlacements``; the bodies on each joint, joint frame: ``mass``
    (joints,) kg, ``lever`` (joints, 3) m their centre of mass, ``rotational_inertia`` (joints, 3, 3) kg m^2 about
    it; ``gravity`` (6,) m/s^2 (world)."""

    parent: Indices
    kind: Indices
    axis: Indices
    idx_q: Indices
    idx_v: Indices
    nv: Indices
    placement: Floats
    mass: Floats
    lever: Floats
    rotational_inertia: Floats
    gravity: Floats


#: columns of a composite inertia (:func:`crba`): mass kg, first moment ``m c`` (3) kg m, rotational inertia
#: about the joint origin (3 x 3, row-major) kg m^2
COMPOSITE_COLUMNS = 13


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
        mass=np.array([i.mass for i in model.inertias]),
        lever=np.array([i.lever for i in model.inertias]),
        rotational_inertia=np.array([i.inertia for i in model.inertias]),
        gravity=np.asarray(model.gravity.vector, dtype=float).copy(),
    )


# The kernels index the arrays element by element and keep spatial vectors in scalars: array views per joint
# (numba reference-counts each) made forward_kinematics 5x slower. Same operations, same order as with views.


@kernel(inline="always")
def _direction(tree: KinematicTree, i: int, c: int) -> int:
    """Component of the spatial vector that column ``c`` of joint ``i``'s motion subspace selects."""
    if tree.kind[i] == FREE_FLYER:
        return c
    if tree.kind[i] == PRISMATIC:
        return tree.axis[i]
    return 3 + tree.axis[i]


@kernel(inline="always")
def _joint_motion(tree: KinematicTree, i: int, x: Floats) -> tuple[float, float, float, float, float, float]:
    """``S_i x_i``: joint ``i``'s motion subspace times its velocity (or acceleration) coordinates in ``x``."""
    iv = tree.idx_v[i]
    if tree.kind[i] == FREE_FLYER:
        return x[iv], x[iv + 1], x[iv + 2], x[iv + 3], x[iv + 4], x[iv + 5]
    d, value = _direction(tree, i, 0), x[iv]
    return (
        value if d == 0 else 0.0,
        value if d == 1 else 0.0,
        value if d == 2 else 0.0,
        value if d == 3 else 0.0,
        value if d == 4 else 0.0,
        value if d == 5 else 0.0,
    )


@kernel()
def forward_kinematics(tree: KinematicTree, q: Floats, v: Floats, limi: Floats, omi: Floats, velocity: Floats) -> None:
    """``liMi``, ``oMi`` (joints, 12) and the joint spatial velocities (joints, 6), joint frames, at (q, v);
    as ``pinocchio.forwardKinematics(model, data, q, v)`` (``data.liMi``, ``data.oMi``, ``data.v``). ``liMi`` is
    ``jointPlacements[i]`` times the joint transform (free flyer: the quaternion's rotation as Eigen's
    ``toRotationMatrix``; prismatic: ``q`` along the axis; revolute: ``q`` rad about it)."""
    placement = tree.placement
    for i in range(1, tree.parent.size):
        k, iq = tree.axis[i], tree.idx_q[i]
        j00, j01, j02, j10, j11, j12, j20, j21, j22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
        t0, t1, t2 = 0.0, 0.0, 0.0
        if tree.kind[i] == FREE_FLYER:
            x, y, z, w = q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6]
            tx, ty, tz = 2.0 * x, 2.0 * y, 2.0 * z
            twx, twy, twz = tx * w, ty * w, tz * w
            txx, txy, txz = tx * x, ty * x, tz * x
            tyy, tyz, tzz = ty * y, tz * y, tz * z
            j00, j01, j02 = 1.0 - (tyy + tzz), txy - twz, txz + twy
            j10, j11, j12 = txy + twz, 1.0 - (txx + tzz), tyz - twx
            j20, j21, j22 = txz - twy, tyz + twx, 1.0 - (txx + tyy)
            t0, t1, t2 = q[iq], q[iq + 1], q[iq + 2]
        elif tree.kind[i] == PRISMATIC:
            if k == 0:
                t0 = q[iq]
            elif k == 1:
                t1 = q[iq]
            else:
                t2 = q[iq]
        else:
            s, c = np.sin(q[iq]), np.cos(q[iq])
            if k == 0:
                j11, j12, j21, j22 = c, -s, s, c
            elif k == 1:
                j00, j02, j20, j22 = c, s, -s, c
            else:
                j00, j01, j10, j11 = c, -s, s, c
        for r in range(3):  # liMi = placement J (rotation column-major: R[r, c] at 3 c + r)
            a0, a1, a2 = placement[i, r], placement[i, 3 + r], placement[i, 6 + r]
            limi[i, r] = a0 * j00 + a1 * j10 + a2 * j20
            limi[i, 3 + r] = a0 * j01 + a1 * j11 + a2 * j21
            limi[i, 6 + r] = a0 * j02 + a1 * j12 + a2 * j22
            limi[i, 9 + r] = placement[i, 9 + r] + a0 * t0 + a1 * t1 + a2 * t2
        parent = tree.parent[i]
        if parent > 0:  # oMi = oMparent liMi
            for c in range(3):
                b0, b1, b2 = limi[i, 3 * c], limi[i, 3 * c + 1], limi[i, 3 * c + 2]
                for r in range(3):
                    omi[i, 3 * c + r] = omi[parent, r] * b0 + omi[parent, 3 + r] * b1 + omi[parent, 6 + r] * b2
            b0, b1, b2 = limi[i, 9], limi[i, 10], limi[i, 11]
            for r in range(3):
                omi[i, 9 + r] = (
                    omi[parent, 9 + r] + omi[parent, r] * b0 + omi[parent, 3 + r] * b1 + omi[parent, 6 + r] * b2
                )
        else:
            for r in range(12):
                omi[i, r] = limi[i, r]
    joint_velocities(tree, limi, v, velocity)


@kernel()
def joint_velocities(tree: KinematicTree, limi: Floats, v: Floats, velocity: Floats) -> None:
    """The joint spatial velocities (joints, 6), joint frames, for the velocity ``v`` at the ``liMi`` of
    :func:`forward_kinematics`: ``v_i = liMi^-1 v_parent + S_i v_i`` (``data.v``)."""
    for i in range(1, tree.parent.size):
        parent = tree.parent[i]
        m0, m1, m2, m3, m4, m5 = _joint_motion(tree, i, v)
        if parent > 0:  # liMi^-1 v_parent: w' = R^T w, v' = R^T (v - p x w)
            x0, x1, x2 = velocity[parent, 0], velocity[parent, 1], velocity[parent, 2]
            x3, x4, x5 = velocity[parent, 3], velocity[parent, 4], velocity[parent, 5]
            p0, p1, p2 = limi[i, 9], limi[i, 10], limi[i, 11]
            l0 = x0 - (p1 * x5 - p2 * x4)
            l1 = x1 - (p2 * x3 - p0 * x5)
            l2 = x2 - (p0 * x4 - p1 * x3)
            for c in range(3):
                r0, r1, r2 = limi[i, 3 * c], limi[i, 3 * c + 1], limi[i, 3 * c + 2]
                velocity[i, c] = r0 * l0 + r1 * l1 + r2 * l2
                velocity[i, 3 + c] = r0 * x3 + r1 * x4 + r2 * x5
            velocity[i, 0] += m0
            velocity[i, 1] += m1
            velocity[i, 2] += m2
            velocity[i, 3] += m3
            velocity[i, 4] += m4
            velocity[i, 5] += m5
        else:
            velocity[i, 0], velocity[i, 1], velocity[i, 2] = m0, m1, m2
            velocity[i, 3], velocity[i, 4], velocity[i, 5] = m3, m4, m5


@kernel()
def rnea(
    tree: KinematicTree, limi: Floats, velocity: Floats, v: Floats, a: Floats, fext: Floats, armature: Floats,
    acceleration: Floats, f: Floats, tau: Floats,
) -> None:  # fmt: skip
    """Generalized forces ``tau`` (nv,) at the velocity ``v`` for the accelerations ``a`` under gravity and the
    external wrenches ``fext`` (joints, 6; joint frames), ``armature`` (nv,) times ``a`` included, at the ``liMi``
    and velocities of :func:`forward_kinematics`; as ``pinocchio.rnea`` with ``fext``. ``f`` (joints, 6): the
    wrench each parent transmits to the subtree of a joint, its frame, N and N m (``data.f``); ``acceleration``
    (joints, 6) the spatial accelerations less the gravity's (``data.a_gf``). Per joint: ``a_i = liMi^-1 a_parent
    + v_i x S_i v_i + S_i a_i``, ``f_i = I_i a_i + v_i x* I_i v_i - fext_i``; then ``tau_i = S_i^T f_i`` and
    ``f_parent += liMi f_i`` from the leaves (``I``: mass m, centre of mass c, rotational inertia I_c about it:
    ``I x = [m (x_lin - c x x_ang), I_c x_ang + c x (that force)]``)."""
    gravity, inertia, nj = tree.gravity, tree.rotational_inertia, tree.parent.size
    for i in range(1, nj):
        parent = tree.parent[i]
        if parent > 0:
            x0, x1, x2 = acceleration[parent, 0], acceleration[parent, 1], acceleration[parent, 2]
            x3, x4, x5 = acceleration[parent, 3], acceleration[parent, 4], acceleration[parent, 5]
        else:
            x0, x1, x2, x3, x4, x5 = -gravity[0], -gravity[1], -gravity[2], -gravity[3], -gravity[4], -gravity[5]
        p0, p1, p2 = limi[i, 9], limi[i, 10], limi[i, 11]
        l0 = x0 - (p1 * x5 - p2 * x4)
        l1 = x1 - (p2 * x3 - p0 * x5)
        l2 = x2 - (p0 * x4 - p1 * x3)
        a0 = limi[i, 0] * l0 + limi[i, 1] * l1 + limi[i, 2] * l2
        a1 = limi[i, 3] * l0 + limi[i, 4] * l1 + limi[i, 5] * l2
        a2 = limi[i, 6] * l0 + limi[i, 7] * l1 + limi[i, 8] * l2
        a3 = limi[i, 0] * x3 + limi[i, 1] * x4 + limi[i, 2] * x5
        a4 = limi[i, 3] * x3 + limi[i, 4] * x4 + limi[i, 5] * x5
        a5 = limi[i, 6] * x3 + limi[i, 7] * x4 + limi[i, 8] * x5
        j0, j1, j2, j3, j4, j5 = _joint_motion(tree, i, v)
        w0, w1, w2 = velocity[i, 0], velocity[i, 1], velocity[i, 2]
        w3, w4, w5 = velocity[i, 3], velocity[i, 4], velocity[i, 5]
        # v_i x (S_i v_i): [w x jv_lin + v_lin x jv_ang, w x jv_ang] (zero for the free flyer: v x v)
        a0 += w4 * j2 - w5 * j1 + (w1 * j5 - w2 * j4)
        a1 += w5 * j0 - w3 * j2 + (w2 * j3 - w0 * j5)
        a2 += w3 * j1 - w4 * j0 + (w0 * j4 - w1 * j3)
        a3 += w4 * j5 - w5 * j4
        a4 += w5 * j3 - w3 * j5
        a5 += w3 * j4 - w4 * j3
        s0, s1, s2, s3, s4, s5 = _joint_motion(tree, i, a)
        a0, a1, a2, a3, a4, a5 = a0 + s0, a1 + s1, a2 + s2, a3 + s3, a4 + s4, a5 + s5
        acceleration[i, 0], acceleration[i, 1], acceleration[i, 2] = a0, a1, a2
        acceleration[i, 3], acceleration[i, 4], acceleration[i, 5] = a3, a4, a5
        m, c0, c1, c2 = tree.mass[i], tree.lever[i, 0], tree.lever[i, 1], tree.lever[i, 2]
        f0 = m * (a0 - (c1 * a5 - c2 * a4))
        f1 = m * (a1 - (c2 * a3 - c0 * a5))
        f2 = m * (a2 - (c0 * a4 - c1 * a3))
        n0 = inertia[i, 0, 0] * a3 + inertia[i, 0, 1] * a4 + inertia[i, 0, 2] * a5 + c1 * f2 - c2 * f1
        n1 = inertia[i, 1, 0] * a3 + inertia[i, 1, 1] * a4 + inertia[i, 1, 2] * a5 + c2 * f0 - c0 * f2
        n2 = inertia[i, 2, 0] * a3 + inertia[i, 2, 1] * a4 + inertia[i, 2, 2] * a5 + c0 * f1 - c1 * f0
        h0 = m * (w0 - (c1 * w5 - c2 * w4))
        h1 = m * (w1 - (c2 * w3 - c0 * w5))
        h2 = m * (w2 - (c0 * w4 - c1 * w3))
        h3 = inertia[i, 0, 0] * w3 + inertia[i, 0, 1] * w4 + inertia[i, 0, 2] * w5 + c1 * h2 - c2 * h1
        h4 = inertia[i, 1, 0] * w3 + inertia[i, 1, 1] * w4 + inertia[i, 1, 2] * w5 + c2 * h0 - c0 * h2
        h5 = inertia[i, 2, 0] * w3 + inertia[i, 2, 1] * w4 + inertia[i, 2, 2] * w5 + c0 * h1 - c1 * h0
        # v x* h = [w x h_lin, w x h_ang + v_lin x h_lin]
        f[i, 0] = f0 + (w4 * h2 - w5 * h1) - fext[i, 0]
        f[i, 1] = f1 + (w5 * h0 - w3 * h2) - fext[i, 1]
        f[i, 2] = f2 + (w3 * h1 - w4 * h0) - fext[i, 2]
        f[i, 3] = n0 + (w4 * h5 - w5 * h4 + w1 * h2 - w2 * h1) - fext[i, 3]
        f[i, 4] = n1 + (w5 * h3 - w3 * h5 + w2 * h0 - w0 * h2) - fext[i, 4]
        f[i, 5] = n2 + (w3 * h4 - w4 * h3 + w0 * h1 - w1 * h0) - fext[i, 5]
    for i in range(nj - 1, 0, -1):
        iv = tree.idx_v[i]
        for c in range(tree.nv[i]):
            tau[iv + c] = f[i, _direction(tree, i, c)]
        parent = tree.parent[i]
        if parent > 0:
            f0, f1, f2, f3, f4, f5 = _force_to_parent(limi, i, f, i)
            f[parent, 0] += f0
            f[parent, 1] += f1
            f[parent, 2] += f2
            f[parent, 3] += f3
            f[parent, 4] += f4
            f[parent, 5] += f5
    for k in range(tau.size):
        tau[k] += armature[k] * a[k]


@kernel(inline="always")
def _force_to_parent(limi: Floats, i: int, force: Floats, row: int) -> tuple[float, float, float, float, float, float]:
    """``liMi force[row]``: a force of joint ``i``'s frame in its parent's, ``f' = R f``, ``n' = R n + p x R f``."""
    x0, x1, x2 = force[row, 0], force[row, 1], force[row, 2]
    x3, x4, x5 = force[row, 3], force[row, 4], force[row, 5]
    r0 = limi[i, 0] * x0 + limi[i, 3] * x1 + limi[i, 6] * x2
    r1 = limi[i, 1] * x0 + limi[i, 4] * x1 + limi[i, 7] * x2
    r2 = limi[i, 2] * x0 + limi[i, 5] * x1 + limi[i, 8] * x2
    return (
        r0,
        r1,
        r2,
        limi[i, 0] * x3 + limi[i, 3] * x4 + limi[i, 6] * x5 + limi[i, 10] * r2 - limi[i, 11] * r1,
        limi[i, 1] * x3 + limi[i, 4] * x4 + limi[i, 7] * x5 + limi[i, 11] * r0 - limi[i, 9] * r2,
        limi[i, 2] * x3 + limi[i, 5] * x4 + limi[i, 8] * x5 + limi[i, 9] * r1 - limi[i, 10] * r0,
    )


@kernel(inline="always")
def _carry_force(limi: Floats, i: int, force: Floats, row: int) -> None:
    """``force[row] = liMi force[row]`` (:func:`_force_to_parent`)."""
    f0, f1, f2, f3, f4, f5 = _force_to_parent(limi, i, force, row)
    force[row, 0], force[row, 1], force[row, 2], force[row, 3], force[row, 4], force[row, 5] = f0, f1, f2, f3, f4, f5


@kernel(inline="always")
def _add_composite_to_parent(limi: Floats, i: int, composite: Floats, parent: int) -> None:
    """Joint ``i``'s composite inertia carried to its parent's frame and added to the parent's (:func:`crba`)."""
    m, h0, h1, h2 = composite[i, 0], composite[i, 1], composite[i, 2], composite[i, 3]
    p0, p1, p2 = limi[i, 9], limi[i, 10], limi[i, 11]
    r0 = limi[i, 0] * h0 + limi[i, 3] * h1 + limi[i, 6] * h2
    r1 = limi[i, 1] * h0 + limi[i, 4] * h1 + limi[i, 7] * h2
    r2 = limi[i, 2] * h0 + limi[i, 5] * h1 + limi[i, 8] * h2
    p, hr = (p0, p1, p2), (r0, r1, r2)
    along = r0 * p0 + r1 * p1 + r2 * p2
    squared = p0 * p0 + p1 * p1 + p2 * p2
    composite[parent, 0] += m
    composite[parent, 1] += r0 + m * p0
    composite[parent, 2] += r1 + m * p1
    composite[parent, 3] += r2 + m * p2
    for r in range(3):
        for s in range(3):
            rotated = 0.0  # (R I_o R^T)[r, s], R[r, k] at 3 k + r
            for k in range(3):
                for n in range(3):
                    rotated += limi[i, 3 * k + r] * composite[i, 4 + 3 * k + n] * limi[i, 3 * n + s]
            t = rotated - (p[r] * hr[s] + hr[r] * p[s]) - m * p[r] * p[s]
            if r == s:
                t += 2.0 * along + m * squared
            composite[parent, 4 + 3 * r + s] += t


@kernel()
def crba(tree: KinematicTree, limi: Floats, armature: Floats, composite: Floats, mass: Floats) -> None:
    """Upper triangle of the joint-space inertia matrix ``mass`` (nv, nv) at the ``liMi`` of
    :func:`forward_kinematics`, ``armature`` (nv,) on its diagonal (as ``pinocchio.crba``, which fills the upper
    triangle). ``composite`` (joints, :data:`COMPOSITE_COLUMNS`) work: the composite inertia of each subtree in its
    joint frame as mass m, first moment h = m c and rotational inertia I_o about the joint origin, spatial
    ``[[m E, -[h]x], [[h]x, I_o]]``; carried to the parent frame (R, p) as ``h' = R h + m p``,
    ``I_o' = R I_o R^T - (p h_r^T + h_r p^T) + 2 (h_r . p) E - m (p p^T - |p|^2 E)`` with ``h_r = R h``."""
    nj = tree.parent.size
    for i in range(nj):  # the bodies' own inertia: I_o = I_c - m [c]x [c]x
        m, c0, c1, c2 = tree.mass[i], tree.lever[i, 0], tree.lever[i, 1], tree.lever[i, 2]
        squared = c0 * c0 + c1 * c1 + c2 * c2
        composite[i, 0], composite[i, 1], composite[i, 2], composite[i, 3] = m, m * c0, m * c1, m * c2
        for r in range(3):
            for s in range(3):
                cross = m * (tree.lever[i, r] * tree.lever[i, s] - (squared if r == s else 0.0))
                composite[i, 4 + 3 * r + s] = tree.rotational_inertia[i, r, s] - cross
    force = np.zeros((6, 6))  # row c: I_c S_i column c, carried to the frame of each ancestor
    for i in range(nj - 1, 0, -1):
        iv, n = tree.idx_v[i], tree.nv[i]
        m, h0, h1, h2 = composite[i, 0], composite[i, 1], composite[i, 2], composite[i, 3]
        for c in range(n):
            d = _direction(tree, i, c)
            e0, e1, e2 = 1.0 if d % 3 == 0 else 0.0, 1.0 if d % 3 == 1 else 0.0, 1.0 if d % 3 == 2 else 0.0
            if d < 3:  # a unit linear motion e: [m e, h x e]
                force[c, 0], force[c, 1], force[c, 2] = m * e0, m * e1, m * e2
                force[c, 3], force[c, 4], force[c, 5] = h1 * e2 - h2 * e1, h2 * e0 - h0 * e2, h0 * e1 - h1 * e0
            else:  # a unit rotation e: [e x h, I_o e]
                force[c, 0], force[c, 1], force[c, 2] = e1 * h2 - e2 * h1, e2 * h0 - e0 * h2, e0 * h1 - e1 * h0
                k = d - 3
                force[c, 3], force[c, 4], force[c, 5] = composite[i, 4 + k], composite[i, 7 + k], composite[i, 10 + k]
        for c in range(n):
            for r in range(c + 1):
                mass[iv + r, iv + c] = force[c, _direction(tree, i, r)]
        child, j = i, tree.parent[i]
        while j > 0:
            for c in range(n):
                _carry_force(limi, child, force, c)
            jv = tree.idx_v[j]
            for c in range(n):
                for r in range(tree.nv[j]):
                    mass[jv + r, iv + c] = force[c, _direction(tree, j, r)]
            child, j = j, tree.parent[j]
        parent = tree.parent[i]
        if parent > 0:
            _add_composite_to_parent(limi, i, composite, parent)
    for k in range(mass.shape[0]):
        mass[k, k] += armature[k]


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
