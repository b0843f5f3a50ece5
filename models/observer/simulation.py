"""Re-simulation of one landing on the ``models.gear`` multibody model (paper sec. 4.1, method.md sec. 3).

1. Free phase: the aircraft starts ``initial_clearance`` above the runway with the recorded attitude,
   rates and speeds at the estimated contact, struts extended and wheels at rest, and moves under the
   gear forces and the recorded pre-contact aerodynamic force until the alignment event (a main wheel
   passes ``wheel_speed_threshold``, or a strut passes the squat-switch stroke when no wheel speed is
   recorded). The recorded time of that event fixes the contact time on the record. All coordinates, by
   velocity Verlet with linearly implicit strut damping, as ``models.gear.dynamics.integrate`` (observer-1.5;
   was semi-implicit Euler), the tyre relaxation states reset at the start of each run.
2. Prescribed phase: from the event on, the airframe follows the record: attitude from the recorded
   angles, body rates and their derivatives, and the CG acceleration from the IMU specific force
   integrated (semi-implicit Euler) from the free phase's state. Only the gear coordinates are solved, by
   velocity Verlet with linearly implicit strut damping as ``models.gear.dynamics.integrate``
   (observer-1.3; at 1 ms since observer-1.4; semi-implicit Euler, first order, overstated the damage ~30 %
   against the converged base model):
   ``M_gg a_g = tau_g - (M_gb a_b + h_g - J_g^T f_ext)``, the bracket from ``rnea`` with the gear
   accelerations zero, ``M_gg`` from ``crba`` (reused while the gear coordinates, wheel angles aside, move
   less than :data:`MASS_MATRIX_TOLERANCE`). The whole step loop of a run is one compiled call
   (:func:`models.observer.kernels.prescribed_run`: ``rnea``, ``crba`` and the kinematics of
   :mod:`models.gear.tree`, tested against Pinocchio's; same results as the Python loop of observer-1.5 to
   ~1e-13 of the peaks).

Axle loads are ``-f[axle joint]`` (the joint wrench ``data.f`` of ``rnea``) at the full acceleration, as in
the base model, recorded at the output rate only.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Literal

import numpy as np
import pinocchio as pin

from models.gear import GearForces, Runway, build_aircraft_model
from models.gear.kinematics import cross, rotation_from_quaternion
from models.gear.result import MAIN_GEAR_POSITIONS
from models.gear.simulation import extended_stroke
from models.gear.tree import kinematic_tree
from models.observer import kernels
from models.observer.definition import AircraftDefinition
from models.observer.kinematics import CgVelocity, RecordedMotion, rotate, rotate_back
from models.observer.result import ObserverError, ObserverOptions

#: slip-angle step of the numerical cornering stiffness, rad
CORNERING_PERTURBATION = 1e-4
#: longest free phase before the alignment event must have happened, s
MAX_FREE_PHASE = 0.5
#: the gear block of the mass matrix is recomputed once a gear coordinate (wheel angles aside) moved this
#: far since the last ``crba``, m or rad (1 mm of stroke changes it by ~1e-3 relative)
MASS_MATRIX_TOLERANCE = 1e-3


@dataclass(frozen=True)
class AlignmentEvent:
    """The end of the free phase: a main wheel's speed (rad/s, ``"wheel_speed"``) or a main strut's stroke (m,
    ``"stroke"``) above ``threshold``."""

    quantity: Literal["wheel_speed", "stroke"]
    threshold: float


@dataclass
class LoadHistory:
    """Recorded axle loads: ``time`` (n,) simulation s, ``axle_load`` (gears, n, 6), ``body_from_axle``
    (gears, n, 3, 3); for the lateral-velocity estimate the simulated tyre side force (world y, all
    wheels) ``side_force`` (n,) N, the tyres' summed local cornering stiffness ``cornering`` (n,) N/rad
    and the recorded lateral force ``m a_y`` (world y) ``recorded_side_force`` (n,) N (NaN if not prescribed).
    """

    time: np.ndarray
    axle_load: np.ndarray
    body_from_axle: np.ndarray
    side_force: np.ndarray
    cornering: np.ndarray
    recorded_side_force: np.ndarray

    @classmethod
    def concatenate(cls, parts: list[LoadHistory], offset: float) -> LoadHistory:
        """One history of consecutive ``parts``, time shifted by ``offset`` s."""
        join = {f: np.concatenate([getattr(p, f) for p in parts], axis=-1) for f in ("side_force", "cornering")}
        return cls(
            time=np.concatenate([p.time for p in parts]) + offset,
            axle_load=np.concatenate([p.axle_load for p in parts], axis=1),
            body_from_axle=np.concatenate([p.body_from_axle for p in parts], axis=1),
            recorded_side_force=np.concatenate([p.recorded_side_force for p in parts]),
            **join,
        )


class _Recorder:
    """Up to ``capacity`` output samples of a compiled run (:attr:`recording`), ``count`` of them filled: simulation
    time s, the joint wrenches of the main gears' axle joints (N, N m, joint frames), the frames ``oMi`` (12 floats)
    of the base and the axles; the side-force terms of the lateral-velocity estimate (NaN but on trial runs)."""

    def __init__(self, capacity: int):
        self.time = np.empty(capacity)
        self.wrench = np.empty((capacity, len(MAIN_GEAR_POSITIONS), 6))
        self.frames = np.empty((capacity, 1 + len(MAIN_GEAR_POSITIONS), 12))
        self.side_force = np.full(capacity, np.nan)
        self.cornering = np.full(capacity, np.nan)
        self.recorded_side_force = np.full(capacity, np.nan)
        self.count = 0

    @property
    def recording(self) -> kernels.Recording:
        """The arrays, as :func:`kernels.prescribed_run` fills them."""
        return kernels.Recording(
            self.time, self.wrench, self.frames, self.side_force, self.cornering, self.recorded_side_force
        )

    def history(self) -> LoadHistory:
        n = self.count
        transposed = self.frames[:n, :, :9].reshape(n, -1, 3, 3)  # column-major storage: R^T per frame
        # R_base^T R_axle per gear (matmul: the einsum took ~2.4 ms on a 3 s history)
        body_from_axle = np.matmul(transposed[:, None, 0], transposed[:, 1:].swapaxes(-1, -2)).transpose(1, 0, 2, 3)
        return LoadHistory(
            self.time[:n].copy(),
            -self.wrench[:n].transpose(1, 0, 2),
            body_from_axle,
            self.side_force[:n].copy(),
            self.cornering[:n].copy(),
            self.recorded_side_force[:n].copy(),
        )


@lru_cache(maxsize=8)
def _runway(spec: str) -> Runway:
    return Runway.from_spec(spec)


def runway(options: ObserverOptions) -> Runway:
    """The runway of ``options`` (``"even"`` or a profile with its touchdown distance); ObserverError if
    the profile cannot be read or the touchdown distance is missing."""
    try:
        surface = _runway(options.runway)
    except (OSError, ValueError):
        raise ObserverError(f"runway profile {options.runway!r} not found or not a distance,elevation CSV") from None
    if not surface.is_even and not (options.touchdown_distance is not None and np.isfinite(options.touchdown_distance)):
        raise ObserverError("a runway profile needs the option touchdown_distance (m from the threshold)")
    return surface


def gear_blocks(model: pin.Model, base_joint: int) -> np.ndarray:
    """(start, size) of the velocity indices of each subtree hanging from ``base_joint`` (one per gear), (k, 2)."""
    blocks = []
    for joint in range(1, model.njoints):
        if model.parents[joint] == base_joint:
            indices = [model.joints[j].idx_v for j in model.subtrees[joint]]
            sizes = [model.joints[j].nv for j in model.subtrees[joint]]
            start, end = min(indices), max(i + n for i, n in zip(indices, sizes))
            if end - start != sum(sizes):
                raise ValueError("gear subtree velocity indices are not contiguous")
            blocks.append((start, end - start))
    if sum(n for _, n in blocks) != model.nv - 6:
        raise ValueError("gear subtrees do not cover the gear coordinates")
    return np.array(blocks, dtype=np.int64)


class ObserverModel:
    """The aircraft's multibody model for one mass and CG, built once and reused for a landing."""

    def __init__(self, aircraft: AircraftDefinition, mass: float, cg_mac: float, options: ObserverOptions):
        self.options = options
        self.gear_model = build_aircraft_model(aircraft.gear, mass, cg_mac)
        self.model, self.data = self.gear_model.model, self.gear_model.data
        self.gear_forces = GearForces(self.gear_model, runway(options), options.ambient_temperature)
        self.mass = mass
        self.base_joint = self.gear_model.base_joint
        gears = self.gear_model.gears
        self.axle_joints = np.array([gears[p].axle_joint for p in MAIN_GEAR_POSITIONS])
        self.frame_joints = np.concatenate([[self.base_joint], self.axle_joints])
        self.main_wheel_v = np.array([v for p in MAIN_GEAR_POSITIONS for v in gears[p].wheel_v])
        self.main_strut_q = np.array([gears[p].strut_q for p in MAIN_GEAR_POSITIONS])
        self.main_wheel_joints = [j for n, _, j in self.gear_model.wheels if n in MAIN_GEAR_POSITIONS]
        self.extended = {name: extended_stroke(self.gear_forces, name) for name in gears}
        self.tyre_table = kernels.tyre_table(self.gear_forces.tyres)
        wheel_q = {
            self.model.joints[j].idx_q + k for _, _, j in self.gear_model.wheels for k in range(self.model.joints[j].nq)
        }
        self.shape_q = np.array([k for k in range(7, self.model.nq) if k not in wheel_q])
        self.gear_blocks = gear_blocks(self.model, self.base_joint)
        self.tree = kinematic_tree(self.model)
        #: the compiled loops' kinematics, joint wrenches and gear mass matrix (:class:`kernels.TreeState`)
        self.tree_state = kernels.TreeState.empty(self.model.njoints, self.model.nv, self.shape_q.size)
        self.imu_offset = aircraft.imu_position - aircraft.gear.cg_from_datum(cg_mac)
        self.main_radius = aircraft.gear.main_gears[MAIN_GEAR_POSITIONS[0]].tyre.unloaded_radius

    def initial_state(
        self, quaternion: np.ndarray, angular_velocity: np.ndarray, velocity_world: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(q0, v0): attitude, rates and CG velocity given, struts extended, wheels at rest, lowest
        main tyre ``initial_clearance`` above the runway; on a profile the main wheels' mean x at the
        option's ``touchdown_distance``."""
        model, data = self.model, self.data
        q = pin.neutral(model)
        q[3:7] = quaternion
        for name, index in self.gear_model.gears.items():
            q[index.strut_q] = self.extended[name]
        pin.forwardKinematics(model, data, q)
        bottoms = np.array([data.oMi[j].translation for j in self.main_wheel_joints])
        bottoms[:, 2] -= self.main_radius
        if not self.gear_forces.runway.is_even:
            q[0] = self.options.touchdown_distance - bottoms[:, 0].mean()
        ground = self.gear_forces.runway.elevation(q[0] + bottoms[:, 0], bottoms[:, 1])
        q[2] = self.options.initial_clearance - np.min(bottoms[:, 2] - ground)
        v = np.zeros(model.nv)
        v[:3] = rotation_from_quaternion(quaternion).T @ velocity_world
        v[3:6] = angular_velocity
        return q, v

    def extended_wheel_centres(self) -> np.ndarray:
        """Main-wheel centres (k, 3), m from the CG, body axes, struts extended as the free phase starts them."""
        q, _ = self.initial_state(np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(3), np.zeros(3))
        pin.forwardKinematics(self.model, self.data, q)
        return np.array([self.data.oMi[j].translation for j in self.main_wheel_joints]) - q[:3]

    def free_phase(
        self,
        q: np.ndarray,
        v: np.ndarray,
        force_body: np.ndarray,
        event: AlignmentEvent,
        spin_up: float = 0.0,
    ) -> tuple[np.ndarray, np.ndarray, float, LoadHistory, np.ndarray]:
        """Integrate under gear forces and a constant body-axis force at the CG until the ``event``, by velocity
        Verlet with linearly implicit strut damping as :func:`models.gear.dynamics.integrate` (observer-1.5; was
        semi-implicit Euler), in one compiled call (:func:`kernels.free_run`).

        Returns the state at the event, its simulation time, the loads recorded on the way and the
        main-gear wheel speeds (steps, 1 + wheels): time s and rad/s per step, continued ``spin_up`` s
        past the event (for the alignment with the recorded spin-up).
        """
        h = self.options.time_step
        steps = int(MAX_FREE_PHASE / h)
        extra = int(round(spin_up / h))
        recorder = _Recorder(steps // self.output_stride + 2)
        wheels = np.zeros((steps + extra + 1, 1 + self.main_wheel_v.size))
        forces = self.gear_forces
        forces.reset_tyre_relaxation()  # a new run: not the last run's tyre forces (observer-1.4 kept them)
        q, v = q.copy(), v.copy()
        watched = self.main_wheel_v if event.quantity == "wheel_speed" else self.main_strut_q
        try:
            found, last, recorder.count = kernels.free_run(
                self.tree, self.tree_state, forces.arrays, self._forces(), q, v,
                np.concatenate([force_body, np.zeros(3)]), h, self.output_stride, (steps, extra),
                (watched, event.threshold, event.quantity == "wheel_speed"),
                (self.main_wheel_v, self.axle_joints, self.frame_joints), recorder.recording, wheels,
            )  # fmt: skip
        finally:
            forces.implicit_strut_damping(0.0)  # the run's implicit strut damping set the armature
        if found < 0:
            raise ObserverError(f"no main-gear contact within {MAX_FREE_PHASE} s of the estimated touchdown")
        return q, v, found * h, recorder.history(), wheels[: last + 1]

    @property
    def output_stride(self) -> int:
        """Simulation steps per output sample."""
        return max(1, int(round(1.0 / (self.options.output_rate * self.options.time_step))))

    def prescribed_phase(
        self,
        q: np.ndarray,
        v: np.ndarray,
        start: float,
        duration: float,
        motion: RecordedMotion,
        record_offset: float,
        heading_reference: float,
        velocity: CgVelocity | None = None,
        lateral: bool = False,
    ) -> LoadHistory:
        """Gear coordinates under the recorded airframe motion from simulation time ``start`` s for
        ``duration`` s; record time = simulation time + ``record_offset``. With ``velocity`` (fused
        kinematics) the CG velocity follows it, plus the lateral velocity the state (q, v) has beyond it;
        ``lateral``: a trial run of the lateral-velocity estimate, recording its side-force terms instead of the
        axle loads (NaN)."""
        h, stride = self.options.time_step, self.output_stride
        n = max(int(duration / h), 1)
        base_q, base_v, base_a, side = self.base_trajectory(
            q, v, start + record_offset + np.arange(n) * h, motion, heading_reference, velocity
        )
        recorder = _Recorder(n // stride + 1)
        forces = self.gear_forces
        try:
            recorder.count = kernels.prescribed_run(
                self.tree, self.tree_state, forces.arrays, self._forces(), q.copy(), v.copy(),
                (base_q, base_v, base_a, side), h, start, stride, lateral, self._shape(),
                (self.axle_joints, self.frame_joints, self.tyre_table, CORNERING_PERTURBATION), recorder.recording,
            )  # fmt: skip
        finally:
            forces.implicit_strut_damping(0.0)  # the run's implicit strut damping set the armature
        history = recorder.history()
        finite = np.isfinite(history.side_force) if lateral else np.isfinite(history.axle_load).all(axis=(0, 2))
        if not finite.all():
            first = history.time[~finite][0] + record_offset
            raise ObserverError(f"gear simulation diverged at {first:.2f} s (recorded motion not physical there)")
        return history

    def gear_acceleration(self, q: np.ndarray, v: np.ndarray, a: np.ndarray, reuse_mass: bool = False) -> None:
        """Gear accelerations into ``a[6:]`` at (q, v) for the free-flyer acceleration ``a[:6]`` (prescribed), the gear
        forces evaluated here as :meth:`GearForces.evaluate` would (:func:`kernels.gear_acceleration`; the gear mass
        matrix in :attr:`tree_state`, with ``reuse_mass`` the last one while the gear shape holds)."""
        forces = self.gear_forces
        step = forces.take_relaxation_step()
        kernels.gear_acceleration(
            self.tree, self.tree_state, forces.arrays, self._forces(), q, v, a, step, forces.implicit_half_step,
            self._shape(), reuse_mass,
        )  # fmt: skip

    def _forces(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(tau, fext, armature, previous acceleration) of the gear forces, as the compiled loops take them."""
        f = self.gear_forces
        return f.tau, f.fext_array, f.implicit[1], f.previous_acceleration

    def _shape(self) -> tuple[np.ndarray, float, np.ndarray]:
        """(shape coordinates, :data:`MASS_MATRIX_TOLERANCE`, gear blocks): when the compiled loops recompute M_gg."""
        return self.shape_q, MASS_MATRIX_TOLERANCE, self.gear_blocks

    def base_trajectory(
        self,
        q: np.ndarray,
        v: np.ndarray,
        t: np.ndarray,
        motion: RecordedMotion,
        heading_reference: float,
        velocity_estimate: CgVelocity | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Free-flyer (q, v, a) per step at record instants ``t`` (uniform step), starting from the state
        (q, v), and the recorded lateral force ``m a_y`` (world y, N) per step.

        Attitude and rates come from the record. The CG velocity integrates the recorded CG acceleration
        (semi-implicit Euler) from the current velocity (paper), or follows ``velocity_estimate`` shifted
        to the current velocity's lateral component (fused); the position integrates the velocity from
        the current position.
        """
        h = float(t[1] - t[0]) if t.size > 1 else self.options.time_step
        quaternion, rotation, omega, alpha, accel_body = motion.samples(t, heading_reference)
        accel_world = rotate(rotation, accel_body)
        velocity0 = rotation_from_quaternion(q[3:7]) @ v[:3]
        if velocity_estimate is None:
            velocity = velocity0 + h * np.concatenate([np.zeros((1, 3)), np.cumsum(accel_world[:-1], axis=0)])
        else:
            velocity = velocity_estimate.at(t)
            velocity[:, 1] += velocity0[1] - velocity[0, 1]
        position = q[:3] + h * np.cumsum(velocity, axis=0) - h * velocity[0]
        velocity_body = rotate_back(rotation, velocity)
        base_q = np.concatenate([position, quaternion], axis=1)
        base_v = np.concatenate([velocity_body, omega], axis=1)
        base_a = np.concatenate([accel_body - cross(omega, velocity_body), alpha], axis=1)
        return base_q, base_v, base_a, self.mass * accel_world[:, 1]
