"""Beyond the paper (issue 9): a known runway profile, the radio-altitude height anchor.

Truth: the base model, recorded by the synthetic sensor suite at 200 Hz without noise; the observer reads the
QAR record only.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from models.gear import LandingScenario, load_gear_definition, simulate_touchdown
from models.observer import ObserverError, ObserverOptions, load_aircraft_definition, observe
from models.synth import load_sensor_suite
from models.synth.dataset import record_flight

SCENARIO = LandingScenario(
    kind="level",
    mass=57_000.0,
    cg_mac=0.24,
    pitch=np.deg2rad(5.0),
    roll=np.deg2rad(0.5),
    yaw=0.0,
    groundspeed=60.0,
    sink_speed=2.0,
    duration=0.6,
    seed=6161,
)


def _record(scenario: LandingScenario):
    definition = load_gear_definition()
    sim = simulate_touchdown(scenario, definition)
    flight, offset = record_flight(
        sim, scenario, load_sensor_suite(), definition.cg_from_datum(scenario.cg_mac), rate=200.0
    )
    return sim, flight, offset, ObserverOptions(ambient_temperature=scenario.ambient_temperature)


def test_radio_altitude_anchor_finds_contact_from_the_height():
    """Ideal altimeter: contact within 1 ms of the truth and the Fz peak within 1 %; without the altimeter
    channel the spin-up alignment is used."""
    sim, flight, offset, options = _record(SCENARIO)
    anchored = observe(
        flight, load_aircraft_definition(), dataclasses.replace(options, contact_alignment="radio_altitude")
    )
    landing = anchored.landings[0]
    assert anchored.quality["landings"][0]["alignment"] == "radio_altitude"
    assert landing.contact_time == pytest.approx(sim.first_contact_time + offset, abs=1e-3)
    for position, gear in landing.gears.items():
        true_peak = sim.axle_load[position][:, 2].max()
        assert gear.peaks["Fz"][0] == pytest.approx(true_peak, rel=0.01), position
    del flight.parameters["Altitude Radio"]
    fallback = observe(
        flight, load_aircraft_definition(), dataclasses.replace(options, contact_alignment="radio_altitude")
    )
    assert fallback.quality["landings"][0]["alignment"] == "wheel_speed"


BUMP = "1-cosine:position=415,length=8,height=0.03"


def test_known_runway_profile_brings_the_bump_load_back():
    """Truth runs over a 30 mm bump 15 m past the touchdown point; the observer on an even runway misses
    the extra vertical load, with the profile at the touchdown distance it finds it."""
    scenario = dataclasses.replace(SCENARIO, runway=BUMP, touchdown_distance=400.0, sink_speed=1.0)
    sim, flight, offset, even = _record(scenario)
    known = dataclasses.replace(even, runway=BUMP, touchdown_distance=400.0)
    errors = {}
    for label, options in (("even", even), ("known", known)):
        gear = observe(flight, load_aircraft_definition(), options).landings[0].gears["MLG-L"]
        true = np.interp(gear.time, sim.time + offset, sim.axle_load["MLG-L"][:, 2])
        errors[label] = np.sqrt(np.mean((gear.axle_load[:, 2] - true) ** 2)) / np.abs(true).max()
    assert errors["known"] < 0.02 and errors["even"] > 0.1, errors  # measured 1.1 % and 20 %
    with pytest.raises(ObserverError, match="touchdown_distance"):
        observe(flight, load_aircraft_definition(), dataclasses.replace(even, runway=BUMP))
