"""The chain's compiled per-cycle damage against the composed reference functions (mean stress, S-N, Miner)."""

from __future__ import annotations

import numpy as np
import pytest

from models.fatigue import FatigueModel, HotSpotSet
from models.fatigue.kernels import DAMAGE_FLOOR, negligible_ratio
from models.fatigue.meanstress import (
    COMPRESSIVE_MEAN_POLICIES,
    MEAN_STRESS_METHODS,
    MeanStressError,
    equivalent_amplitude,
)
from models.fatigue.rainflow import Cycles
from models.fatigue.sn import SN_KINDS

MPA = 1e6


def random_cycles(n_channels: int, n: int, seed: int, mean_limit: float = 300 * MPA) -> Cycles:
    """Cycles in channel order: ranges 0-600 MPa (some exactly 0), means of both signs within +-``mean_limit``,
    whole and half counts."""
    rng = np.random.default_rng(seed)
    stress_range = rng.uniform(0.0, 600 * MPA, n)
    stress_range[rng.random(n) < 0.05] = 0.0
    mean_stress = rng.uniform(-mean_limit, mean_limit, n)
    count = np.where(rng.random(n) < 0.2, 0.5, 1.0)
    channel = np.sort(rng.integers(0, n_channels, n))
    return Cycles(stress_range=stress_range, mean_stress=mean_stress, count=count, channel=channel)


def composed_damage(model: FatigueModel, cycles: Cycles) -> np.ndarray:
    """Per-channel damage by the public functions: equivalent_amplitude, SNCurve.damage, np.bincount."""
    n_hot_spots, n_planes = model.shape
    damage = np.zeros(n_hot_spots * n_planes)
    for spot in range(n_hot_spots):
        mine = cycles.channel // n_planes == spot
        amplitude = equivalent_amplitude(
            0.5 * cycles.stress_range[mine],
            cycles.mean_stress[mine],
            model.materials[model.hot_spots.materials[spot]],
            model.mean_stress_method,
            model.compressive_mean,
        )
        damage += np.bincount(
            cycles.channel[mine],
            weights=model.sn_curves[spot].damage(amplitude, cycles.count[mine]),
            minlength=damage.size,
        )
    return damage.reshape(model.shape)


@pytest.mark.parametrize("sn_kind", SN_KINDS)
@pytest.mark.parametrize("compressive_mean", COMPRESSIVE_MEAN_POLICIES)
@pytest.mark.parametrize("method", MEAN_STRESS_METHODS)
def test_compiled_damage_equals_the_composed_functions(method: str, compressive_mean: str, sn_kind: str):
    model = FatigueModel(
        HotSpotSet.load(), sn_kind=sn_kind, mean_stress_method=method, compressive_mean=compressive_mean
    )
    n_hot_spots, n_planes = model.shape
    below_yield = 0.95 * min(m.yield_strength for m in model.materials.values())  # no static failure
    cycles = random_cycles(n_hot_spots * n_planes, 20_000, len(method) * 7 + len(sn_kind), below_yield)
    expected = composed_damage(model, cycles)
    assert np.count_nonzero(expected) > n_hot_spots  # the case damages: the comparison can fail
    # cycles under the damage floor are skipped: at most DAMAGE_FLOOR each
    np.testing.assert_allclose(model.cycle_damage(cycles), expected, rtol=1e-13, atol=cycles.count.sum() * DAMAGE_FLOOR)


@pytest.mark.parametrize("sn_kind", SN_KINDS)
def test_the_floor_ratio_is_where_one_cycle_damages_by_the_floor(sn_kind: str):
    for curve in FatigueModel(HotSpotSet.load(), sn_kind=sn_kind).sn_curves:
        ratio = negligible_ratio(curve.knee_cycles, curve.slope_below)
        if np.isinf(curve.slope_below):
            assert ratio == 1.0 and curve.damage(0.999 * curve.knee_amplitude, 1.0) == 0.0
        else:
            damage = curve.damage(ratio * curve.knee_amplitude, 1.0)
            assert 0.0 < ratio < 1.0 and damage == pytest.approx(DAMAGE_FLOOR, rel=1e-9)


def test_noise_cycles_under_the_floor_add_nothing_and_the_rest_is_exact():
    model = FatigueModel(HotSpotSet.load(), compressive_mean="formula", mean_stress_method="none")
    n_hot_spots, n_planes = model.shape
    cycles = random_cycles(n_hot_spots * n_planes, 5_000, seed=9, mean_limit=0.0)
    curve = model.sn_curves[0]
    floor = negligible_ratio(curve.knee_cycles, curve.slope_below) * curve.knee_amplitude
    tiny = cycles.channel < n_planes  # hot spot 0: every cycle just under the floor
    cycles.stress_range[tiny] = 2 * 0.99 * floor
    damage = model.cycle_damage(cycles)
    assert (damage[0] == 0.0).all() and composed_damage(model, cycles)[0].max() > 0.0
    np.testing.assert_allclose(damage[1:], composed_damage(model, cycles)[1:], rtol=1e-13, atol=0)


def test_a_mean_at_the_ultimate_strength_is_a_static_failure_not_damage():
    model = FatigueModel(HotSpotSet.load())
    n_hot_spots, n_planes = model.shape
    cycles = random_cycles(n_hot_spots * n_planes, 1_000, seed=3, mean_limit=10 * MPA)
    ultimate = max(m.ultimate_strength for m in model.materials.values())
    cycles.mean_stress[-1] = 2 * ultimate
    with pytest.raises(MeanStressError, match="static failure"):
        model.cycle_damage(cycles)


def test_gerber_with_the_formula_refuses_a_compressive_mean_beyond_the_ultimate_strength():
    model = FatigueModel(HotSpotSet.load(), mean_stress_method="gerber", compressive_mean="formula")
    n_hot_spots, n_planes = model.shape
    cycles = random_cycles(n_hot_spots * n_planes, 1_000, seed=4, mean_limit=10 * MPA)
    cycles.mean_stress[0] = -2 * max(m.ultimate_strength for m in model.materials.values())
    with pytest.raises(MeanStressError, match="Gerber"):
        model.cycle_damage(cycles)
    neglect = FatigueModel(HotSpotSet.load(), mean_stress_method="gerber")  # the mean taken as zero: no failure
    assert np.isfinite(neglect.cycle_damage(cycles)).all()


@pytest.mark.parametrize(("option", "value"), [("mean_stress_method", "goodmann"), ("compressive_mean", "ignore")])
def test_an_unknown_correction_is_refused_when_the_model_is_built(option: str, value: str):
    with pytest.raises(ValueError, match="one of"):
        FatigueModel(HotSpotSet.load(), **{option: value})
