"""One touchdown from the base model, recorded by the synthetic sensor suite (200 Hz, no noise), observed.

The truth is the base model's own axle loads, which the observer never sees: it reads the QAR
channels only. Tolerance: 1 % of the true peak on Fx and Fz per main gear (issue 9 goal for the ideal
case; paper < 2 %), 3 % on Fy (side load from the estimated crab).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from models.gear import LandingScenario, load_gear_definition, simulate_touchdown
from models.gear.kinematics import euler_from_rotation, rotation_from_quaternion
from models.observer import ObserverOptions, load_aircraft_definition, observe
from models.synth import load_sensor_suite
from models.synth.dataset import record_flight

SCENARIO = LandingScenario(
    kind="side_load",
    mass=58_000.0,
    cg_mac=0.26,
    pitch=np.deg2rad(6.0),
    roll=np.deg2rad(1.0),
    yaw=np.deg2rad(2.0),
    groundspeed=62.0,
    sink_speed=1.8,
    lateral_speed=0.3,
    ambient_temperature=288.15,
    duration=1.2,
    seed=424242,
)


@pytest.fixture(scope="module")
def observed():
    definition = load_gear_definition()
    sim = simulate_touchdown(SCENARIO, definition)
    flight, offset = record_flight(
        sim, SCENARIO, load_sensor_suite(), definition.cg_from_datum(SCENARIO.cg_mac), rate=200.0
    )
    options = ObserverOptions(ambient_temperature=SCENARIO.ambient_temperature)
    loads = observe(flight, load_aircraft_definition(), options)
    return sim, offset, loads, flight, options


@pytest.mark.parametrize("component, tolerance", [(0, 0.01), (2, 0.01), (1, 0.03)])
def test_observed_peaks_match_the_truth(observed, component, tolerance):
    sim, offset, loads, _, _ = observed
    (landing,) = loads.landings
    assert landing.contact_time == pytest.approx(sim.first_contact_time + offset, abs=3e-3)
    for position, true in sim.axle_load.items():
        gear = landing.gears[position]
        window = sim.time + offset <= gear.time[-1]
        true_peak = true[window, component][np.abs(true[window, component]).argmax()]
        observed_peak = gear.axle_load[np.abs(gear.axle_load[:, component]).argmax(), component]
        assert abs(observed_peak - true_peak) <= tolerance * abs(true_peak), (position, observed_peak, true_peak)


def test_time_step_is_converged(observed):
    """Peaks at the default step agree with a quarter of it within 0.5 % (Fx, Fz)."""
    _, _, loads, flight, options = observed
    fine = observe(flight, load_aircraft_definition(), replace(options, time_step=options.time_step / 4))
    for position, gear in loads.landings[0].gears.items():
        for component in ("Fx", "Fz"):
            reference = fine.landings[0].gears[position].peaks[component][0]
            assert gear.peaks[component][0] == pytest.approx(reference, rel=5e-3), (position, component)


@pytest.mark.parametrize(
    "lateral_speed, rate, noise",
    [(0.3, 20.0, "white"), (-2.0, 200.0, "none")],
    ids=["20 Hz white noise", "large crab"],
)
def test_estimated_crab_and_side_load(lateral_speed, rate, noise):
    """The estimated lateral CG velocity at contact is within 0.05 m/s or 3 % of the truth, the Fy peaks within 5 %:
    at 20 Hz with the suite's white noise (observer-1.5's 0.3-1.0 s side-force fit, fused heading; 1.4 was
    0.13 m/s off), and with a crab of ~4 m/s, where the Newton corrections are largest (the second up to 0.8 m/s)."""
    definition = load_gear_definition()
    scenario = replace(SCENARIO, duration=1.6, lateral_speed=lateral_speed)
    sim = simulate_touchdown(scenario, definition)
    flight, offset = record_flight(
        sim, scenario, load_sensor_suite(), definition.cg_from_datum(scenario.cg_mac), rate=rate, noise=noise
    )
    loads = observe(
        flight, load_aircraft_definition(), ObserverOptions(ambient_temperature=scenario.ambient_temperature)
    )
    (report,) = loads.quality["landings"]
    rotation = rotation_from_quaternion(sim.attitude)
    world = np.einsum("nij,nj->ni", rotation, sim.velocity)
    yaw = np.unwrap(euler_from_rotation(rotation)[:, 2])
    t = sim.time + offset
    heading = np.interp(report["contact_time"], t, yaw)  # aerospace heading: the world lateral axis turns with -yaw
    crab = np.interp(report["contact_time"], t, np.sin(heading) * world[:, 0] + np.cos(heading) * world[:, 1])
    assert abs(crab) > 1.0  # a real crab
    assert report["lateral_velocity"] == pytest.approx(crab, abs=0.05, rel=0.03)
    for position, true in sim.axle_load.items():
        gear = loads.landings[0].gears[position]
        true_peak = true[np.abs(true[:, 1]).argmax(), 1]
        observed_peak = gear.axle_load[np.abs(gear.axle_load[:, 1]).argmax(), 1]
        assert abs(observed_peak - true_peak) <= 0.05 * abs(true_peak), (position, observed_peak, true_peak)
