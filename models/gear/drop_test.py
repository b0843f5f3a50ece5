"""Drop test of one gear (CS 25.723 style): carriage mass on a vertical slide, lift = weight.

The carriage carries the gear's share of the landing weight; an upward force ``lift_ratio``
times the total dropped weight stands in for wing lift, so the energy to absorb is the
kinetic energy ``m v^2 / 2`` (plus ``(1 - lift_ratio) m g`` times the travel).
Shock-absorber efficiency ``eta = integral(F_SA ds) / (max F_SA * max s)`` up to maximum stroke.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from models.flight_data.parameters import G0
from models.gear.definition import GearParameters
from models.gear.dynamics import DEFAULT_TIME_STEP, GearDynamics, integrate
from models.gear.gear_forces import GearForces
from models.gear.multibody import build_drop_rig_model, gear_mass
from models.gear.runway import Runway
from models.gear.simulation import extended_stroke


@dataclass
class DropTestResult:
    """Time histories of a drop test, SI; energies in J."""

    time: np.ndarray
    carriage_height: np.ndarray  # m, trunnion above the runway
    stroke: np.ndarray  # m
    strut_force: np.ndarray  # N, F_SA (eq. 9), > 0 resisting compression
    tyre_deflection: np.ndarray  # m, mean of the two tyres
    vertical_ground_load: np.ndarray  # N, both tyres
    dropped_mass: float  # kg

    def _to_max_stroke(self) -> slice:
        return slice(0, int(np.argmax(self.stroke)) + 1)

    @property
    def strut_energy(self) -> float:
        """Energy taken by the shock absorber up to maximum stroke, J."""
        k = self._to_max_stroke()
        return float(np.trapezoid(self.strut_force[k], self.stroke[k]))

    @property
    def shock_absorber_efficiency(self) -> float:
        """``integral(F_SA ds) / (max F_SA max s)`` up to maximum stroke."""
        k = self._to_max_stroke()
        return self.strut_energy / float(self.strut_force[k].max() * self.stroke[k].max())


class _DropRigLift:
    def __init__(self, force: float):
        self.force = force

    def __call__(self, tau: np.ndarray, q: np.ndarray, v: np.ndarray, time: float) -> None:
        tau[0] = self.force


def simulate_drop_test(
    gear: GearParameters,
    dropped_mass: float,
    sink_speed: float = 3.05,
    *,
    lift_ratio: float = 1.0,
    ambient_temperature: float = 288.15,
    duration: float = 0.6,
    time_step: float | None = None,
) -> DropTestResult:
    """Drop ``gear`` with ``dropped_mass`` kg (incl. the gear) at ``sink_speed`` m/s onto an even runway."""
    h = time_step or DEFAULT_TIME_STEP
    carriage_mass = dropped_mass - gear_mass(gear)
    gear_model = build_drop_rig_model(gear, carriage_mass)
    forces = GearForces(gear_model, Runway.even(), ambient_temperature)
    index = gear_model.gears[gear.name]
    dynamics = GearDynamics(forces, _DropRigLift(lift_ratio * dropped_mass * G0))

    q = pin.neutral(gear_model.model)
    q[index.strut_q] = extended_stroke(forces, gear.name)
    pin.forwardKinematics(gear_model.model, gear_model.data, q)
    wheel_centre = gear_model.data.oMi[index.wheel_joints[0]].translation[2]
    q[0] = 1e-3 - (wheel_centre - gear.tyre.unloaded_radius)
    v = np.zeros(gear_model.model.nv)
    v[0] = -sink_speed

    n = int(round(duration / h)) + 1
    record = {k: np.empty(n) for k in ("height", "stroke", "force", "deflection", "load")}

    def on_step(i: int, t: float, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> None:
        record["height"][i] = q[0]
        record["stroke"][i] = q[index.strut_q]
        record["force"][i] = forces.strut_force[0]
        record["deflection"][i] = forces.deflection.mean()
        record["load"][i] = forces.normal_force.sum()

    integrate(dynamics, q, v, duration, h, on_step)
    return DropTestResult(
        time=np.arange(n) * h,
        carriage_height=record["height"],
        stroke=record["stroke"],
        strut_force=record["force"],
        tyre_deflection=record["deflection"],
        vertical_ground_load=record["load"],
        dropped_mass=dropped_mass,
    )
