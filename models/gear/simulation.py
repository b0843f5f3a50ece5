"""Base-model touchdown simulation: scenario -> true motion and axle loads (paper sec. 3)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from models.flight_data.parameters import G0
from models.gear.controllers import AirframeController, LiftSchedule
from models.gear.definition import GearDefinition, load_gear_definition
from models.gear.dynamics import DEFAULT_TIME_STEP, INTEGRATOR, GearDynamics, integrate
from models.gear.gear_forces import Backend, GearForces
from models.gear.kinematics import rotation_from_euler
from models.gear.multibody import LandingGearModel, build_aircraft_model, gear_mass
from models.gear.result import MAIN_GEAR_POSITIONS, TouchdownSimulation
from models.gear.runway import Runway
from models.gear.scenario import LandingScenario

#: default sample rate of the recorded histories, Hz
DEFAULT_OUTPUT_RATE = 1250.0


def extended_stroke(gear_forces: GearForces, name: str) -> float:
    """Stroke of a fully extended strut hanging in the air (gas preload + unsprung weight on the stop), m."""
    sa = gear_forces.shock_absorbers[name]
    unsprung_weight = gear_mass(gear_forces.gear_model.gear_parameters[name]) * G0
    return -(sa.spring_force(0.0) + unsprung_weight) / sa.parameters.stop_stiffness


def initial_state(
    gear_model: LandingGearModel, gear_forces: GearForces, scenario: LandingScenario
) -> tuple[np.ndarray, np.ndarray]:
    """(q0, v0): attitude and approach speeds of ``scenario``, struts extended, wheels at rest.

    The lowest main-gear tyre is ``initial_height`` above the runway; the main gears reach
    ``touchdown_distance`` about when they touch (straight flight path).
    """
    model, data = gear_model.model, gear_model.data
    rotation = rotation_from_euler(scenario.roll, scenario.pitch, scenario.yaw)
    q = pin.neutral(model)
    q[3:7] = pin.Quaternion(rotation).coeffs()
    for name, index in gear_model.gears.items():
        q[index.strut_q] = extended_stroke(gear_forces, name)
    pin.forwardKinematics(model, data, q)
    main = [
        (j, gear_model.gear_parameters[n].tyre.unloaded_radius)
        for n, _, j in gear_model.wheels
        if n in MAIN_GEAR_POSITIONS
    ]
    bottoms = np.array([data.oMi[j].translation - radius * np.array([0.0, 0.0, 1.0]) for j, radius in main])
    fall_time = scenario.initial_height / max(scenario.sink_speed, 1e-3)
    q[0] = scenario.touchdown_distance - scenario.groundspeed * fall_time - bottoms[:, 0].mean()
    q[1] = scenario.lateral_speed * fall_time - bottoms[:, 1].mean()
    ground = gear_forces.runway.elevation(q[0] + bottoms[:, 0], q[1] + bottoms[:, 1])
    q[2] = scenario.initial_height - np.min(bottoms[:, 2] - ground)
    v = np.zeros(model.nv)
    v[:3] = rotation.T @ np.array([scenario.groundspeed, -scenario.lateral_speed, -scenario.sink_speed])
    return q, v


class AircraftBaseForces:
    """Controllers and lift on the free-flyer, with first main-gear contact detection."""

    def __init__(self, gear_model: LandingGearModel, gear_forces: GearForces, controller: AirframeController):
        self.controller = controller
        self.contact_time: float | None = None
        self._rotation = gear_model.data.oMi[gear_model.base_joint].rotation
        self._gear_forces = gear_forces
        self._main_wheels = [i for i, (n, _, _) in enumerate(gear_model.wheels) if n in MAIN_GEAR_POSITIONS]

    def __call__(self, tau: np.ndarray, q: np.ndarray, v: np.ndarray, time: float) -> None:
        self.detect_contact(time)
        tau[:6] = self.controller.base_wrench(self._rotation, v[:6], time, self.contact_time)

    def detect_contact(self, time: float) -> None:
        """Record the first time a main-gear tyre carries load; runs at every evaluation after the gear
        forces, so the controllers switch to the ground laws in the step of first contact."""
        if self.contact_time is None and np.any(self._gear_forces.normal_force[self._main_wheels] > 0.0):
            self.contact_time = time


def build_touchdown(
    scenario: LandingScenario, definition: GearDefinition, backend: Backend = "numba"
) -> tuple[LandingGearModel, GearForces, AircraftBaseForces, np.ndarray, np.ndarray]:
    """Model, gear forces and base forces of one scenario (returned for reuse and tests)."""
    gear_model = build_aircraft_model(definition, scenario.mass, scenario.cg_mac)
    gear_forces = GearForces(gear_model, Runway.from_spec(scenario.runway), scenario.ambient_temperature, backend)
    inertia = np.diag(gear_model.model.inertias[gear_model.base_joint].inertia)
    lift = LiftSchedule(
        scenario.mass * G0,
        scenario.lift_ratio_initial,
        scenario.lift_ratio_final,
        scenario.lift_dump_delay,
        scenario.lift_dump_duration,
    )
    q0, v0 = initial_state(gear_model, gear_forces, scenario)
    rotation = rotation_from_euler(scenario.roll, scenario.pitch, scenario.yaw)
    target_velocity = np.array([scenario.groundspeed, -scenario.lateral_speed, -scenario.sink_speed])
    controller = AirframeController(definition.controller, scenario.mass, inertia, rotation, target_velocity, lift)
    base_forces = AircraftBaseForces(gear_model, gear_forces, controller)
    return gear_model, gear_forces, base_forces, q0, v0


def simulate_touchdown(
    scenario: LandingScenario,
    definition: GearDefinition | None = None,
    *,
    time_step: float | None = None,
    output_rate: float | None = DEFAULT_OUTPUT_RATE,
    backend: Backend = "numba",
) -> TouchdownSimulation:
    """Simulate one touchdown of ``scenario`` for ``scenario.duration`` s.

    States and axle loads (``rnea``) are recorded every ``1 / output_rate`` s (default 1250 Hz, every
    step at the default 0.8 ms; rounded to whole integration steps; None: every step). Velocity Verlet
    (:mod:`models.gear.dynamics`, where the step is justified). ``backend`` selects the gear-force
    implementation (:class:`GearForces`).
    """
    definition = definition or load_gear_definition()
    h = time_step or DEFAULT_TIME_STEP
    gear_model, gear_forces, base_forces, q0, v0 = build_touchdown(scenario, definition, backend)
    dynamics = GearDynamics(gear_forces, base_forces)
    steps = int(round(scenario.duration / h))
    stride = 1 if output_rate is None else max(1, int(round(1.0 / (output_rate * h))))
    n = steps // stride + 1
    states = np.empty((n, gear_model.model.nq))
    velocities = np.empty((n, gear_model.model.nv))
    accelerations = np.empty((n, gear_model.model.nv))
    normal_forces = np.empty((n, len(gear_model.wheels)))
    axles = [gear_model.gears[pos].axle_joint for pos in MAIN_GEAR_POSITIONS]
    axle_loads = np.empty((len(axles), n, 6))

    def record(i: int, t: float, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> None:
        if i % stride:
            return
        k = i // stride
        states[k], velocities[k], accelerations[k] = q, v, a
        normal_forces[k] = gear_forces.normal_force
        axle_loads[:, k] = -dynamics.joint_wrenches(q, v, a, axles)  # load of the wheels on the gear

    integrate(dynamics, q0, v0, scenario.duration, h, record)
    loads = dict(zip(MAIN_GEAR_POSITIONS, axle_loads))
    result = _result(
        gear_model,
        definition,
        scenario,
        h * stride,
        states,
        velocities,
        accelerations,
        normal_forces,
        loads,
        base_forces.contact_time,
    )
    result.info.update(integrator=INTEGRATOR, time_step=h, output_interval=h * stride, backend=backend)
    return result


def _result(
    gear_model: LandingGearModel,
    definition: GearDefinition,
    scenario: LandingScenario,
    h: float,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    normal_forces: np.ndarray,
    axle_loads: dict[str, np.ndarray],
    contact_time: float | None,
) -> TouchdownSimulation:
    """Pack the recorded histories (n, ...), one sample every ``h`` s, into the result contract."""
    n = q.shape[0]
    omega = v[:, 3:6]
    gears = gear_model.gears
    return TouchdownSimulation(
        time=np.arange(n) * h,
        cg_position=q[:, :3].copy(),
        attitude=q[:, 3:7].copy(),
        velocity=v[:, :3].copy(),
        angular_velocity=omega.copy(),
        acceleration=a[:, :3] + np.cross(omega, v[:, :3]),
        angular_acceleration=a[:, 3:6].copy(),
        strut_stroke={pos: q[:, gears[pos].strut_q].copy() for pos in MAIN_GEAR_POSITIONS},
        wheel_speed={
            (pos, k + 1): v[:, wheel].copy()
            for pos in MAIN_GEAR_POSITIONS
            for k, wheel in enumerate(gears[pos].wheel_v)
        },
        tyre_vertical_force={
            (name, k): normal_forces[:, i]
            for i, (name, k, _) in enumerate(gear_model.wheels)
            if name in MAIN_GEAR_POSITIONS
        },
        axle_load=axle_loads,
        first_contact_time=float("nan") if contact_time is None else contact_time,
        model_version=definition.version,
        info={"runway": scenario.runway},
        nose_strut_stroke=q[:, gears["NLG"].strut_q].copy(),
    )
