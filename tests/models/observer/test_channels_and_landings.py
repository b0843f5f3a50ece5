"""Preprocessing (required/optional channels, rates, gaps) and touchdown detection from weight on wheels."""

from __future__ import annotations

import numpy as np
import pytest

from models.flight_data import FlightData, Parameter
from models.flight_data import parameters as names
from models.observer import ObserverError, load_aircraft_definition, observe
from models.observer.channels import OPTIONAL_RATES, REQUIRED_RATES, Series, read_channels
from models.observer.landings import held, landing_cycles
from models.observer.observation import newton_root, side_force_lateral_velocity, wheel_spin_up_time
from models.observer.simulation import LoadHistory

AIRCRAFT = load_aircraft_definition()
UNITS = {
    names.ACCELERATION_NORMAL: "g",
    names.ACCELERATION_LONGITUDINAL: "g",
    names.ACCELERATION_LATERAL: "g",
    names.PITCH: "deg",
    names.ROLL: "deg",
    names.HEADING: "deg",
    names.GROUNDSPEED: "kt",
    names.VERTICAL_SPEED: "ft/min",
    names.GROSS_WEIGHT: "kg",
}


def airborne_flight(rate: float = 50.0, seconds: float = 4.0, skip: str | None = None) -> FlightData:
    """Steady level flight at 1 g, weight on wheels off: every required channel."""
    flight = FlightData()
    n = int(seconds * rate)
    values = {names.ACCELERATION_NORMAL: 1.0, names.GROUNDSPEED: 120.0, names.GROSS_WEIGHT: 55_000.0}
    for name in [*REQUIRED_RATES, *AIRCRAFT.weight_on_wheels.values()]:
        if name != skip:
            flight.add(Parameter(name, np.full(n, values.get(name, 0.0)), rate, 0.0, UNITS.get(name, "bool")))
    return flight


def series(values, rate: float = 10.0, offset: float = 0.0) -> Series:
    values = np.asarray(values, dtype=float)
    return Series("test", offset + np.arange(values.size) / rate, values, rate)


def test_missing_required_channel_is_named():
    with pytest.raises(ObserverError, match="'Vertical Speed'"):
        read_channels(airborne_flight(skip=names.VERTICAL_SPEED), AIRCRAFT)
    with pytest.raises(ObserverError, match="'Gear \\(R\\) On Ground'"):
        read_channels(airborne_flight(skip=names.GEAR_R_ON_GROUND), AIRCRAFT)


def test_too_low_rate_is_named():
    with pytest.raises(ObserverError, match="'Acceleration Normal' recorded at 8 Hz.*>= 16 Hz"):
        read_channels(airborne_flight(rate=8.0), AIRCRAFT)


def test_optional_channels_missing_are_reported_and_gaps_bridged():
    flight = airborne_flight()
    time = 0.02 + np.arange(flight.parameters[names.PITCH].data.size) / 50.0
    data = 2.0 * time  # deg, linear in time
    mask = np.zeros(data.size, dtype=bool)
    mask[50:60] = True
    data[70:75] = np.nan
    flight.parameters[names.PITCH] = Parameter(names.PITCH, data, 50.0, 0.02, "deg", mask)
    channels = read_channels(flight, AIRCRAFT)
    quality = channels.quality()
    assert set(OPTIONAL_RATES) <= set(quality["missing_optional_channels"])
    assert quality["invalid_samples"] == {names.PITCH: 15}
    t = 0.02 + np.arange(50, 75) / 50.0  # inside the gaps: linear bridge of a linear signal
    np.testing.assert_allclose(channels[names.PITCH].at(t), np.deg2rad(2.0 * t), atol=1e-12)


def test_airborne_record_has_no_landing():
    loads = observe(airborne_flight(), AIRCRAFT)
    assert loads.landings == [] and loads.quality["starts_on_ground"] is False
    assert names.ROLL_RATE in loads.quality["missing_optional_channels"]
    assert len(loads.aircraft_sha256) == 64 and loads.observer_version.startswith("observer-")


def test_held_discrete_and_landing_cycles():
    left = series([0, 0, 1, 1, 1, 0, 1, 1, 1, 1] + [0] * 100 + [1] * 20)  # 10 Hz
    right = series([0, 0, 0, 1, 1, 1, 1, 1, 1, 1] + [0] * 100 + [1] * 20, offset=0.05)
    np.testing.assert_array_equal(held(left, np.array([-1.0, 0.2, 0.25, 0.5])), [False, True, True, False])
    cycles, on_ground = landing_cycles([left, right], bounce_gap=5.0)
    assert not on_ground and len(cycles) == 2  # 10 s airborne between: touch-and-go
    assert cycles[0].touchdown_time == pytest.approx(0.2) and cycles[0].bounced  # left gear bounced
    assert cycles[0].end_time == pytest.approx(1.0) and not cycles[1].bounced  # right held on until 1.05
    merged, _ = landing_cycles([left, right], bounce_gap=20.0)
    assert len(merged) == 1 and merged[0].bounced
    _, on_ground = landing_cycles([series([1, 1, 0]), series([1, 0, 0])], bounce_gap=5.0)
    assert on_ground


def test_wheel_spin_up_crossing_is_interpolated():
    ramp = series(np.clip((np.arange(40) / 10.0 - 1.0) * 100.0, 0.0, None))  # 100 rad/s^2 from t = 1 s
    assert wheel_spin_up_time([ramp], 20.0, 0.0, 4.0) == pytest.approx(1.2)
    assert wheel_spin_up_time([ramp], 20.0, 1.5, 4.0) is None  # already spinning at the window start


def test_newton_root_stops_at_tolerance():
    calls = []

    def step(v):
        calls.append(v)
        return 0.5 * (2.0 - v)  # slope off by 2: converges linearly

    assert newton_root(step, 1e-3, 20) == pytest.approx(2.0, abs=2e-3)
    assert newton_root(step, 1e-3, 2) == pytest.approx(1.5) and len(calls) > 2


@pytest.mark.parametrize("phase", [0.0, 3.0])
def test_side_force_fit_is_not_biased_by_aliased_gear_sway(phase):
    """A trial whose side force is the truth's but for a lateral velocity 0.2 m/s off, both with a 15 Hz gear sway
    of 30 kN, the truth point-sampled at 20 Hz (as the recorder does) and interpolated: the Newton step recovers
    the 0.2 m/s within 0.02 m/s (observer-1.6, both low-passed at 2 Hz; observer-1.5 compared them as they are,
    and the sway's 5 Hz alias left 0.07 m/s at these phases)."""
    time = np.arange(0.0, 1.0, 1e-3)
    cornering, groundspeed, offset = 4.0e6, 65.0, 0.2
    sway = 30e3 * np.sin(2 * np.pi * 15.0 * time + phase)
    simulated = -60e3 * np.exp(-time / 0.4) + sway
    truth = simulated - cornering / groundspeed * offset  # the side force at a lateral velocity 0.2 m/s higher
    samples = np.arange(0.0, 1.0, 0.05)
    trial = LoadHistory(
        time=time,
        axle_load=np.zeros((2, time.size, 6)),
        body_from_axle=np.zeros((2, time.size, 3, 3)),
        side_force=simulated,
        cornering=np.full(time.size, cornering),
        recorded_side_force=np.interp(time, samples, np.interp(samples, time, truth)),
    )
    assert side_force_lateral_velocity(trial, groundspeed, 0.3) == pytest.approx(offset, abs=0.02)
