"""Equations of motion and the integrator: ``ddq = aba(q, v, tau(q, v, t), fext(q, v))``.

``GearDynamics`` composes a :class:`GearForces` (gear subsystem) with a base-force callback
(airframe controllers and lift, or a drop-rig lift). ``integrate`` steps it on the
configuration manifold (``pinocchio.integrate``) with velocity Verlet, one force evaluation per
step; the forces that depend on velocity (dampers, orifices, friction, slip) are evaluated at the
predicted velocity ``v + h a`` (second order for them too).

Choice, from the convergence study (tests/models/gear/test_physics.py, bench/synth.py): v1.2's
semi-implicit Euler at 0.4 ms is first order, its spin-up and spring-back peaks 0.5-0.95 % off a
run at a 1/64 step (0.2 ms: 0.45 %), and it diverged at 1 ms. Velocity Verlet at the default
0.8 ms, with the strut damping linearly implicit (:meth:`GearForces.implicit_strut_damping`), keeps
every peak of the twelve bench scenarios (3 s: level, limit, one-gear, crab, drift, rebound, rough
runway) within 0.35 % of a run at 25 us with half the force evaluations (1 ms: within 0.5 %).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np
import pinocchio as pin

from models.gear.gear_forces import GearForces
from models.gear.kernels import spatial_array

#: default time step, s (velocity Verlet; see the module docstring)
DEFAULT_TIME_STEP = 8.0e-4
#: name of the integration scheme, recorded with results
INTEGRATOR = "velocity_verlet"


class BaseForces(Protocol):
    """Generalized force on the base coordinates at (q, v, t), written into ``tau``."""

    def __call__(self, tau: np.ndarray, q: np.ndarray, v: np.ndarray, time: float, /) -> None: ...


class GearDynamics:
    """Forward dynamics of a :class:`LandingGearModel` under gear, contact and base forces."""

    def __init__(self, gear_forces: GearForces, base_forces: BaseForces):
        self.gear_forces = gear_forces
        self.base_forces = base_forces
        self.model = gear_forces.gear_model.model
        self.data = gear_forces.gear_model.data
        self._joint_wrenches = spatial_array(self.data.f, self.model.njoints)  # aliases data.f

    def acceleration(self, q: np.ndarray, v: np.ndarray, time: float) -> np.ndarray:
        """Generalized acceleration (nv,) at (q, v, t); a fresh array."""
        tau, fext = self.gear_forces.evaluate(q, v)
        self.base_forces(tau, q, v, time)
        return pin.aba(self.model, self.data, q, v, tau, fext).copy()

    def joint_wrenches(self, q: np.ndarray, v: np.ndarray, a: np.ndarray, joints: list[int]) -> np.ndarray:
        """Wrenches (len(joints), 6) the parents transmit to the subtrees of ``joints``, each in
        its joint frame (``rnea``), [force, moment] in N and N m.

        Uses the contact wrenches of the last :meth:`acceleration` call, so call it right after
        the evaluation at the same state.
        """
        pin.rnea(self.model, self.data, q, v, a, self.gear_forces.fext)
        return self._joint_wrenches[joints]


StepCallback = Callable[[int, float, np.ndarray, np.ndarray, np.ndarray], None]


def integrate(
    dynamics: GearDynamics,
    q0: np.ndarray,
    v0: np.ndarray,
    duration: float,
    time_step: float,
    on_step: StepCallback,
) -> tuple[np.ndarray, np.ndarray]:
    """Integrate from (q0, v0) over ``duration`` s with velocity Verlet; returns the final (q, v).

    Per step ``h``: ``v' = v + h/2 a``, ``q+ = q (+) h v'``, ``a+ = a(q+, v' + h/2 a)`` (the velocity
    predicted to first order, for the velocity-dependent forces), ``v+ = v' + h/2 a+``.
    The strut damping is linearly implicit (:meth:`GearForces.implicit_strut_damping`).
    ``on_step(i, t, q, v, a)`` runs right after the evaluation at step ``i`` (state and acceleration at
    ``t``; the gear-force buffers then hold that evaluation, at ``q`` and the predicted velocity, which
    differs from ``v`` by O(h^2): call ``rnea`` there). The tyre relaxation states advance once per step,
    in that evaluation (:meth:`GearForces.advance`).
    """
    h = time_step
    model, forces = dynamics.model, dynamics.gear_forces
    q, v = q0.copy(), v0.copy()
    steps = int(round(duration / h))
    a = dynamics.acceleration(q, v, 0.0)
    on_step(0, 0.0, q, v, a)
    forces.implicit_strut_damping(h)
    try:
        for i in range(1, steps + 1):
            half = v + 0.5 * h * a
            q = pin.integrate(model, q, h * half)
            forces.advance(h)  # tyre relaxation states from t - h to t, in this evaluation
            forces.previous_acceleration[:] = a
            a = dynamics.acceleration(q, half + 0.5 * h * a, i * h)
            v = half + 0.5 * h * a
            on_step(i, i * h, q, v, a)
    finally:
        forces.implicit_strut_damping(0.0)
    return q, v
