"""Compiled (numba) observer: the prescribed phase's step loop (:func:`prescribed_run`) on the compiled tree
(:mod:`models.gear.tree`) and gear forces (:func:`models.gear.kernels.gear_forces`), the gear-block solve and the
tyres' cornering stiffness."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from models.compiled import kernel
from models.gear.kernels import TYRE_COLUMNS, Floats, GearArrays, Indices, fiala, gear_forces
from models.gear.tree import (
    COMPOSITE_COLUMNS,
    KinematicTree,
    crba,
    forward_kinematics,
    integrate,
    joint_velocities,
    rnea,
)
from models.gear.tyre import TyreArrays


def tyre_table(tyres: TyreArrays) -> np.ndarray:
    """Per-wheel tyre parameters (wheels, ``models.gear.kernels.TYRE_COLUMNS``) for :func:`cornering_stiffness`."""
    return np.ascontiguousarray(np.stack([getattr(tyres, c) for c in TYRE_COLUMNS], axis=1))


@kernel()
def cholesky_blocks(mass: Floats, blocks: Indices, factors: Floats) -> None:
    """Cholesky factors ``L`` (lower, in ``factors`` (nv, nv) at the blocks' places) of each diagonal block
    ``(s, n)`` of ``blocks`` of ``mass`` (the gears: independent subtrees of the base, so ``M_gg`` is block
    diagonal; or the whole matrix), ``M`` symmetric positive definite, only its upper triangle read (what
    ``pinocchio.crba`` fills)."""
    for b in range(blocks.shape[0]):
        start, n = blocks[b, 0], blocks[b, 1]
        for j in range(start, start + n):
            s = mass[j, j]
            for k in range(start, j):
                s -= factors[j, k] * factors[j, k]
            d = math.sqrt(s)
            factors[j, j] = d
            for i in range(j + 1, start + n):
                s = mass[j, i]
                for k in range(start, j):
                    s -= factors[i, k] * factors[j, k]
                factors[i, j] = s / d


@kernel()
def cholesky_solve(factors: Floats, blocks: Indices, rhs: Floats, out: Floats) -> None:
    """``out[s:s+n] = M[s:s+n, s:s+n]^-1 rhs[s:s+n]`` for each block ``(s, n)``, from :func:`cholesky_blocks`'s
    ``factors``: ``L y = rhs``, ``L^T x = y``."""
    for b in range(blocks.shape[0]):
        start, n = blocks[b, 0], blocks[b, 1]
        for i in range(start, start + n):
            s = rhs[i]
            for k in range(start, i):
                s -= factors[i, k] * out[k]
            out[i] = s / factors[i, i]
        for i in range(start + n - 1, start - 1, -1):
            s = out[i]
            for k in range(i + 1, start + n):
                s -= factors[k, i] * out[k]
            out[i] = s / factors[i, i]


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


class TreeState(NamedTuple):
    """Work arrays of the compiled step loops (:func:`prescribed_run`) for a model of ``joints`` joints and ``nv``
    velocity coordinates: ``liMi``, ``oMi`` (joints, 12), spatial ``velocity`` and ``acceleration`` (joints, 6), joint
    wrenches ``f`` (joints, 6), ``bias`` (nv,) generalized forces, ``mass`` (nv, nv) joint-space inertia,
    ``composite`` (joints, ``COMPOSITE_COLUMNS``) inertias, ``cholesky`` (nv, nv) factors of ``mass``, ``mass_q``
    (shape coordinates,) where ``mass`` was computed; see :mod:`models.gear.tree`."""

    limi: Floats
    omi: Floats
    velocity: Floats
    acceleration: Floats
    f: Floats
    bias: Floats
    mass: Floats
    composite: Floats
    cholesky: Floats
    mass_q: Floats

    @classmethod
    def empty(cls, joints: int, nv: int, shape_coordinates: int) -> TreeState:
        return cls(
            np.zeros((joints, 12)), np.zeros((joints, 12)), np.zeros((joints, 6)), np.zeros((joints, 6)),
            np.zeros((joints, 6)), np.zeros(nv), np.zeros((nv, nv)), np.zeros((joints, COMPOSITE_COLUMNS)),
            np.zeros((nv, nv)), np.zeros(shape_coordinates),
        )  # fmt: skip


class Recording(NamedTuple):
    """Output arrays of :func:`prescribed_run`, one row per output sample (see ``simulation._Recorder``)."""

    time: Floats
    wrench: Floats
    frames: Floats
    side_force: Floats
    cornering: Floats
    recorded_side_force: Floats


@kernel()
def gear_acceleration(
    tree: KinematicTree, state: TreeState, gear: GearArrays, forces: tuple[Floats, Floats, Floats, Floats],
    q: Floats, v: Floats, a: Floats, step: float, half_step: float, shape: tuple[Indices, float, Indices],
    reuse: bool,
) -> None:  # fmt: skip
    """Gear accelerations into ``a[6:]`` at (q, v) for the free-flyer acceleration ``a[:6]`` (prescribed):
    ``M_gg a_g = tau_g - rnea(q, v, [a_b, 0], f_ext)_g``, the gear forces evaluated here
    (:func:`models.gear.kernels.gear_forces`: tyre relaxation over ``step`` s, strut damping linearly implicit
    with ``half_step`` = h/2 s, 0: explicit) into ``forces`` = (tau (nv,), fext (joints, 6), armature (nv,),
    previous acceleration (nv,)) of the ``GearForces``. ``M_gg`` from ``crba``, with ``reuse`` the one in
    ``state`` while no coordinate of ``shape`` = (shape coordinates, tolerance m or rad, gear blocks (k, 2)) moved
    beyond the tolerance since it was computed (``M_gg`` does not depend on the base's pose nor, axisymmetric, on
    the wheel angles). Kinematics and joint wrenches of the evaluation stay in ``state``."""
    tau, fext, armature, previous = forces
    shape_q, tolerance, blocks = shape
    s = state
    forward_kinematics(tree, q, v, s.limi, s.omi, s.velocity)
    gear_forces(q, v, tau, s.omi, s.velocity, fext, step, gear, (half_step, armature, previous))
    a[6:] = 0.0
    rnea(tree, s.limi, s.velocity, v, a, fext, armature, s.acceleration, s.f, s.bias)
    moved = not reuse
    for k in range(shape_q.size):
        moved = moved or abs(q[shape_q[k]] - s.mass_q[k]) > tolerance
    if moved:
        crba(tree, s.limi, armature, s.composite, s.mass)
        cholesky_blocks(s.mass, blocks, s.cholesky)
        for k in range(shape_q.size):
            s.mass_q[k] = q[shape_q[k]]
    cholesky_solve(s.cholesky, blocks, tau - s.bias, a)


@kernel()
def prescribed_step(
    q: Floats, v: Floats, a: Floats, half: Floats, h: float, base_q: Floats, base_v: Floats, base_a: Floats, i: int
) -> None:
    """Step ``i`` of the prescribed phase: the velocity-Verlet predictor of the gear coordinates from step
    ``i - 1`` as ``models.gear.dynamics.integrate`` (``half = v_g + h/2 a_g``, ``q_g += h half``, ``v_g`` the
    predicted ``half + h/2 a_g`` for the velocity-dependent forces; none at ``i`` = 0; the caller corrects
    ``v_g = half + h/2 a_g+``), then the prescribed free-flyer state of step ``i``."""
    if i > 0:
        for k in range(6, v.size):
            half[k] = v[k] + 0.5 * h * a[k]
            q[k + 1] += h * half[k]
            v[k] = half[k] + 0.5 * h * a[k]
    q[:7] = base_q[i]
    v[:6] = base_v[i]
    a[:6] = base_a[i]


@kernel()
def prescribed_run(
    tree: KinematicTree, state: TreeState, gear: GearArrays, forces: tuple[Floats, Floats, Floats, Floats],
    q: Floats, v: Floats, base: tuple[Floats, Floats, Floats, Floats], h: float, start: float, stride: int,
    lateral: bool, shape: tuple[Indices, float, Indices], outputs: tuple[Indices, Indices, Floats, float],
    record: Recording,
) -> int:  # fmt: skip
    """The prescribed phase's step loop in one compiled call (``ObserverModel.prescribed_phase``), (q, v) advanced
    in place; returns the number of samples recorded.

    Per step ``i``: :func:`prescribed_step` (``base`` = free-flyer q (n, 7), v (n, 6), a (n, 6) per step and the
    recorded side force (n,)), the previous acceleration of ``forces`` set to the last step's, the tyre relaxation
    advanced by ``h`` s and the gear accelerations at the predicted velocity (:func:`gear_acceleration`, the strut
    damping linearly implicit, ``M_gg`` computed at step 0 and then reused within ``shape``'s tolerance), and the
    gear velocity corrected ``v_g = half + h/2 a_g``. Every ``stride`` steps, at simulation time ``start + i h``:
    the joint wrenches from ``rnea`` at the full acceleration and the frames ``oMi`` of ``outputs`` = (axle joints,
    frame joints, tyre table, cornering perturbation rad) into ``record``; ``lateral`` (a trial run of the
    lateral-velocity estimate): the wrenches NaN, the tyres' side force (world y, N), their summed cornering
    stiffness (:func:`cornering_stiffness`, N/rad) and the recorded side force instead."""
    tau, fext, armature, previous = forces
    base_q, base_v, base_a, side = base
    axle_joints, frame_joints, tyre_table, perturbation = outputs
    s, out = state, gear.wheel_out
    nv = v.size
    a, half = np.zeros(nv), np.zeros(nv)
    count = 0
    for i in range(base_q.shape[0]):
        prescribed_step(q, v, a, half, h, base_q, base_v, base_a, i)
        previous[6:] = a[6:]
        gear_acceleration(tree, state, gear, forces, q, v, a, h, 0.5 * h, shape, i > 0)
        if i > 0:
            for k in range(6, nv):
                v[k] = half[k] + 0.5 * h * a[k]
        if i % stride == 0:
            if lateral:
                record.wrench[count] = np.nan
                record.side_force[count] = out[4].sum()
                record.cornering[count] = cornering_stiffness(tyre_table, out[9], out[11], out[12], perturbation)
                record.recorded_side_force[count] = side[i]
            else:
                joint_velocities(tree, s.limi, v, s.velocity)  # at the corrected gear velocity
                rnea(tree, s.limi, s.velocity, v, a, fext, armature, s.acceleration, s.f, s.bias)
                for k in range(axle_joints.size):
                    record.wrench[count, k] = s.f[axle_joints[k]]
            for k in range(frame_joints.size):
                record.frames[count, k] = s.omi[frame_joints[k]]
            record.time[count] = start + i * h
            count += 1
    return count


@kernel()
def forward_dynamics(
    tree: KinematicTree, state: TreeState, gear: GearArrays, forces: tuple[Floats, Floats, Floats, Floats],
    q: Floats, v: Floats, wrench: Floats, step: float, half_step: float, whole: Indices, a: Floats,
) -> None:  # fmt: skip
    """Accelerations ``a`` (nv,) at (q, v) under the gear forces (:func:`models.gear.kernels.gear_forces`, relaxation
    over ``step`` s, implicit strut damping ``half_step`` = h/2 s or 0) and the free-flyer ``wrench`` (6,) (body
    axes, N and N m): ``M a = tau - rnea(q, v, 0, f_ext)``, ``M`` from ``crba`` with the armature and Cholesky
    (``whole`` = [[0, nv]]), as ``pinocchio.aba``."""
    tau, fext, armature, previous = forces
    s = state
    forward_kinematics(tree, q, v, s.limi, s.omi, s.velocity)
    gear_forces(q, v, tau, s.omi, s.velocity, fext, step, gear, (half_step, armature, previous))
    tau[:6] = wrench
    a[:] = 0.0
    rnea(tree, s.limi, s.velocity, v, a, fext, armature, s.acceleration, s.f, s.bias)
    crba(tree, s.limi, armature, s.composite, s.mass)
    cholesky_blocks(s.mass, whole, s.cholesky)
    cholesky_solve(s.cholesky, whole, tau - s.bias, a)


@kernel()
def free_run(
    tree: KinematicTree, state: TreeState, gear: GearArrays, forces: tuple[Floats, Floats, Floats, Floats],
    q: Floats, v: Floats, wrench: Floats, h: float, stride: int, steps: tuple[int, int],
    event: tuple[Indices, float, bool], outputs: tuple[Indices, Indices, Indices], record: Recording,
    wheels: Floats,
) -> tuple[int, int, int]:  # fmt: skip
    """The free phase's step loop in one compiled call (``ObserverModel.free_phase``): velocity Verlet from (q, v)
    under the gear forces and the free-flyer ``wrench``, the strut damping linearly implicit, the tyre relaxation
    advanced by ``h`` s a step from steady tyres (the states in ``gear`` as reset by the caller), as
    :func:`models.gear.dynamics.integrate`, for at most ``steps`` = (n, extra) steps: until the ``event`` =
    (coordinates, threshold, on velocities) -- a coordinate of v (else q) above the threshold -- and ``extra`` steps
    beyond. Per step ``i`` the time ``i h`` s and the velocities of ``outputs`` = (main wheels' velocity indices,
    axle joints, frame joints) into ``wheels`` (steps, 1 + wheels); before the event, every ``stride`` steps, the
    axle joints' wrenches and the frames into ``record`` (its lateral columns left). Returns (the event's step or -1,
    the last step, the samples recorded); (q, v) end at the event's state (or the last step's without one)."""
    indices, threshold, on_velocity = event
    wheel_v, axle_joints, frame_joints = outputs
    n, extra = steps
    s, nv = state, v.size
    previous = forces[3]
    whole = np.array([[0, nv]], dtype=np.int64)
    a, half, dq, predicted = np.zeros(nv), np.zeros(nv), np.zeros(nv), np.zeros(nv)
    found_q, found_v = q.copy(), v.copy()
    forward_dynamics(tree, state, gear, forces, q, v, wrench, -1.0, 0.0, whole, a)
    found, count, i = -1, 0, 0
    for i in range(n + extra):
        wheels[i, 0] = i * h
        for k in range(wheel_v.size):
            wheels[i, 1 + k] = v[wheel_v[k]]
        if found < 0:
            largest = -np.inf
            for k in range(indices.size):
                largest = max(largest, v[indices[k]] if on_velocity else q[indices[k]])
            if largest > threshold:
                found = i
                found_q[:], found_v[:] = q, v
                if extra == 0:
                    break
        if found >= 0 and i >= found + extra:
            break
        if found < 0 and i % stride == 0:
            forward_kinematics(tree, q, v, s.limi, s.omi, s.velocity)
            rnea(tree, s.limi, s.velocity, v, a, forces[1], forces[2], s.acceleration, s.f, s.bias)
            for k in range(axle_joints.size):
                record.wrench[count, k] = s.f[axle_joints[k]]
            for k in range(frame_joints.size):
                record.frames[count, k] = s.omi[frame_joints[k]]
            record.time[count] = i * h
            count += 1
        for k in range(nv):
            half[k] = v[k] + 0.5 * h * a[k]
            dq[k] = h * half[k]
        integrate(tree, q, dq, q)
        previous[:] = a
        for k in range(nv):
            predicted[k] = half[k] + 0.5 * h * a[k]
        forward_dynamics(tree, state, gear, forces, q, predicted, wrench, h, 0.5 * h, whole, a)
        for k in range(nv):
            v[k] = half[k] + 0.5 * h * a[k]
    if found >= 0:
        q[:], v[:] = found_q, found_v
    return found, i, count
