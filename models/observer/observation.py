"""``observe(flight, aircraft, options)``: axle loads of each main gear for every landing in a QAR record.

Reads only the QAR channels of ``flight`` (``models.observer.channels``); per landing cycle
(``models.observer.landings``) it re-simulates the touchdown with the free and prescribed phases of
``models.observer.simulation``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from models.flight_data import FlightData
from models.flight_data import parameters as names
from models.flight_data.parameters import G0
from models.flight_data.quality import PLAUSIBLE_RANGES
from models.gear.kinematics import rotation_from_quaternion
from models.gear.result import MAIN_GEAR_POSITIONS
from models.observer.channels import MOTION_CHANNELS, FlightChannels, Series, read_channels
from models.observer.definition import AircraftDefinition
from models.observer.kinematics import CgVelocity, RecordedMotion, low_pass, radio_altitude_contact, rotate
from models.observer.landings import LandingCycle, landing_cycles
from models.observer.result import (
    OBSERVER_VERSION,
    GearLoads,
    ObservedLanding,
    ObservedLoads,
    ObserverError,
    ObserverOptions,
    load_peaks,
)
from models.observer.simulation import AlignmentEvent, LoadHistory, ObserverModel
from models.synth.kinematics import GRAVITY_WORLD
from models.synth.sensors import radio_altimeter_zero_height

#: recorded wheel-speed crossings are searched from this long before the first weight-on-wheels, s
SPIN_UP_SEARCH = 1.5
#: first contact guessed this long before the recorded alignment event, s (refined once from the free phase)
CONTACT_LEAD = 0.03
#: lateral-velocity estimate: side forces compared from/to this long after contact, s (lateral control faded);
#: observer-1.5 to 1.0 s (was 0.6): the fit averages over more of the aliased gear sway and recorder noise
#: (12 worst-case scenarios: 20 Hz Fy impact P95 31.6 -> 13.1 %, 50 Hz white noise 14.6 -> 11.1 %, ideal
#: 5.7 -> 3.6 %; to 1.2 s, Fx at 200 Hz degraded, 1.5 s broke rebounds)
SIDE_FORCE_WINDOW = (0.3, 1.0)
#: lateral-velocity estimate: Newton iterations (trial runs) at most, and the correction that ends them, m/s
#: (observer-1.5: 3 and 0.05, were 2 and 0.01: the second correction is up to 0.8 m/s on side loads, whose Fx
#: impact P95 the 1.0 s window raised 1.77 -> 2.27 % with two runs, 1.47 % with a third; 8 side-load scenarios)
SIDE_FORCE_ITERATIONS = 3
SIDE_FORCE_TOLERANCE = 0.05
#: lateral-velocity estimate: simulated and recorded side force both low-passed at this frequency before they are
#: compared, Hz (observer-1.6): the crab is a slow quantity, while the gear sway (10-20 Hz) in the point-sampled
#: lateral acceleration aliases at 20 Hz (52 scenarios, 20 Hz: crab error P95 0.27 -> 0.14 m/s, Fy impact P95
#: 13.7 -> 10.0 %, Mz 10.5 -> 7.5 %; 50 Hz white noise Fy 6.8 -> 4.5 %, Mz 6.2 -> 4.3 %; 3 Hz: 20 Hz Fy 9.6 %,
#: Mz 8.4 %)
SIDE_FORCE_CUTOFF = 2.0
#: spin-up alignment: simulated wheel speeds kept this long past the threshold event, s; contact searched
#: within this shift of the threshold-based estimate, s; passes (free phase from the new contact) at most
SPIN_UP_HISTORY = 0.15
SPIN_UP_SEARCH_SHIFT = 0.05
ALIGNMENT_PASSES = 3
#: lateral velocity (m/s) beyond which the spin-up alignment is repeated with it
REALIGN_LATERAL_VELOCITY = 0.1
#: simulated past the last weight-on-wheels sample of a cycle followed by flight, s
LIFT_OFF_MARGIN = 0.3
#: fused kinematics: recorded approach included in the velocity fit, s before contact
APPROACH_BASELINE = 2.0
#: the pre-contact aerodynamic force is taken this long before the estimated contact, s
AERODYNAMIC_LEAD = 0.02


def spin_up_contact_time(recorded: list[tuple[Series, int]], simulated: np.ndarray, guess: float) -> float:
    """Contact time on the record, s, that best lays the simulated spin-up over the recorded wheel speeds.

    ``recorded``: (wheel-speed series, index of the simulated main wheel); ``simulated`` (steps, 1 + wheels)
    simulation time from contact and wheel speeds; ``guess`` s. Least squares over the recorded samples
    from :data:`SPIN_UP_SEARCH_SHIFT` before ``guess`` to the end of the simulated history, with contact
    times on a 0.25 ms grid within +- that shift; wheels the simulation did not spin up are left out
    (their gear touches later).
    """
    time, speeds = simulated[:, 0], simulated[:, 1:]
    shifts = guess + np.arange(-SPIN_UP_SEARCH_SHIFT, SPIN_UP_SEARCH_SHIFT + 1e-9, 2.5e-4)
    cost = np.zeros(shifts.size)
    used = 0
    for series, wheel in recorded:
        if speeds[-1, wheel] <= 0.5 * speeds[:, wheel].max() or speeds[:, wheel].max() <= 0.0:
            continue
        window = (series.time >= guess - SPIN_UP_SEARCH_SHIFT) & (series.time <= guess + time[-1])
        samples, values = series.time[window], series.values[window]
        predicted = np.interp(samples[None, :] - shifts[:, None], time, speeds[:, wheel], left=0.0)
        cost += ((predicted - values[None, :]) ** 2).sum(axis=1)
        used += 1
    return float(shifts[cost.argmin()]) if used else guess


def side_force_lateral_velocity(trial: LoadHistory, groundspeed: float, start: float) -> float:
    """Change of the world lateral CG velocity at contact, m/s, that makes the simulated tyre side force
    match the recorded ``m a_y`` (least squares from ``start`` s on, both low-passed at
    :data:`SIDE_FORCE_CUTOFF`), from a trial run.

    Newton step: the side force changes by ``-C dv / V`` for a lateral velocity change ``dv`` with ``C``
    the tyres' local cornering stiffness in the trial (low-passed alike); 0 when no tyre was loaded in the window.
    """
    prescribed = np.isfinite(trial.recorded_side_force)
    time = trial.time[prescribed]
    if time.size < 2:
        return 0.0
    rate = (time.size - 1) / float(time[-1] - time[0])
    simulated, recorded, cornering = low_pass(
        np.stack([trial.side_force, trial.recorded_side_force, trial.cornering], -1)[prescribed],
        rate,
        SIDE_FORCE_CUTOFF,
    ).T
    window = (time >= start) & (trial.cornering[prescribed] > 0)
    sensitivity = -cornering[window] / max(groundspeed, 1.0)
    residual = simulated[window] - recorded[window]
    denominator = float(sensitivity @ sensitivity)
    return float(-(sensitivity @ residual) / denominator) if denominator > 0 else 0.0


def newton_root(step: Callable[[float], float], tolerance: float, iterations: int) -> float:
    """``v`` with ``step(v) = 0`` for a Newton ``step`` (its correction at ``v``), from 0, at most ``iterations``
    evaluations, stopping once a correction is below ``tolerance``."""
    value = 0.0
    for _ in range(iterations):
        correction = step(value)
        value += correction
        if abs(correction) < tolerance:
            break
    return value


def check_options(options: ObserverOptions) -> None:
    """Raise :class:`ObserverError` for options outside their valid ranges."""
    checks = {
        "output_rate": options.output_rate > 0,
        "time_step": 0 < options.time_step <= 1e-3,
        "landing_duration": options.landing_duration > 0,
        "wheel_speed_threshold": options.wheel_speed_threshold > 0,
        "ambient_temperature": options.ambient_temperature > 0,
        "initial_clearance": options.initial_clearance >= 0,
        "bounce_gap": options.bounce_gap >= 0,
    }
    for name, ok in checks.items():
        if not (ok and math.isfinite(getattr(options, name))):
            raise ObserverError(f"option {name} = {getattr(options, name)!r} is out of range")


def wheel_spin_up_time(wheels: list[Series], threshold: float, start: float, end: float) -> float | None:
    """First recorded time in [start, end] s a wheel speed rises through ``threshold`` rad/s (linear
    interpolation between samples), None if no wheel does (e.g. still spinning from a bounce)."""
    times = []
    for s in wheels:
        window = (s.time >= start) & (s.time <= end)
        values, t = s.values[window], s.time[window]
        if values.size < 2 or values[0] >= threshold:
            continue
        above = np.flatnonzero(values >= threshold)
        if above.size:
            k = above[0]
            times.append(t[k - 1] + (threshold - values[k - 1]) / (values[k] - values[k - 1]) * (t[k] - t[k - 1]))
    return min(times) if times else None


def observe(flight: FlightData, aircraft: AircraftDefinition, options: ObserverOptions | None = None) -> ObservedLoads:
    """Observed axle loads of every landing cycle in ``flight`` (see :class:`ObservedLoads`)."""
    options = options or ObserverOptions()
    check_options(options)
    return observe_channels(read_channels(flight, aircraft), aircraft, options)


def observe_channels(
    channels: FlightChannels,
    aircraft: AircraftDefinition,
    options: ObserverOptions,
    mass_scale: float = 1.0,
    cg_offset: float = 0.0,
) -> ObservedLoads:
    """:func:`observe` on channels already read (``read_channels``); the touchdown mass is the recorded
    gross weight x ``mass_scale``, the CG the recorded one + ``cg_offset`` (fraction of MAC)."""
    wow = [channels[aircraft.weight_on_wheels[p]] for p in MAIN_GEAR_POSITIONS]
    cycles, starts_on_ground = landing_cycles(wow, options.bounce_gap)
    record_start = max(channels[n].time[0] for n in (*MOTION_CHANNELS, names.GROUNDSPEED, names.VERTICAL_SPEED))
    record_end = min(channels[n].end for n in MOTION_CHANNELS)
    quality = channels.quality()
    quality["starts_on_ground"] = starts_on_ground
    quality["lateral_velocity"] = options.lateral_velocity
    landings, reports = [], []
    for cycle in cycles:
        if cycle.touchdown_time >= record_end:
            continue
        landing, report = _observe_landing(
            channels, aircraft, options, cycle, (record_start, record_end), (mass_scale, cg_offset)
        )
        landings.append(landing)
        reports.append(report)
    quality["landings"] = reports
    quality["body_rates"] = "derived from attitude" if not landings or reports[0]["rates_derived"] else "recorded"
    return ObservedLoads(
        landings=landings,
        channels_used=sorted(channels.series),
        quality=quality,
        observer_version=OBSERVER_VERSION,
        aircraft_sha256=aircraft.sha256(),
    )


def check_mass_properties(mass: float, cg_mac: float) -> None:
    """Raise ObserverError unless the touchdown gross weight (kg) and CG (fraction of MAC) are plausible
    (:data:`models.flight_data.quality.PLAUSIBLE_RANGES`): a weight in the wrong unit must not become loads."""
    for name, value, unit in ((names.GROSS_WEIGHT, mass, "kg"), (names.CENTER_OF_GRAVITY, cg_mac, "of MAC")):
        low, high = PLAUSIBLE_RANGES[name]
        if not (math.isfinite(value) and low <= value <= high):
            raise ObserverError(
                f"'{name}' at touchdown is {value:g} {unit}, outside the plausible {low:g} to {high:g} {unit} "
                "(check its unit)"
            )


def _radio_altitude_contact(
    channels: FlightChannels,
    aircraft: AircraftDefinition,
    model: ObserverModel,
    motion: RecordedMotion,
    fused: CgVelocity,
    guess: float,
) -> float | None:
    """Contact time from the radio-altitude height anchor (:func:`models.observer.kinematics.radio_altitude_contact`),
    None without an altimeter channel or definition."""
    if aircraft.radio_altimeter is None or names.ALTITUDE_RADIO not in channels:
        return None
    antenna = aircraft.radio_altimeter.position
    zero_height = radio_altimeter_zero_height(aircraft.gear, antenna, aircraft.radio_altimeter.zero_pitch)
    return radio_altitude_contact(
        motion,
        fused,
        channels[names.ALTITUDE_RADIO],
        motion.heading(guess),
        antenna - (aircraft.imu_position - model.imu_offset),
        model.extended_wheel_centres(),
        model.main_radius,
        zero_height,
        guess,
    )


def _observe_landing(
    channels: FlightChannels,
    aircraft: AircraftDefinition,
    options: ObserverOptions,
    cycle: LandingCycle,
    record_span: tuple[float, float],
    mass_correction: tuple[float, float],
) -> tuple[ObservedLanding, dict[str, Any]]:
    touchdown = cycle.touchdown_time
    record_start, record_end = record_span
    mass_scale, cg_offset = mass_correction
    mass = mass_scale * float(channels[names.GROSS_WEIGHT].at(touchdown))
    cg_mac = cg_offset + (
        float(channels[names.CENTER_OF_GRAVITY].at(touchdown))
        if names.CENTER_OF_GRAVITY in channels
        else aircraft.default_cg_mac
    )
    check_mass_properties(mass, cg_mac)
    model = ObserverModel(aircraft, mass, cg_mac, options)
    motion = RecordedMotion(channels, model.imu_offset)

    wheel_channels = [n for p in MAIN_GEAR_POSITIONS for n in aircraft.wheel_speeds[p][:2]]
    recorded_wheels = [(channels[n], k) for k, n in enumerate(wheel_channels) if n in channels]
    wheels = [series for series, _ in recorded_wheels]
    spin_up = wheel_spin_up_time(
        wheels, options.wheel_speed_threshold, touchdown - SPIN_UP_SEARCH, min(cycle.end_time, touchdown + 0.5)
    )
    if spin_up is not None:
        alignment, event_time = "wheel_speed", spin_up
        event = AlignmentEvent("wheel_speed", options.wheel_speed_threshold)
    else:
        wow_rate = min(channels[aircraft.weight_on_wheels[p]].frequency for p in MAIN_GEAR_POSITIONS)
        alignment, event_time = "weight_on_wheels", touchdown - 0.5 / wow_rate - aircraft.squat_switch.delay
        event = AlignmentEvent("stroke", aircraft.squat_switch.threshold_stroke)

    fused: CgVelocity | None = None

    def free(
        contact: float, lateral_velocity: float, spin_up: float = 0.0
    ) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, float, LoadHistory, np.ndarray]:
        """Free phase from the recorded state at ``contact`` s with a world lateral CG velocity, m/s."""
        heading = motion.heading(contact)
        quaternion = motion.attitude(np.array([contact]), heading)[0]
        velocity = motion.cg_velocity_world(contact, quaternion) if fused is None else fused.at(contact)
        velocity = velocity + np.array([0.0, lateral_velocity, 0.0])
        before = np.array([contact - AERODYNAMIC_LEAD])
        specific = motion.cg_acceleration(before, motion.attitude(before, heading))[0] - (
            rotation_from_quaternion(quaternion).T @ GRAVITY_WORLD
        )
        q0, v0 = model.initial_state(quaternion, motion.angular_velocity(np.array([contact]))[0], velocity)
        return (heading, velocity, *model.free_phase(q0, v0, mass * specific, event, spin_up))

    def align(contact: float, lateral_velocity: float) -> float:
        """Contact time on the record from free phases starting at ``contact`` (see the module docstring)."""
        for _ in range(ALIGNMENT_PASSES):
            spin_up = SPIN_UP_HISTORY if alignment == "wheel_speed" else 0.0
            *_, free_time, _, wheel_history = free(contact, lateral_velocity, spin_up)
            if alignment == "wheel_speed":
                estimate = spin_up_contact_time(recorded_wheels, wheel_history, event_time - free_time)
            else:
                estimate = event_time - free_time
            converged = abs(estimate - contact) < 1e-3
            contact = estimate
            if converged:
                break
        return contact

    # airborne after the cycle (touch-and-go, end of a landing record cut in flight): no gear loads after lift-off
    landing_end = (
        record_end if cycle.end_time >= record_end - 1.0 else min(record_end, cycle.end_time + LIFT_OFF_MARGIN)
    )

    def fuse(contact: float) -> CgVelocity | None:
        if options.kinematics != "fused":
            return None
        heading = motion.heading(contact)
        end = min(contact + options.landing_duration, landing_end)
        return motion.fused_cg_velocity(max(record_start, contact - APPROACH_BASELINE), end, contact, heading)

    contact = align(event_time - CONTACT_LEAD, 0.0)
    fused = fuse(contact)
    if options.contact_alignment == "radio_altitude" and fused is not None:
        anchored = _radio_altitude_contact(channels, aircraft, model, motion, fused, contact)
        if anchored is not None:
            alignment, contact = "radio_altitude", anchored
            fused = fuse(contact)

    def simulate(
        lateral_velocity: float, duration: float, trial: bool = False
    ) -> tuple[LoadHistory, np.ndarray, float]:  # noqa: E501
        """Free then prescribed phase with a world lateral CG velocity at contact, m/s (``trial``: for the
        lateral-velocity estimate). Returns the loads, the CG velocity at contact and the free-phase length."""
        heading, velocity, q, v, free_time, history, _ = free(contact, lateral_velocity)
        length = max(min(duration, landing_end - contact) - free_time, 0.0)
        prescribed = model.prescribed_phase(q, v, free_time, length, motion, contact, heading, fused, trial)
        return LoadHistory.concatenate([history, prescribed], contact), velocity, free_time

    def side_force_step(lateral_velocity: float) -> float:
        trial, _, _ = simulate(lateral_velocity, SIDE_FORCE_WINDOW[1], trial=True)
        return side_force_lateral_velocity(
            trial, float(channels[names.GROUNDSPEED].at(contact)), contact + SIDE_FORCE_WINDOW[0]
        )

    lateral_velocity = 0.0
    if options.lateral_velocity == "side_force":
        lateral_velocity = newton_root(side_force_step, SIDE_FORCE_TOLERANCE, SIDE_FORCE_ITERATIONS)
        if abs(lateral_velocity) > REALIGN_LATERAL_VELOCITY and alignment != "radio_altitude":
            # side slip changes the spin-up (friction circle)
            contact = align(contact, lateral_velocity)
            fused = fuse(contact)
    history, velocity, free_time = simulate(lateral_velocity, options.landing_duration)
    end = float(history.time[-1])
    gears = {}
    for k, position in enumerate(MAIN_GEAR_POSITIONS):
        load, rotation = history.axle_load[k], history.body_from_axle[k]
        body = np.concatenate([rotate(rotation, load[:, :3]), rotate(rotation, load[:, 3:])], axis=1)
        gears[position] = GearLoads(position, history.time, load, body, load_peaks(history.time, load))
    normal = channels[names.ACCELERATION_NORMAL]
    window = (normal.time >= contact - 0.5) & (normal.time <= end)
    landing = ObservedLanding(
        touchdown_time=touchdown,
        bounced=cycle.bounced,
        gears=gears,
        sink_speed=float(-velocity[2]),
        normal_load_factor=float(normal.values[window].max() / G0) if window.any() else float("nan"),
        gross_weight=mass,
        contact_time=float(contact),
    )
    report = {
        "touchdown_time": touchdown,
        "alignment": alignment,
        "contact_time": float(contact),
        "free_phase_s": float(free_time),
        "simulated_s": float(end - contact),
        "cg_mac": cg_mac,
        "rates_derived": motion.rates_derived,
        "lateral_velocity": lateral_velocity,
    }
    return landing, report
