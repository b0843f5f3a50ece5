"""Rainflow counting against ASTM E1049-85's example and the ``rainflow`` package (oracle)."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
import rainflow
from hypothesis import given, settings
from hypothesis import strategies as st

from models.fatigue import rainflow as rf
from models.fatigue.rainflow import (
    Cycles,
    RainflowState,
    advance,
    count_cycles,
    residue_cycles,
    turning_points,
)

ASTM_SERIES = [-2, 1, -3, 5, -1, 3, -4, 4, -2]


def as_rows(cycles: Cycles) -> np.ndarray:
    """(range, mean, count) rows in a canonical order; every field must have one entry per cycle."""
    assert cycles.channel.size == cycles.stress_range.size == cycles.mean_stress.size == len(cycles)
    rows = np.column_stack([cycles.stress_range, cycles.mean_stress, cycles.count])
    return rows[np.lexsort(rows.T[::-1])]


def oracle_rows(series) -> np.ndarray:
    rows = np.array([c[:3] for c in rainflow.extract_cycles(series)], dtype=float).reshape(-1, 3)
    return rows[np.lexsort(rows.T[::-1])]


def channel_cycles(cycles: Cycles, channel: int) -> Cycles:
    mine = cycles.channel == channel
    return Cycles(*(getattr(cycles, f)[mine] for f in Cycles.__dataclass_fields__))


def test_astm_e1049_example_exact():
    c = count_cycles(ASTM_SERIES)
    per_range: dict[float, float] = {}
    for r, n in zip(c.stress_range, c.count):
        per_range[r] = per_range.get(r, 0.0) + n
    assert per_range == {3.0: 0.5, 4.0: 1.5, 6.0: 0.5, 8.0: 1.0, 9.0: 0.5}
    np.testing.assert_array_equal(c.stress_amplitude, c.stress_range / 2)
    assert len(c) == 7 and c.channel.size == len(c)
    np.testing.assert_array_equal(c.stress_range[c.channel == 0], c.stress_range)


def test_long_growing_start_is_peeled_as_half_cycles():
    # 500 swings of growing range, then shrinking ones: the starting-point rule runs far past its first look-ahead
    k = np.arange(1, 1000)
    x = (-1.0) ** k * np.where(k < 500, k, 1000 - k)
    np.testing.assert_array_equal(as_rows(count_cycles(x)), oracle_rows(x))


def test_three_points_with_a_growing_range_leave_a_two_point_residue():
    state, closed = advance(RainflowState.empty(1), np.array([0.0, 1.0, -3.0]))
    assert state.residue(0).tolist() == [1.0, -3.0]
    assert as_rows(closed).tolist() == [[1.0, 0.5, 0.5]]


def test_state_offsets_are_validated():
    assert RainflowState(np.array([1.0, 2.0, 3.0]), np.array([0, 1, 3])).n_channels == 2
    for offsets in ([1, 3], [0, 2, 1, 3], [0, 2], [], [[0, 3]]):
        with pytest.raises(ValueError, match="offsets"):
            RainflowState(np.array([1.0, 2.0, 3.0]), np.array(offsets, dtype=np.int64))


def test_turning_points_collapse_plateaus_and_keep_ends():
    assert turning_points([1, 1, 2, 2, 2, 0, 0, 3, 3]).tolist() == [1, 2, 0, 3]
    assert turning_points([0, 1, 2, 3]).tolist() == [0, 3]


def test_non_finite_samples_are_an_error():
    with pytest.raises(ValueError, match="NaN"):
        count_cycles([0.0, 1.0, np.nan, 2.0, -1.0])
    with pytest.raises(ValueError, match="NaN"):
        turning_points([np.nan])
    with pytest.raises(ValueError, match="NaN"):
        advance(RainflowState.empty(1), np.array([0.0, np.inf, 1.0]))


def test_degenerate_series_differ_from_rainflow_3_2_as_documented():
    assert len(count_cycles([5.0, 5.0, 5.0])) == 0
    two = count_cycles([0.0, 2.0])
    assert as_rows(two).tolist() == [[2.0, 1.0, 0.5]]


samples = st.lists(st.integers(-6, 6), min_size=3, max_size=80)


@settings(max_examples=300, deadline=None)
@given(samples)
def test_batch_equals_rainflow_package_with_plateaus(values):
    if len(set(values)) == 1:
        return  # rainflow 3.2 reports a zero-range half cycle here (documented difference)
    np.testing.assert_array_equal(as_rows(count_cycles(values)), oracle_rows(values))


def test_random_float_series_equal_rainflow_package():
    rng = np.random.default_rng(7)
    for n in (3, 10, 1000, 20000):
        x = np.cumsum(rng.standard_normal(n))
        x[rng.integers(0, n, n // 10)] = x[0]  # repeated values
        np.testing.assert_array_equal(as_rows(count_cycles(x)), oracle_rows(x))


def test_growing_oscillation_inside_a_large_cycle_equals_rainflow():
    # closes one pair per reversal, deep inside a stack that holds the large cycle's start
    k = np.arange(3000)
    x = np.concatenate(([0.0, 1e4], 5e3 + (-1.0) ** k * (1 + k)))
    np.testing.assert_array_equal(as_rows(count_cycles(x)), oracle_rows(x))
    quiet = np.sin(np.linspace(0, 3, x.size))  # one rise and fall, nothing closes
    columns = np.column_stack([x, quiet, -x])
    state, closed = advance(RainflowState.empty(3), columns)
    every = Cycles.concatenate([closed, residue_cycles(state)])
    for c in range(3):
        expected = oracle_rows(columns[:, c])
        np.testing.assert_array_equal(as_rows(channel_cycles(every, c)), expected)


@settings(max_examples=150, deadline=None)
@given(st.lists(samples, min_size=1, max_size=4))
def test_channels_counted_together_equal_rainflow(columns):
    n = min(len(c) for c in columns)
    history = np.array([c[:n] for c in columns], dtype=float).T
    state, closed = advance(RainflowState.empty(history.shape[1]), history)
    assert np.all(np.diff(closed.channel) >= 0)  # channel order
    every = Cycles.concatenate([closed, residue_cycles(state)])
    for c in range(history.shape[1]):
        if np.ptp(history[:, c]) > 0:
            np.testing.assert_array_equal(as_rows(channel_cycles(every, c)), oracle_rows(history[:, c]))


@settings(max_examples=100, deadline=None)
@given(st.lists(samples, min_size=2, max_size=5), st.integers(1, 4), st.integers(0, 40))
def test_reused_buffers_count_like_fresh_ones(columns, block, capacity):
    """Buffers too small at first, grown block by block, then reused: the same cycles and residues as fresh arrays."""
    n = min(len(c) for c in columns)
    history = np.array([c[:n] for c in columns], dtype=float)
    blocks = [history[c : c + block] for c in range(0, history.shape[0], block)]
    buffers = rf.CountBuffers(capacity)
    state = RainflowState.empty(history.shape[0])
    for _ in range(2):
        fresh_state, fresh = rf.advance_blocks(state, blocks)
        reused_state, reused = rf.advance_blocks(state, blocks, buffers)
        for field in Cycles.__dataclass_fields__:
            np.testing.assert_array_equal(getattr(reused, field), getattr(fresh, field))
        np.testing.assert_array_equal(reused_state.residue_values, fresh_state.residue_values)
        np.testing.assert_array_equal(reused_state.offsets, fresh_state.offsets)
        state = fresh_state


@pytest.mark.parametrize("short", ["constant", "ramp"])
def test_one_or_two_point_channel_beside_others_changes_nothing(short):
    rng = np.random.default_rng(21)
    walk = np.cumsum(rng.standard_normal((300, 2)), axis=0)
    # growing then shrinking swings: only starting-point half cycles close, all in the first pass
    swings = np.array([[0, 0], [1, -1], [-2, 2], [3, -3], [-4, 4], [3, -3], [-2, 2]], dtype=float)
    for at, others in itertools.product(range(3), (walk, swings)):
        column = np.full(len(others), 7.0) if short == "constant" else np.linspace(-3.0, 7.0, len(others))
        columns = np.insert(others, at, column, axis=1)  # the short channel first, between or last
        state, closed = advance(RainflowState.empty(3), columns)
        assert np.array_equal(state.residue(at), turning_points(column)) and not np.any(closed.channel == at)
        every = Cycles.concatenate([closed, residue_cycles(state)])
        assert np.array_equal(every.stress_range[every.channel == at], [np.ptp(column)] if np.ptp(column) else [])
        for c in set(range(3)) - {at}:
            np.testing.assert_array_equal(as_rows(channel_cycles(every, c)), oracle_rows(columns[:, c]))
            np.testing.assert_array_equal(as_rows(channel_cycles(closed, c)), as_rows(_closed_only(columns[:, c])))


def _closed_only(series: np.ndarray) -> Cycles:
    """Closed cycles of one series counted alone."""
    return advance(RainflowState.empty(1), series)[1]


flights = st.lists(
    st.lists(st.tuples(st.integers(-5, 5), st.integers(-5, 5), st.integers(-50, 50)), min_size=1, max_size=30),
    min_size=1,
    max_size=6,
)


@settings(max_examples=200, deadline=None)
@given(flights)
def test_streaming_equals_batch_over_random_flights(flight_list):
    history = np.array([s for f in flight_list for s in f], dtype=float)
    state = RainflowState.empty(3)
    parts = []
    for flight in flight_list:
        state, closed = advance(state, np.array(flight, dtype=float))
        state = RainflowState.from_json(json.loads(json.dumps(state.to_json())))
        parts.append(closed)
    parts.append(residue_cycles(state))
    streamed = Cycles.concatenate(parts)
    for c in range(3):
        column = history[:, c]
        if np.ptp(column) == 0 or column.size < 3:
            continue
        np.testing.assert_array_equal(as_rows(channel_cycles(streamed, c)), oracle_rows(column))


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**32 - 1), st.lists(st.integers(0, 400), max_size=8))
def test_streaming_damage_equals_batch_for_random_split_points(seed, cuts):
    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.standard_normal(400)) * 1e7
    state, parts = RainflowState.empty(1), []
    for piece in np.split(x, sorted(cuts)):
        state, closed = advance(state, piece)
        parts.append(closed)
    streamed = Cycles.concatenate(parts + [residue_cycles(state)])
    batch = count_cycles(x)

    def damage(c: Cycles) -> float:
        return float(np.sum(c.count * (c.stress_amplitude / 1e8) ** 5))

    assert damage(streamed) == pytest.approx(damage(batch), rel=1e-12)
    np.testing.assert_array_equal(as_rows(streamed), as_rows(batch))


def test_ground_air_ground_cycle_spans_flights():
    # Each flight: 0 on the ground, a peak, back to 0; small ripples inside.
    flight = np.array([0.0, 100.0, 90.0, 95.0, 0.0])
    state, closed = RainflowState.empty(1), []
    for _ in range(3):
        state, c = advance(state, flight)
        closed.append(c)
    streamed = Cycles.concatenate(closed + [residue_cycles(state)])
    np.testing.assert_array_equal(as_rows(streamed), oracle_rows(np.tile(flight, 3)))
    assert 100.0 in Cycles.concatenate(closed).stress_range  # closed across the flights


def test_advance_is_pure_and_state_is_immutable():
    state, _ = advance(RainflowState.empty(2), np.array([[0.0, 1.0], [3.0, -2.0], [1.0, 4.0]]))
    before = state.to_json()
    advance(state, np.array([[5.0, 0.0], [-4.0, 2.0]]))
    assert state.to_json() == before
    with pytest.raises(ValueError):
        state.residue_values[0] = 1.0


def test_state_json_is_plain_versioned_and_lossless():
    x = np.random.default_rng(3).standard_normal((50, 4)) * 1e8 / 3
    state, _ = advance(RainflowState.empty(4), x)
    text = json.dumps(state.to_json())
    doc = json.loads(text)
    assert doc["version"] == rf.STATE_VERSION == 1 and doc["format"] == rf.STATE_FORMAT  # stored states say 1
    assert all(isinstance(v, float) for r in doc["residues"] for v in r)
    back = RainflowState.from_json(text)
    np.testing.assert_array_equal(back.residue_values, state.residue_values)
    np.testing.assert_array_equal(back.offsets, state.offsets)
    with pytest.raises(ValueError, match="version"):
        RainflowState.from_json({**doc, "version": 99})


def test_residue_alternates_with_decreasing_ranges():
    x = np.cumsum(np.random.default_rng(5).standard_normal((500, 3)), axis=0)
    state, _ = advance(RainflowState.empty(3), x)
    for c in range(3):
        ranges = np.abs(np.diff(state.residue(c)))
        assert np.all(np.diff(ranges) < 0)
        assert state.residue(c)[-1] == x[-1, c]


def test_advance_rejects_mismatched_channels():
    with pytest.raises(ValueError, match="channels"):
        advance(RainflowState.empty(2), np.zeros((5, 3)))
    with pytest.raises(ValueError, match="cover"):
        rf.advance_blocks(RainflowState.empty(3), [np.zeros((2, 4))])
    state = RainflowState.empty(2)
    same, closed = advance(state, np.zeros((0, 2)))
    assert same is state and len(closed) == 0
