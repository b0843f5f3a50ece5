"""Gear force evaluation ``(q, v) -> (tau, fext)``: strut, flexibility, tyres, runway contact.

This is the gear subsystem without the airframe controllers, reusable with a prescribed
airframe trajectory (loads observer). :meth:`GearForces.evaluate`
runs ``forwardKinematics`` itself and writes into preallocated ``tau`` and ``fext``.

Contact geometry per wheel (world W): spin axis ``a``, local ground normal ``n`` from the runway
slope, heading ``e_x = a x n / |a x n|``, ``e_y = n x e_x``; the wheel-plane direction nearest to
``n`` is ``d``; loaded radius ``r = n.(c - g) / (n.d)`` for centre ``c`` and ground point ``g``
below it; deflection ``R0 - r``; contact point ``c - r d``.
"""

from __future__ import annotations

import functools
from typing import Literal

import numpy as np
import pinocchio as pin

from models.gear import kernels
from models.gear.definition import FlexibilityParameters, ShockAbsorberParameters
from models.gear.flexibility import Flexibility
from models.gear.multibody import LandingGearModel
from models.gear.runway import Runway
from models.gear.shock_absorber import ShockAbsorber
from models.gear.tyre import TyreArrays, fiala_forces, friction_limit, rolling_resistance_moment, vertical_force

#: below this forward speed the slip denominators are held (low-speed regularisation), m/s
SLIP_SPEED_FLOOR = kernels.SLIP_SPEED_FLOOR

Backend = Literal["numba", "numpy"]


_NEXT, _PREVIOUS = np.array([1, 2, 0]), np.array([2, 0, 1])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of component-major vectors (3, n)."""
    return a[_NEXT] * b[_PREVIOUS] - a[_PREVIOUS] * b[_NEXT]


def _unit(a: np.ndarray) -> np.ndarray:
    """Columns of (3, n) scaled to unit length."""
    return a / np.sqrt((a * a).sum(axis=0))


def tip_mass_matrix(gear_model: LandingGearModel, name: str) -> np.ndarray:
    """Mass matrix (5, 5) of the bodies below gear ``name``'s flexibility joints in its flexibility
    coordinates, wheels free to spin (Schur complement of the wheel coordinates), from ``crba`` at rest."""
    model = gear_model.model
    index = gear_model.gears[name]
    if index.flex_v is None:
        raise ValueError(f"gear {name} is rigid: it has no flexibility coordinates")
    mass = pin.crba(model, model.createData(), pin.neutral(model))
    mass = np.triu(mass) + np.triu(mass, 1).T
    flex = np.arange(index.flex_v, index.flex_v + 5)
    wheels = np.array(index.wheel_v)
    coupling = mass[np.ix_(flex, wheels)]
    return mass[np.ix_(flex, flex)] - coupling @ np.linalg.solve(mass[np.ix_(wheels, wheels)], coupling.T)


@functools.lru_cache(maxsize=64)
def _shock_absorber(parameters: ShockAbsorberParameters, temperature: float) -> ShockAbsorber:
    """The (read-only) :class:`ShockAbsorber` of ``parameters`` at ``temperature`` K, built once: its gas-spring
    tables cost ~1 ms a gear, and the observer builds a ``GearForces`` per landing (speed)."""
    return ShockAbsorber(parameters, temperature)


def _flexibility(p: FlexibilityParameters, extended_length: float, stroke: float, tip_mass: np.ndarray) -> Flexibility:
    """The (read-only) :class:`Flexibility` of these arguments, built once (its modal damping solves 25 eigenproblems,
    ~2 ms a gear)."""
    return _cached_flexibility(p, extended_length, stroke, tip_mass.tobytes())


@functools.lru_cache(maxsize=64)
def _cached_flexibility(
    p: FlexibilityParameters, extended_length: float, stroke: float, tip_mass: bytes
) -> Flexibility:
    return Flexibility(p, extended_length, stroke, np.frombuffer(tip_mass).reshape(5, 5))


class GearForces:
    """Generalized gear forces and tyre contact wrenches of a :class:`LandingGearModel`.

    ``backend="numba"`` (default) evaluates everything after ``forwardKinematics`` in one compiled
    kernel (:mod:`models.gear.kernels`); ``"numpy"`` runs the vectorised reference implementation
    (same equations, ~100x the call overhead), kept as the test oracle and the benchmark baseline.
    """

    def __init__(
        self, gear_model: LandingGearModel, runway: Runway, ambient_temperature: float, backend: Backend = "numba"
    ):
        self.gear_model = gear_model
        self.backend = backend
        model, data = gear_model.model, gear_model.data
        self.runway = runway
        params = gear_model.gear_parameters
        self.shock_absorbers = {n: _shock_absorber(p.shock_absorber, ambient_temperature) for n, p in params.items()}
        self.flexibilities = {
            n: _flexibility(p.flexibility, p.extended_length, p.shock_absorber.stroke, tip_mass_matrix(gear_model, n))
            for n, p in params.items()
            if p.flexibility is not None
        }
        wheels = gear_model.wheels
        self.wheel_joints = [j for _, _, j in wheels]
        self.tyres = TyreArrays.stack([params[name].tyre for name, _, _ in wheels])
        #: wheel indices (into the per-wheel arrays) of each gear
        self.gear_wheels = {n: [i for i, w in enumerate(wheels) if w[0] == n] for n in params}
        # views into pinocchio data, valid for the lifetime of ``data``
        self._translation = [data.oMi[j].translation for j in self.wheel_joints]
        self._rotation = [data.oMi[j].rotation for j in self.wheel_joints]
        self._velocity = [data.v[j].vector for j in self.wheel_joints]
        self.fext = pin.StdVec_Force()
        for _ in range(model.njoints):
            self.fext.append(pin.Force.Zero())
        self._wheel_wrench = [self.fext[j].vector for j in self.wheel_joints]
        self.tau = np.zeros(model.nv)
        #: per gear (gear order): strut force F_SA N and dF_SA/dv N s/m of the last evaluation
        self.strut_out = np.zeros((len(gear_model.gears), 2))
        self.strut_force = self.strut_out[:, 0]
        #: h/2 of the integrator's linearly implicit strut damping (0: off), and the acceleration it uses
        self.implicit_half_step = 0.0
        self.previous_acceleration = np.zeros(model.nv)
        self._armature = model.armature  # a view: written only while the implicit strut damping is on
        n = len(wheels)
        self._centre = np.zeros((3, n))
        self._rot = np.zeros((n, 3, 3))
        self._vel_local = np.zeros((6, n))
        self._up = np.tile([[0.0], [0.0], [1.0]], (1, n))
        self._lever = np.zeros((3, n))
        self._contact_frame = np.zeros((3, 3, n))  # heading, lateral, normal (W)
        # last evaluation, per wheel, W frame, component-major (3, n)
        #: tyre relaxation: lagged Fx/Fz, Fy/Fz and Mz/Fz per wheel, advanced by :meth:`advance`
        self.force_lag = np.zeros((3, n))
        self._lag_input = np.zeros((3, n))  # steady Fiala Fx/Fz, Fy/Fz, Mz/Fz at the last advance
        self._pending_step = -1.0  # < 0: relaxation off (steady tyre) until the first advance
        self._wheel_out = np.zeros((kernels.WHEEL_OUT_ROWS, n))
        self.contact_point = self._wheel_out[0:3]
        self.contact_force = self._wheel_out[3:6]
        self.contact_moment = self._wheel_out[6:9]
        self.normal_force = self._wheel_out[9]
        self.deflection = self._wheel_out[10]
        self.slip_ratio = self._wheel_out[11]
        self.slip_angle = self._wheel_out[12]
        self._pack_kernel_arguments()

    def _pack_kernel_arguments(self) -> None:
        """Parameters and tables as the flat arrays of :mod:`models.gear.kernels`; aliases of the Pinocchio data."""
        gm = self.gear_model
        model, data = gm.model, gm.data
        names = list(gm.gears)
        self._placements = kernels.se3_array(data.oMi, model.njoints)
        self._velocities = kernels.spatial_array(data.v, model.njoints)
        #: (joints, 6) array aliasing :attr:`fext`
        self.fext_array = kernels.spatial_array(self.fext, model.njoints)
        self._wheel_joint = np.array(self.wheel_joints, dtype=np.int64)
        self._wheel_gear = np.array([names.index(name) for name, _, _ in gm.wheels], dtype=np.int64)
        self._wheel_params = np.array(
            [[getattr(self.tyres, c)[i] for c in kernels.TYRE_COLUMNS] for i in range(len(gm.wheels))]
        )
        self._gear_index = np.array(
            [
                [
                    g.strut_q,
                    g.strut_v,
                    -1 if g.flex_q is None else g.flex_q,
                    -1 if g.flex_v is None else g.flex_v,
                    g.axle_joint,
                ]
                for g in gm.gears.values()
            ],
            dtype=np.int64,
        )
        flex_shape = next(iter(self.flexibilities.values()))._table.shape if self.flexibilities else (2, 5, 10)
        self._flex_table = np.zeros((len(names),) + flex_shape)
        rows = []
        for k, name in enumerate(names):
            sa, p = self.shock_absorbers[name], self.shock_absorbers[name].parameters
            flex = self.flexibilities.get(name)
            if flex is not None:
                self._flex_table[k] = flex._table
            rows.append(
                [
                    p.stroke,
                    sa._spacing,
                    p.bearing_friction,
                    p.bearing_separation_extended,
                    p.sliding_length_extended,
                    p.friction_velocity_scale,
                    p.stop_stiffness,
                    p.stop_damping,
                    flex._spacing if flex is not None else 1.0,
                    float(sa.damping_exponent),
                ]
            )
        self._gear_params = np.array(rows)
        self._spring = np.array([self.shock_absorbers[n].spring_force_table for n in names])
        self._compression = np.array([self.shock_absorbers[n].compression_coefficient for n in names])
        self._recoil = np.array([self.shock_absorbers[n].recoil_coefficient for n in names])
        runway = self.runway
        self._runway = (
            np.zeros((3, 0))
            if runway.is_even
            else np.array([runway.distance, runway.elevation_profile, runway._node_slope], dtype=float)
        )
        #: everything :func:`models.gear.kernels.gear_forces` takes but the state, placements and velocities
        self.arrays = kernels.GearArrays(
            self._wheel_joint, self._wheel_params, self._runway, self.force_lag, self._lag_input, self._wheel_out,
            self._gear_index, self._gear_params, self._spring, self._compression, self._recoil, self._flex_table,
            self._wheel_gear, self.strut_out,
        )  # fmt: skip

    def _read_wheel_kinematics(self) -> None:
        for i in range(len(self.wheel_joints)):
            self._centre[:, i] = self._translation[i]
            self._rot[i] = self._rotation[i]
            self._vel_local[:, i] = self._velocity[i]

    def _ground(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Runway elevation (n,) and unit normal (3, n) below the wheel centres at distances ``x``."""
        elevation, slope_x = self.runway.surface(x)
        if self.runway.is_even:
            return elevation, self._up
        return elevation, np.array([-slope_x, np.zeros_like(slope_x), np.ones_like(slope_x)]) / np.sqrt(
            1.0 + slope_x * slope_x
        )

    def _tyre_contact(self) -> None:
        """Tyre forces and moments in W at the contact points from the current wheel kinematics."""
        c, t, frame = self._centre, self.tyres, self._contact_frame
        axis = self._rot[:, :, 1].T
        centre_velocity = np.einsum("nij,jn->in", self._rot, self._vel_local[:3])
        spin_rate = self._vel_local[4]  # absolute angular velocity about the spin axis (local y)
        rates = np.einsum("nij,jn->in", self._rot, self._vel_local[3:]) - spin_rate * axis  # W, spin removed
        elevation, normal = self._ground(c[0])
        frame[2] = normal
        frame[0] = _unit(_cross(axis, normal))  # heading
        frame[1] = _cross(normal, frame[0])  # lateral
        radial = _unit(normal - (normal * axis).sum(axis=0) * axis)
        cos_radial = (normal * radial).sum(axis=0)
        loaded_radius = normal[2] * (c[2] - elevation) / cos_radial
        deflection = t.unloaded_radius - loaded_radius
        self._lever = -loaded_radius * radial
        contact_velocity = centre_velocity + _cross(rates, self._lever)  # of the contact point, without spin
        vx, vy, _ = np.einsum("kin,in->kn", frame, contact_velocity)
        vn = (normal * centre_velocity).sum(axis=0)
        fz = vertical_force(t, deflection, -vn / cos_radial)

        speed = np.maximum(np.abs(vx), SLIP_SPEED_FLOOR)
        kappa = (spin_rate * (t.unloaded_radius - np.maximum(deflection, 0.0) / 3.0) - vx) / speed
        alpha = np.arctan(vy / speed)
        fx, fy, mz = fiala_forces(t, fz, kappa, alpha)
        loaded = fz > 0.0
        camber = np.arcsin(np.clip((normal * axis).sum(axis=0), -1.0, 1.0))
        rolling = np.minimum(1.0, np.abs(vx) / SLIP_SPEED_FLOOR)
        fy = fy - np.where(loaded, t.camber_stiffness * camber * rolling, 0.0)  # camber thrust toward the lean
        # Mz lags with the lateral relaxation length (Pacejka 2012 sec. 7.2: both from the lagged side slip)
        lengths: tuple[np.ndarray, ...] = (
            t.longitudinal_relaxation_length,
            t.lateral_relaxation_length,
            t.lateral_relaxation_length,
        )
        if self._pending_step < 0.0:  # never advanced: steady tyre
            lengths = tuple(np.zeros_like(length) for length in lengths)
        lagged_forces = []
        for d, (steady, length) in enumerate(zip((fx, fy, mz), lengths)):
            if self._pending_step > 0.0:
                coefficient = np.where(loaded, steady / np.where(loaded, fz, 1.0), 0.0)
                tau = np.where(length > 0.0, length, 1.0) / speed
                decay = np.exp(-self._pending_step / tau)
                rate_term = (coefficient - self._lag_input[d]) * tau / self._pending_step
                relaxed = coefficient - rate_term + (self.force_lag[d] - self._lag_input[d] + rate_term) * decay
                self.force_lag[d] = np.where(loaded, np.where(length > 0.0, relaxed, self.force_lag[d]), 0.0)
                self._lag_input[d] = coefficient
            lagged_forces.append(np.where(length > 0.0, self.force_lag[d] * fz, steady))
        fx, fy, mz = lagged_forces
        horizontal = np.hypot(fx, fy)
        limit = friction_limit(t, fz, kappa, alpha)
        scale = np.where(horizontal > limit, limit / np.maximum(horizontal, 1e-300), 1.0)
        fx, fy, mz = fx * scale, fy * scale, mz * scale
        my = rolling_resistance_moment(t, fz, np.minimum(loaded_radius, t.unloaded_radius), spin_rate)

        self.contact_point[:] = c + self._lever
        self.contact_force[:] = np.einsum("kin,kn->in", frame, np.array([fx, fy, fz]))
        self.contact_moment[:] = mz * normal + my * axis
        self.normal_force[:] = fz
        self.deflection[:] = deflection
        self.slip_ratio[:] = kappa
        self.slip_angle[:] = alpha

    def advance(self, time_step: float) -> None:
        """Advance the tyre relaxation states by ``time_step`` s at the next :meth:`evaluate`.

        Relaxation length ``sigma`` (first-order lag of the tyre force, Pacejka 2012 sec. 7.2): per wheel and
        direction ``sigma / V dc/dt = c_ss - c`` for the force coefficient ``c = F / Fz`` (the aligning moment
        ``Mz / Fz`` with the lateral length, as it follows the same lagged side slip), the steady Fiala
        value ``c_ss`` taken linear between the evaluation after the previous advance and the next one (exact
        for that input, second order in the step); the lagged force ``c Fz`` is put back on the friction
        circle; an unloaded tyre relaxes to zero. Lagging the force, not the slip, keeps the state bounded
        while the tyre slides (a lagged slip winds up to -1 during spin-up and holds the drag after the wheel
        has spun up). :func:`models.gear.dynamics.integrate` calls this before the evaluation at the start of
        every step but the first; between advances the state is held. A caller that never calls
        it gets the steady (unlagged) Fiala forces."""
        self._pending_step = time_step

    def take_relaxation_step(self) -> float:
        """The ``step`` of the evaluation about to run, as :func:`models.gear.kernels.tyre_contact` takes it (s; 0:
        the relaxation states held, < 0: steady tyres), and the pending :meth:`advance` marked done."""
        step = self._pending_step
        self._pending_step = min(step, 0.0)
        return step

    def reset_tyre_relaxation(self) -> None:
        """Tyre relaxation states as built (steady tyres until the next :meth:`advance`), so a new simulation
        with this object does not start with the last one's lagged tyre forces."""
        self.force_lag[:] = 0.0
        self._lag_input[:] = 0.0
        self._pending_step = -1.0

    def implicit_strut_damping(self, time_step: float) -> None:
        """Make the strut damping of the following evaluations linearly implicit for steps of ``time_step`` s
        (0: off, the model's armature cleared).

        Velocity Verlet evaluates ``a+`` at the predicted velocity ``v*``; the recoil orifice and bearing
        friction on the unsprung mass (``dF_SA/dv`` up to ~1e6 N s/m) then make a mode with ``h lambda`` > 2
        at 0.8 ms, which alternates and grows. With the trapezoidal linearisation ``F(v+) = F(v*) + dF/dv
        (v+ - v*)``, ``v+ - v* = h/2 (a+ - a)``, each strut's row of the equations of motion becomes
        ``(M + h/2 dF/dv) a+ = f(v*) + h/2 dF/dv a`` (``a`` = :attr:`previous_acceleration`, the last step's):
        an armature ``h/2 dF_SA/dv`` on the strut coordinate and a force on it, both internal to the strut
        (momentum unchanged), O(h^2) in the force, so the scheme stays second order and the mode is damped
        at any step (trapezoidal rule)."""
        self.implicit_half_step = 0.5 * time_step
        if time_step <= 0.0:
            self._armature[:] = 0.0

    @property
    def implicit(self) -> tuple[float, np.ndarray, np.ndarray]:
        """The linearly implicit strut damping as :func:`models.gear.kernels.gear_forces` takes it: (``h/2`` s, the
        model's armature (nv,), :attr:`previous_acceleration` (nv,)), the arrays aliased."""
        return self.implicit_half_step, self._armature, self.previous_acceleration

    def _apply_contact_wrenches(self) -> None:
        """Contact force and moment as a wrench about each wheel joint origin, in its local frame."""
        moment = _cross(self._lever, self.contact_force) + self.contact_moment
        local = np.einsum("nji,kjn->nki", self._rot, np.stack([self.contact_force, moment]))
        for i, wrench in enumerate(self._wheel_wrench):
            wrench[:] = local[i].ravel()

    def _rigid_axle_wrench(self, name: str) -> np.ndarray:
        """Tyre wrench of a rigid gear about its axle midpoint, axle axes, [Fx, Fy, Fz, Mx, My, Mz] (N, N m)."""
        wheels = self.gear_wheels[name]
        axle = self.gear_model.data.oMi[self.gear_model.gears[name].axle_joint]
        force = self.contact_force[:, wheels]
        lever = self.contact_point[:, wheels] - axle.translation[:, None]
        moment = _cross(lever, force) + self.contact_moment[:, wheels]
        return np.concatenate([axle.rotation.T @ force.sum(axis=1), axle.rotation.T @ moment.sum(axis=1)])

    def _gear_generalized_forces(self, q: np.ndarray, v: np.ndarray) -> None:
        """Strut force (eq. 9) and flexibility forces ``-(K u + C u')`` (eq. 11) into ``tau``.

        The bearing friction takes the axle wrench on the sliding tube: the flexibility joint forces
        ``K u + C u'`` (flexible gears) or the tyre wrench about the axle (rigid gears)."""
        for g, (name, index) in enumerate(self.gear_model.gears.items()):
            stroke, stroke_rate = q[index.strut_q], v[index.strut_v]
            if index.flex_q is None or index.flex_v is None:  # both or neither
                fx, fy, _, mx, my, _ = self._rigid_axle_wrench(name)
            else:
                k, c = self.flexibilities[name].matrices(stroke)
                joint_force = k @ q[index.flex_q : index.flex_q + 5] + c @ v[index.flex_v : index.flex_v + 5]
                self.tau[index.flex_v : index.flex_v + 5] = -joint_force
                fx, fy, mx, my = joint_force[:4]
            shock_absorber = self.shock_absorbers[name]
            force = shock_absorber.force(stroke, stroke_rate, fx, fy, mx, my)
            derivative = shock_absorber.stroke_rate_derivative(stroke, stroke_rate, fx, fy, mx, my)
            self.strut_out[g] = force, derivative
            self.tau[index.strut_v] = -force
            if self.implicit_half_step > 0.0:
                implicit_damping = self.implicit_half_step * derivative
                self._armature[index.strut_v] = implicit_damping
                self.tau[index.strut_v] += implicit_damping * self.previous_acceleration[index.strut_v]

    def evaluate(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, pin.StdVec_Force]:
        """Gear generalized forces ``tau`` (nv,) and contact wrenches ``fext`` at state (q, v).

        ``tau`` is zero on the base coordinates (the caller adds airframe forces there). The
        returned objects are reused between calls; copy them to keep values.
        """
        gm = self.gear_model
        pin.forwardKinematics(gm.model, gm.data, q, v)
        if self.backend == "numba":
            kernels.gear_forces_flat(
                q, v, self.tau, self._placements, self._velocities, self.fext_array, self.take_relaxation_step(),
                *self.arrays, self.implicit_half_step, self._armature, self.previous_acceleration,
            )  # fmt: skip
            return self.tau, self.fext
        self._read_wheel_kinematics()
        self._tyre_contact()
        self._pending_step = min(self._pending_step, 0.0)
        self._apply_contact_wrenches()
        self.tau[:] = 0.0
        self._gear_generalized_forces(q, v)
        return self.tau, self.fext
