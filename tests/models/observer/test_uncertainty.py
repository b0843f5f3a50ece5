"""Monte Carlo over parameter uncertainty (models.observer.uncertainty): specification, samples, bands.

The integration check simulates a truth whose tyres have 5 % less friction than the definition (inside the
specification's +-10 %): the nominal observation misses its spin-up drag Fx by more than the observer's own
error, the friction band holds it.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

from models.gear import LandingScenario, load_gear_definition, simulate_touchdown
from models.observer import ObserverError, ObserverOptions, load_aircraft_definition
from models.observer.channels import read_channels
from models.observer.result import GearLoads, ObservedLanding, ObservedLoads
from models.observer.uncertainty import (
    DEFAULT_UNCERTAINTY,
    LOAD_COMPONENTS,
    ParameterSample,
    band_coverage,
    damage_ratio_band,
    load_uncertainty_specification,
    observe_uncertainty,
    prediction_band,
    uncertainty_specification_from_dict,
)
from models.synth import load_sensor_suite
from models.synth.dataset import record_flight


@pytest.fixture(scope="module")
def spec():
    return load_uncertainty_specification()


OBSERVER_README = Path(__file__).resolve().parents[3] / "models" / "observer" / "README.md"


def test_the_shipped_specification_is_the_one_whose_coverage_is_reported(spec):
    """The observer README reports the band coverage of one specification (version and file); the default that
    ``observe_uncertainty``'s callers and the service (no ``GEARLIFE_UNCERTAINTY_SPECIFICATION``) load is it,
    and the earlier versions stay as history with lower version numbers."""
    reported = re.findall(
        r"^### Coverage of the shipped specification \(version ([0-9.]+), `data/([a-z0-9_]+\.json)`",
        OBSERVER_README.read_text(),
        re.M,
    )
    assert reported == [(spec.version, DEFAULT_UNCERTAINTY.name)]
    history = [
        load_uncertainty_specification(DEFAULT_UNCERTAINTY.parent / f)
        for f in ("uncertainty_v1.json", "uncertainty_v2.json", "uncertainty_v2_1.json")
    ]
    assert [h.version for h in history] == ["1.0", "2.0", "2.1"]
    assert all(tuple(map(int, h.version.split("."))) < tuple(map(int, spec.version.split("."))) for h in history)


def test_specification_lists_every_parameter_of_issue_9(spec):
    assert set(spec.parameters) == {
        "gear_flexibility",
        "strut_temperature",
        "strut_spring",
        "strut_damping",
        "tyre_friction",
        "tyre_stiffness",
        "tyre_damping",
        "imu_position",
        "sensor_offsets",
        "gross_weight",
        "center_of_gravity",
        "observer_error",
        "observer_error_lever",
    }
    own = {"observer_error", "observer_error_lever"}  # the observer's own error: no property of the truth
    assert not own & set(spec.truth_parameters) and len(spec.truth_parameters) == len(spec.parameters) - 2
    # My (of its own size) has the additive lever, not a factor spanning both signs
    assert [v.key for v in spec.only("observer_error").values] == [
        f"observer_error.{c}" for c in LOAD_COMPONENTS if c != "My"
    ]
    assert [(v.key, v.kind) for v in spec.only("observer_error_lever").values] == [
        ("observer_error_lever.My", "offset")
    ]
    assert all(v.low > 0 for v in spec.only("observer_error").values)  # every factor keeps the sign
    assert [v.key for v in spec.only("imu_position").values] == ["imu_position.x", "imu_position.y", "imu_position.z"]
    with pytest.raises(ObserverError, match="unknown parameter"):
        spec.only("wing_flex")
    with pytest.raises(ObserverError, match="format"):
        uncertainty_specification_from_dict({"format": "other"})


def test_draws_are_reproducible_and_within_their_ranges(spec):
    a, b = spec.draw(50, seed=3), spec.draw(50, seed=3)
    assert a == b and a != spec.draw(50, seed=4)
    for v in spec.values:
        drawn = np.array([s.values[v.key] for s in a])
        assert v.low <= drawn.min() and drawn.max() <= v.high and drawn.std() > 0.2 * (v.high - v.low)


def test_sample_changes_the_named_parameters_only():
    nominal = load_gear_definition()
    sample = ParameterSample({"tyre_friction": 0.9, "strut_damping": 1.21, "gear_flexibility": 1.1})
    changed = sample.gear_definition(nominal)
    for name, gear in nominal.gears.items():
        new = changed.gears[name]
        assert new.tyre.friction_static == pytest.approx(0.9 * gear.tyre.friction_static)
        assert new.tyre.vertical_stiffness == gear.tyre.vertical_stiffness
        assert new.shock_absorber.discharge_coefficient == pytest.approx(
            gear.shock_absorber.discharge_coefficient / 1.1
        )
        assert new.shock_absorber.gas_pressure_extended == gear.shock_absorber.gas_pressure_extended
        if gear.flexibility is not None:
            assert new.flexibility.torsional_stiffness == pytest.approx(1.1 * gear.flexibility.torsional_stiffness)
    assert ParameterSample({}).gear_definition(nominal) == nominal
    options = ParameterSample({"strut_temperature": -7.0}).options(ObserverOptions(ambient_temperature=290.0))
    assert options.ambient_temperature == pytest.approx(283.0)


def test_prediction_band_holds_a_further_draw_nine_times_in_ten():
    """Exchangeable draws: the band of 19 holds the 20th with probability 18/20; np.percentile's P5-P95 of
    19 would hold it only ~81 % of the time."""
    rng = np.random.default_rng(11)
    draws = rng.lognormal(size=(4000, 20))
    held = [prediction_band(row[:19]).holds(row[19]) for row in draws]
    assert np.mean(held) == pytest.approx(0.9, abs=0.015)
    band = prediction_band(range(1, 40))
    assert (band.p5, band.p50, band.p95) == (2.0, 20.0, 38.0)
    assert np.isnan(prediction_band([]).p50)


def test_band_coverage_is_the_order_statistics_probability():
    assert [band_coverage(n) for n in (0, 1, 9, 19, 39)] == pytest.approx([0.0, 0.0, 0.8, 0.9, 0.9])
    rng = np.random.default_rng(12)  # and it is what a band of 9 holds of a 10th draw
    held = [prediction_band(row[:9]).holds(row[9]) for row in rng.normal(size=(4000, 10))]
    assert np.mean(held) == pytest.approx(band_coverage(9), abs=0.02)


def test_damage_ratio_band_is_the_order_statistic_of_per_sample_sums():
    nominal = np.array([1.0, 3.0])
    samples = np.array([[0.5, 1.5, 1.0, np.nan], [4.0, 2.0, 3.0, 3.0]])  # sample 3 failed on landing 0
    band, ratios = damage_ratio_band(nominal, samples)
    np.testing.assert_allclose(ratios, [4.5 / 4, 3.5 / 4, 4.0 / 4, 3.0 / 3])  # sample 3 over landing 1 alone
    assert (band.p5, band.p50, band.p95) == pytest.approx((3.5 / 4, 1.0, 4.5 / 4))
    # per-landing quantiles summed would give 1.5 + 4.0 for the upper bound, wider than any sample reached
    assert band.p95 < (1.5 + 4.0) / 4
    assert np.isnan(damage_ratio_band(np.zeros(0), np.zeros((0, 3)))[0].p50)
    with pytest.raises(ValueError, match="shape"):
        damage_ratio_band(nominal, samples[0])


def test_a_sample_failed_on_a_few_landings_still_counts_in_a_long_lived_components_band():
    """19 samples, 1000 landings, each sample failed on one landing (a different one): every sample still counts,
    over the landings it succeeded on."""
    rng = np.random.default_rng(7)
    nominal = rng.uniform(0.5, 2.0, 1000)
    factors = np.linspace(0.8, 1.25, 19)
    samples = nominal[:, None] * factors
    samples[np.arange(19) * 50, np.arange(19)] = np.nan
    band, ratios = damage_ratio_band(nominal, samples)
    np.testing.assert_allclose(ratios, factors)
    assert (band.p5, band.p95) == pytest.approx((0.8, 1.25))
    assert np.isnan(damage_ratio_band(nominal[:2], np.full((2, 19), np.nan))[0].p50)  # no sample left


def test_observer_error_scales_each_load_component_of_a_sample():
    loads = np.arange(1.0, 13.0).reshape(2, 6)
    gear = GearLoads("MLG-L", np.array([0.0, 0.1]), loads, -loads, {"Fz": (9.0, 0.1), "Mz": (12.0, 0.1)})
    landing = ObservedLanding(1.0, False, {"MLG-L": gear}, 1.5, 1.2, 60_000.0, 0.9)
    observed = ObservedLoads([landing], [], {}, "v", "sha")
    sample = ParameterSample({"observer_error.Fz": 1.1, "observer_error.Mz": 0.5})
    scaled = sample.with_observer_error(observed).landings[0].gears["MLG-L"]
    factors = np.array([1.0, 1.0, 1.1, 1.0, 1.0, 0.5])
    np.testing.assert_array_equal(scaled.axle_load, loads * factors)
    np.testing.assert_array_equal(scaled.axle_load_body, -loads * factors)
    assert scaled.peaks == {"Fz": (9.0 * 1.1, 0.1), "Mz": (6.0, 0.1)}
    assert ParameterSample({"tyre_friction": 0.9}).with_observer_error(observed) is observed
    with pytest.raises(ObserverError, match="load component"):
        uncertainty_specification_from_dict(
            {
                "format": "gearlife-observer-uncertainty",
                "format_version": 1,
                "parameters": {"observer_error": {"kind": "scale", "components": {"Fq": {"low": 1, "high": 1}}}},
            }
        )


def test_observer_error_lever_adds_the_peak_vertical_load_times_the_lever_to_a_moment():
    """My + e |Fz|max, after the factors (Fz x 1.1 here): a constant shift, so a same-sign peak moves by it and
    never flips; the other components and their peaks as the factors leave them."""
    loads = np.array([[1.0, 2.0, 100.0, 4.0, -0.5, 6.0], [1.0, 2.0, -300.0, 4.0, 0.25, 6.0]])
    gear = GearLoads("MLG-L", np.array([0.0, 0.1]), loads, 2.0 * loads, {"Fz": (-300.0, 0.1), "My": (-0.5, 0.0)})
    landing = ObservedLanding(1.0, False, {"MLG-L": gear}, 1.5, 1.2, 60_000.0, 0.9)
    observed = ObservedLoads([landing], [], {}, "v", "sha")
    sample = ParameterSample({"observer_error.Fz": 1.1, "observer_error_lever.My": 0.002})
    changed = sample.with_observer_error(observed).landings[0].gears["MLG-L"]
    shift = 0.002 * 330.0
    expected = loads * np.array([1.0, 1.0, 1.1, 1.0, 1.0, 1.0])
    expected[:, 4] += shift
    np.testing.assert_allclose(changed.axle_load, expected)
    np.testing.assert_allclose(changed.axle_load_body[:, 4], 2.0 * loads[:, 4] + shift)
    assert changed.peaks["Fz"] == pytest.approx((-330.0, 0.1))
    assert changed.peaks["My"] == pytest.approx((0.25 + shift, 0.1))
    with pytest.raises(ObserverError, match="load component"):
        uncertainty_specification_from_dict(
            {
                "format": "gearlife-observer-uncertainty",
                "format_version": 1,
                "parameters": {"observer_error_lever": {"kind": "offset", "components": {"Fz": {"low": 0, "high": 1}}}},
            }
        )
    with pytest.raises(ObserverError, match="offset"):
        uncertainty_specification_from_dict(
            {
                "format": "gearlife-observer-uncertainty",
                "format_version": 1,
                "parameters": {"observer_error_lever": {"kind": "scale", "components": {"My": {"low": 0, "high": 1}}}},
            }
        )


def test_channel_biases_are_removed_in_si(spec):
    sample = ParameterSample({"sensor_offsets.Vertical Speed": 100.0, "sensor_offsets.Pitch": 0.1})
    biases = sample.channel_biases({v.key: v.unit for v in spec.values})
    assert biases["Vertical Speed"] == pytest.approx(0.508)
    assert biases["Pitch"] == pytest.approx(np.deg2rad(0.1))


SCENARIO = LandingScenario(
    kind="level",
    mass=56_000.0,
    cg_mac=0.25,
    pitch=np.deg2rad(6.0),
    roll=0.0,
    yaw=0.0,
    groundspeed=62.0,
    sink_speed=1.5,
    duration=0.6,
    seed=5150,
)


def test_friction_band_holds_a_truth_the_nominal_observer_misses(spec):
    truth = ParameterSample({"tyre_friction": 0.95}).gear_definition(load_gear_definition())
    sim = simulate_touchdown(SCENARIO, truth)
    flight, _ = record_flight(sim, SCENARIO, load_sensor_suite(), truth.cg_from_datum(SCENARIO.cg_mac), rate=200.0)
    options = ObserverOptions(ambient_temperature=SCENARIO.ambient_temperature)
    loads = observe_uncertainty(flight, load_aircraft_definition(), spec.only("tyre_friction"), 9, 1, options)
    assert len(loads.observed) == 9 and loads.cpu_s > 0
    for position, true in sim.axle_load.items():
        true_fx = true[:, 0].min()  # spin-up drag, aft (negative)
        nominal_fx = loads.nominal.landings[0].gears[position].peaks["Fx"][0]
        band = loads.peak_band(0, position, "Fx")
        assert abs(nominal_fx - true_fx) > 0.03 * abs(true_fx), (position, nominal_fx, true_fx)
        assert band.holds(true_fx) and band.p95 - band.p5 < 0.4 * abs(true_fx), (position, band, true_fx)


def test_channels_with_offsets_subtract_the_bias():
    definition = load_gear_definition()
    sim = simulate_touchdown(dataclasses.replace(SCENARIO, duration=0.2), definition)
    flight, _ = record_flight(sim, SCENARIO, load_sensor_suite(), definition.cg_from_datum(SCENARIO.cg_mac), rate=50.0)
    channels = read_channels(flight, load_aircraft_definition())
    shifted = channels.with_offsets({"Pitch": 0.01})
    assert np.allclose(shifted["Pitch"].values, channels["Pitch"].values - 0.01)
    assert shifted["Roll"] is channels["Roll"]
