"""Rainflow counting (ASTM E1049-85 §5.4.4, three-point method), batch and streaming.

A cycle is reported by its ``stress_range`` (peak to valley, Pa), ``mean_stress`` (Pa) and
``count`` (1.0 full cycle, 0.5 half cycle); ``stress_amplitude`` is half the range.

One compiled pass per channel (numba) runs ASTM's stack on the samples as they come: a sample
equal to the last point is a plateau (skipped), one that carries on in the last point's
direction replaces it (the last point was no reversal), any other is pushed; after each push
the three-point rule closes a full cycle when the newest range is at least the one before it,
or a half cycle when that range holds the starting point (ASTM's "Y contains the starting
point"). The result equals the ``rainflow`` package, which extracts the reversals first, in
ranges, means and counts: a replaced point could only ever have closed fewer cycles than its
replacement closes. Cycles come out channel by channel (channel order), each channel's in
closing order.

Streaming: the residue of a channel (its unclosed turning points, the last one being the last
sample seen) is the whole state. Counting ``residue + next samples`` gives exactly the cycles
that counting the concatenated history at once would give, so damage accumulated flight by
flight equals damage of the whole history. Closed cycles are final; the residue's half cycles
are counted only when a result is reported (:func:`residue_cycles`).

Two deliberate differences from ``rainflow`` 3.2 on degenerate input: a constant series has no
cycle (``rainflow`` reports one half cycle of zero range) and a two-sample series has one half
cycle (``rainflow`` reports none).
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from models.compiled import kernel

#: version of the JSON form of :class:`RainflowState`
STATE_VERSION = 1
STATE_FORMAT = "gearlife.rainflow_state"
#: channels whose plane stress is made and counted together (keeps a block in cache)
CHANNEL_BLOCK = 64


@dataclass(frozen=True)
class Cycles:
    """Counted cycles; all arrays have one entry per cycle.

    - ``stress_range``: peak-to-valley range, Pa (>= 0).
    - ``mean_stress``: (peak + valley) / 2, Pa.
    - ``count``: 1.0 for a full cycle, 0.5 for a half cycle.
    - ``channel``: index of the stress channel the cycle belongs to (0 for a single series).
    """

    stress_range: np.ndarray
    mean_stress: np.ndarray
    count: np.ndarray
    channel: np.ndarray

    @property
    def stress_amplitude(self) -> np.ndarray:
        """Half the stress range, Pa."""
        return 0.5 * self.stress_range

    def __len__(self) -> int:
        return int(self.count.size)

    @classmethod
    def from_extremes(cls, start: np.ndarray, end: np.ndarray, count: np.ndarray, channel: np.ndarray) -> Cycles:
        """Cycles from the stress at their two turning points, Pa."""
        stress_range = np.subtract(start, end)
        np.abs(stress_range, out=stress_range)
        mean_stress = np.add(start, end)
        mean_stress *= 0.5
        return cls(stress_range, mean_stress, count, channel)

    @classmethod
    def concatenate(cls, parts: list[Cycles]) -> Cycles:
        """All cycles of ``parts`` in one set."""
        return cls(*(np.concatenate([getattr(p, f) for p in parts]) for f in cls.__dataclass_fields__))


def _check_finite(values: np.ndarray) -> None:
    if not np.isfinite(values.sum()):
        raise ValueError("stress history contains NaN or infinite values")


def turning_points(series: np.ndarray) -> np.ndarray:
    """Turning points (reversals) of a 1-D series, in order, same unit as the series.

    Plateaus count once; the first and the last sample are always turning points.
    Raises ValueError on NaN or infinite samples.
    """
    x = np.asarray(series, dtype=np.float64).ravel()
    if x.size == 0:
        return x
    _check_finite(x)
    repeated = x[1:] == x[:-1]
    if repeated.any():
        x = np.compress(np.concatenate(([True], ~repeated)), x)
    if x.size < 3:
        return x
    rising = x[1:] > x[:-1]
    keep = np.empty(x.size, dtype=bool)
    keep[0] = keep[-1] = True
    np.not_equal(rising[:-1], rising[1:], out=keep[1:-1])
    return np.compress(keep, x)


def _residue_half_cycles(values: np.ndarray, first: np.ndarray, channel: np.ndarray) -> Cycles:
    k = np.flatnonzero(~first[1:])
    return Cycles.from_extremes(values[k], values[k + 1], np.full(k.size, 0.5), channel[k])


@kernel(nogil=True)
def _count_block(
    block: np.ndarray,
    first_channel: int,
    residue_values: np.ndarray,
    residue_offsets: np.ndarray,
    residue_out: np.ndarray,
    residue_lengths: np.ndarray,
    at_residue: int,
    stress_range: np.ndarray,
    mean_stress: np.ndarray,
    count: np.ndarray,
    channel: np.ndarray,
    at_cycle: int,
    with_residue: bool,
) -> tuple[int, int]:
    """Count each row of ``block`` (channels ``first_channel, ...``) after its residue: new
    residues go to ``residue_out`` from ``at_residue`` (lengths into ``residue_lengths``), closed
    cycles (and, ``with_residue``, the residue's half cycles) to the cycle arrays from
    ``at_cycle``; returns both ends.

    Per channel, first the reversals (in place after the residue, without branches: a plateau
    or a sample carrying on overwrites the last point), then ASTM's stack over them."""
    one, two = np.uint64(1), np.uint64(2)  # unsigned indices: no negative-index checks in the loops
    for row in range(block.shape[0]):
        c = first_channel + row
        samples = block[row]
        stack = residue_out[at_residue:]
        ranges, means, counts = stress_range[at_cycle:], mean_stress[at_cycle:], count[at_cycle:]
        r = residue_offsets[c + 1] - residue_offsets[c]
        stack[:r] = residue_values[residue_offsets[c] : residue_offsets[c + 1]]
        if r == 0:
            last, rising, t0 = np.uint64(0), 0, 1
            stack[0] = samples[0]
        else:
            last, t0 = np.uint64(r - 1), 0
            rising = 0 if r == 1 else (1 if stack[r - 1] > stack[r - 2] else -1)
        for t in range(t0, samples.size):
            v = samples[t]
            d = v - stack[last]
            step = (d > 0) - (d < 0)
            turn = (step != 0) & (step != rising)
            last += np.uint64(turn)
            stack[last] = v
            rising += turn * (step - rising)
        # ASTM's stack, stack[:size]: the residue without its last point (which the samples may have
        # moved) is reduced already; push the reversals from there
        size = np.uint64(max(r - 1, 0))
        q, k = size, np.uint64(0)
        while q <= last:
            v = stack[q]
            q += one
            stack[size] = v
            size += one
            while size >= 3:
                start, end = stack[size - 3], stack[size - 2]
                if abs(v - end) < abs(end - start):
                    break
                ranges[k] = abs(start - end)
                means[k] = (start + end) * 0.5
                if size == 3:  # the range holds the starting point: a half cycle, the start goes
                    counts[k] = 0.5
                    stack[0] = end
                    size -= one
                else:
                    counts[k] = 1.0
                    size -= two
                stack[size - one] = v
                k += one
        if with_residue:
            for i in range(size - one):
                ranges[k] = abs(stack[i] - stack[i + 1])
                means[k] = (stack[i] + stack[i + 1]) * 0.5
                counts[k] = 0.5
                k += one
        closed = int(k)
        channel[at_cycle : at_cycle + closed] = c
        residue_lengths[c] = size
        at_residue += int(size)
        at_cycle += closed
    return at_residue, at_cycle


class CountBuffers:
    """Output arrays of the compiled count, grown as needed and reused from one count to the next.

    Reusing them spares a caller that counts flight after flight the page faults of fresh large
    arrays; cycles counted into them are views, valid until the buffers count again. One thread each.
    """

    def __init__(self, capacity: int = 0) -> None:
        self.residue = np.empty(capacity)
        self.stress_range = np.empty(capacity)
        self.mean_stress = np.empty(capacity)
        self.count = np.empty(capacity)
        self.channel = np.empty(capacity, dtype=np.int64)

    def reserve(self, residue: int, cycles: int, residue_used: int, cycles_used: int) -> None:
        """Room for ``residue`` residue points and ``cycles`` cycles, keeping what is used so far."""
        self.residue = _grown(self.residue, residue_used, residue)
        for name in ("stress_range", "mean_stress", "count", "channel"):
            setattr(self, name, _grown(getattr(self, name), cycles_used, cycles))

    def trim(self, residue: int, cycles: int) -> None:
        """Shrink every array to what is used, in place (the spare capacity goes back, nothing is copied)."""
        self.residue.resize(residue, refcheck=False)
        for name in ("stress_range", "mean_stress", "count", "channel"):
            getattr(self, name).resize(cycles, refcheck=False)


def _grown(values: np.ndarray, used: int, needed: int) -> np.ndarray:
    if values.size >= needed:
        return values
    bigger = np.empty(max(needed, 2 * values.size), dtype=values.dtype)
    bigger[:used] = values[:used]
    return bigger


def _count(
    state: RainflowState, blocks: Iterable[np.ndarray], buffers: CountBuffers | None, with_residue: bool = False
) -> tuple[RainflowState, Cycles]:
    """:func:`advance_blocks` into ``buffers`` (fresh ones, trimmed to size, if None); ``with_residue``:
    the cycles include the new residue's half cycles."""
    own = buffers is None
    out = CountBuffers() if buffers is None else buffers
    n_channels = state.n_channels
    lengths = np.zeros(n_channels, dtype=np.int64)
    at_residue = at_cycle = first_channel = 0
    for block in blocks:
        samples = np.ascontiguousarray(block, dtype=np.float64)
        _check_finite(samples)
        m = samples.shape[0]
        if first_channel + m > n_channels:
            raise ValueError(f"blocks cover more than the state's {n_channels} channels")
        # every closed cycle takes at least one point off its stack: at most as many cycles as points
        incoming = int(state.offsets[first_channel + m] - state.offsets[first_channel]) + samples.size
        if own and first_channel == 0:  # all blocks alike: size the fresh arrays once
            incoming = state.residue_values.size + n_channels * samples.shape[1]
        out.reserve(at_residue + incoming, at_cycle + incoming, at_residue, at_cycle)
        at_residue, at_cycle = _count_block(
            samples, first_channel, state.residue_values, state.offsets, out.residue, lengths, at_residue,
            out.stress_range, out.mean_stress, out.count, out.channel, at_cycle, with_residue,
        )  # fmt: skip
        first_channel += m
    if first_channel != n_channels:
        raise ValueError(f"blocks cover {first_channel} channels, the state {n_channels}")
    if own:
        out.trim(at_residue, at_cycle)
    offsets = np.concatenate(([0], np.cumsum(lengths)))
    closed = Cycles(
        out.stress_range[:at_cycle], out.mean_stress[:at_cycle], out.count[:at_cycle], out.channel[:at_cycle]
    )
    return RainflowState(out.residue[:at_residue], offsets), closed


def count_cycles(series: np.ndarray) -> Cycles:
    """All cycles of a 1-D stress series (Pa): closed cycles, then the residue as half cycles.

    >>> c = count_cycles([-2, 1, -3, 5, -1, 3, -4, 4, -2])
    >>> sorted(zip(c.stress_range.tolist(), c.count.tolist()))[:3]
    [(3.0, 0.5), (4.0, 0.5), (4.0, 1.0)]
    """
    x = np.asarray(series, dtype=np.float64).reshape(1, -1)
    if x.size == 0:
        return residue_cycles(RainflowState.empty(1))
    return _count(RainflowState.empty(1), [x], None, with_residue=True)[1]


@dataclass(frozen=True)
class RainflowState:
    """Streaming rainflow state of ``n_channels`` stress channels: each channel's residue.

    ``residue_values`` holds the residues end to end (Pa); channel ``c`` owns
    ``residue_values[offsets[c]:offsets[c + 1]]``. A residue alternates peak and valley with
    strictly decreasing ranges; its last point is the last sample seen. Immutable: use
    :func:`advance` to get the next state.
    """

    residue_values: np.ndarray
    offsets: np.ndarray

    def __post_init__(self) -> None:
        for name, dtype in (("residue_values", np.float64), ("offsets", np.int64)):
            a = np.array(getattr(self, name), dtype=dtype)
            a.flags.writeable = False
            object.__setattr__(self, name, a)
        if self.offsets.ndim != 1 or self.offsets.size < 1 or self.offsets[0] != 0:
            raise ValueError("offsets must start at 0")
        if np.any(np.diff(self.offsets) < 0) or self.offsets[-1] != self.residue_values.size:
            raise ValueError("offsets must be non-decreasing and end at the number of values")
        _check_finite(self.residue_values)

    @classmethod
    def empty(cls, n_channels: int) -> RainflowState:
        """State of ``n_channels`` channels that have seen no sample yet."""
        return cls(np.empty(0), np.zeros(n_channels + 1, dtype=np.int64))

    @property
    def n_channels(self) -> int:
        return int(self.offsets.size - 1)

    def residue(self, channel: int) -> np.ndarray:
        """Turning points of one channel's residue, Pa."""
        return self.residue_values[self.offsets[channel] : self.offsets[channel + 1]]

    def to_json(self) -> dict[str, Any]:
        """Plain-JSON form (lists of floats, with format and version); lossless."""
        return {
            "format": STATE_FORMAT,
            "version": STATE_VERSION,
            "residues": [self.residue(c).tolist() for c in range(self.n_channels)],
        }

    @classmethod
    def from_json(cls, document: dict[str, Any] | str) -> RainflowState:
        """Inverse of :meth:`to_json`; accepts the dict or its JSON text."""
        data: dict[str, Any] = json.loads(document) if isinstance(document, str) else document
        if data.get("format") != STATE_FORMAT or data.get("version") != STATE_VERSION:
            raise ValueError(
                f"not a {STATE_FORMAT} version {STATE_VERSION} document: "
                f"format={data.get('format')!r}, version={data.get('version')!r}"
            )
        residues = [np.asarray(r, dtype=np.float64) for r in data["residues"]]
        lengths = [r.size for r in residues]
        return cls(
            np.concatenate(residues) if residues else np.empty(0),
            np.concatenate(([0], np.cumsum(lengths, dtype=np.int64))),
        )

    def _layout(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        first = np.zeros(self.residue_values.size, dtype=bool)
        lengths = np.diff(self.offsets)
        first[self.offsets[:-1][lengths > 0]] = True
        channel = np.repeat(np.arange(self.n_channels, dtype=np.int64), lengths)
        return self.residue_values.copy(), first, channel


def advance(state: RainflowState, stress_history: np.ndarray) -> tuple[RainflowState, Cycles]:
    """Add samples to a streaming count: ``(state, stress) -> (new_state, closed_cycles)``.

    ``stress_history``: (n_samples, n_channels) stress, Pa (a 1-D array is one channel).
    Pure: ``state`` is not modified, so a retried call with the same input gives the same
    result. The closed cycles are final; the residue of ``new_state`` holds the rest.
    """
    stress = np.asarray(stress_history, dtype=np.float64)
    if stress.ndim == 1:
        stress = stress[:, None]
    if stress.shape[1] != state.n_channels:
        raise ValueError(f"stress has {stress.shape[1]} channels, the state {state.n_channels}")
    if stress.shape[0] == 0:
        return state, residue_cycles(RainflowState.empty(0))
    blocks = (stress[:, c : c + CHANNEL_BLOCK].T for c in range(0, state.n_channels, CHANNEL_BLOCK))
    return advance_blocks(state, blocks)


def advance_blocks(
    state: RainflowState, blocks: Iterable[np.ndarray], buffers: CountBuffers | None = None
) -> tuple[RainflowState, Cycles]:
    """:func:`advance` with the stress given as consecutive channel blocks.

    ``blocks``: iterable of (channels_in_block, n_samples) arrays, Pa, channel 0 first, all
    with the same (non-zero) number of samples, covering every channel of ``state``. The closed
    cycles come in channel order. With ``buffers`` they are views into them (see
    :class:`CountBuffers`); without, arrays of their own.
    """
    return _count(state, blocks, buffers)


def residue_cycles(state: RainflowState) -> Cycles:
    """The residue of every channel as half cycles (counted when a result is reported)."""
    return _residue_half_cycles(*state._layout())
