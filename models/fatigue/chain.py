"""The per-flight fatigue chain of one gear component: loads -> plane stress -> streaming
rainflow -> mean-stress correction -> S-N -> Miner damage per hot spot and plane (paper §2).

Build a :class:`FatigueModel` once and reuse it: it holds the σ_φ-per-unit-load matrix of
every (hot spot, plane) channel, so a flight costs one matrix product plus the counting.

By default each hot spot is assessed on its design S-N curve (:mod:`models.fatigue.design`:
the material's specimen curve knocked down for the hot spot's surface finish, size and notch),
with scatter left to the scatter factor SF; ``sn_basis="specimen"`` uses the smooth-specimen
curve of the material instead (for comparison only: it overstates life, up to 1e5-fold here).
"""

from __future__ import annotations

import struct
import threading
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field

import numpy as np

from models.fatigue.design import SURFACE_FINISHES, SurfaceFinish, design_sn_curve
from models.fatigue.hotspots import HotSpotSet
from models.fatigue.kernels import accumulate_cycle_damage, negligible_ratio
from models.fatigue.life import DEFAULT_SCATTER_FACTOR, RemainingLife, remaining_flight_cycles
from models.fatigue.materials import MATERIALS, Material
from models.fatigue.meanstress import (
    MEAN_STRESS_METHODS,
    check_correction,
    check_mean_stress_range,
    correction_parameter,
)
from models.fatigue.rainflow import (
    CHANNEL_BLOCK,
    CountBuffers,
    Cycles,
    RainflowState,
    advance_blocks,
    residue_cycles,
)
from models.fatigue.sn import SNCurve
from models.fatigue.stress import (
    DEFAULT_PLANE_STEP_DEG,
    LoadCase,
    LoadEvent,
    channel_stress,
    load_case_stress,
    plane_angles,
    plane_projection,
    plane_unit_stress,
)

#: S-N bases of :class:`FatigueModel`: per-hot-spot design curve, or the material's specimen curve
SN_BASES = ("design", "specimen")
#: binary form of a streaming state (:func:`pack_streaming_state`): magic and layout version
STREAMING_STATE_MAGIC, STREAMING_STATE_LAYOUT = b"GLSS", 1
#: header: magic, layout, channels, residue values, hot spots, planes (little-endian)
_STREAMING_STATE_HEADER = struct.Struct("<4sIQQII")


@dataclass(frozen=True)
class FlightDamage:
    """One flight's contribution: the next rainflow state and the closed cycles' damage.

    ``damage`` (n_hot_spots, n_planes): Miner damage of the cycles this flight closed; sum it
    flight by flight. ``n_closed_cycles``: full and half cycles closed, over all channels.
    """

    state: RainflowState
    damage: np.ndarray
    n_closed_cycles: int


@dataclass(frozen=True)
class GearAssessment:
    """Damage of a component and what governs it (eq. 4, 5) with its remaining life (eq. 6-8).

    - ``damage`` (n_hot_spots, n_planes): closed cycles plus the residue's half cycles.
    - ``hot_spot_damage`` (n_hot_spots,): worst plane of each hot spot.
    - ``gear_damage``: D_LG, the worst hot spot and plane.
    - ``governing_hot_spot``, ``governing_plane_deg``: where D_LG occurs.
    - ``remaining``: fatigue index and remaining flight cycles.
    """

    damage: np.ndarray
    hot_spot_damage: np.ndarray
    gear_damage: float
    governing_hot_spot: str
    governing_plane_deg: float
    remaining: RemainingLife


@dataclass(frozen=True)
class FatigueModel:
    """Fatigue model of one gear component's hot spots.

    - ``hot_spots``: unit-load stresses, material and design factors of every hot spot.
    - ``materials``: material data by name (default :data:`MATERIALS`).
    - ``sn_basis``: ``"design"`` (default): each hot spot's design S-N curve from its material
      and :class:`~models.fatigue.design.DesignFactors` (every hot spot needs them);
      ``"specimen"``: the material's smooth-specimen curve (design factors ignored).
    - ``finishes``: surface finishes by name (default
      :data:`~models.fatigue.design.SURFACE_FINISHES`).
    - ``sn_kind``: S-N form, one of :data:`models.fatigue.sn.SN_KINDS`; Haibach by default,
      since under variable-amplitude loading an endurance limit is not conservative.
    - ``mean_stress_method``, ``compressive_mean``: see :mod:`models.fatigue.meanstress`.
    - ``plane_step_deg``: critical-plane step, degrees (planes over [0°, 180°)).
    - ``load_cases``: None for full superposition of the six loads (default); else the
      paper's load cases by name, and each flight then needs its load events.

    Built: ``sn_curves``, the S-N curve of every hot spot (hot-spot order) that damage uses.
    Build once and reuse: :meth:`flight` counts into buffers the model keeps per thread.
    """

    hot_spots: HotSpotSet
    materials: Mapping[str, Material] = field(default_factory=lambda: dict(MATERIALS))
    sn_basis: str = "design"
    finishes: Mapping[str, SurfaceFinish] = field(default_factory=lambda: dict(SURFACE_FINISHES))
    sn_kind: str = "haibach"
    mean_stress_method: str = "goodman"
    compressive_mean: str = "neglect"
    plane_step_deg: float = DEFAULT_PLANE_STEP_DEG
    load_cases: Mapping[str, LoadCase] | None = None
    sn_curves: tuple[SNCurve, ...] = field(init=False, repr=False, compare=False)
    _plane_weights: np.ndarray = field(init=False, repr=False, compare=False)
    _curve_runs: tuple[tuple[int, int, Material, SNCurve], ...] = field(init=False, repr=False, compare=False)
    _buffers: threading.local = field(init=False, repr=False, compare=False, default_factory=threading.local)

    def __post_init__(self) -> None:
        missing = set(self.hot_spots.materials) - set(self.materials)
        if missing:
            raise ValueError(f"no material data for {sorted(missing)}")
        check_correction(self.mean_stress_method, self.compressive_mean)
        angles = plane_angles(self.plane_step_deg)
        weights = plane_unit_stress(self.hot_spots.unit_stress, angles)
        object.__setattr__(self, "_plane_weights", weights.reshape(-1, weights.shape[-1]))
        curves = self._hot_spot_curves()
        object.__setattr__(self, "sn_curves", tuple(curve for _, curve in curves))
        # consecutive hot spots on one material and curve: their cycles are one slice, damaged in one go
        starts = [i for i in range(len(curves)) if i == 0 or curves[i] != curves[i - 1]]
        runs = tuple(
            (a, b, self.materials[curves[a][0]], curves[a][1]) for a, b in zip(starts, [*starts[1:], len(curves)])
        )
        object.__setattr__(self, "_curve_runs", runs)

    def _hot_spot_curves(self) -> list[tuple[str, SNCurve]]:
        """(material name, S-N curve) of every hot spot under ``sn_basis``."""
        spots = self.hot_spots
        if self.sn_basis == "specimen":
            return [(m, SNCurve.for_material(self.materials[m], self.sn_kind)) for m in spots.materials]
        if self.sn_basis != "design":
            raise ValueError(f"unknown sn_basis {self.sn_basis!r}; one of {SN_BASES}")
        factors = [d for d in spots.design if d is not None]
        if len(factors) != len(spots.design):
            bare = [n for n, d in zip(spots.names, spots.design) if d is None]
            raise ValueError(
                f"{len(bare)} hot spots have no design factors (a version-1 file?), first "
                f"{bare[0]!r}: add them or use sn_basis='specimen'"
            )
        return [
            (m, design_sn_curve(self.materials[m], d.knock_down(self.materials[m], self.finishes), self.sn_kind))
            for m, d in zip(spots.materials, factors)
        ]

    @property
    def plane_angles_deg(self) -> np.ndarray:
        """The candidate plane angles φ, degrees."""
        return np.rad2deg(plane_angles(self.plane_step_deg))

    @property
    def shape(self) -> tuple[int, int]:
        """(n_hot_spots, n_planes) of the damage arrays."""
        return len(self.hot_spots), self.plane_angles_deg.size

    def new_state(self) -> RainflowState:
        """Rainflow state of a component that has not flown yet."""
        return RainflowState.empty(self.shape[0] * self.shape[1])

    def plane_stress_blocks(
        self, axle_load: np.ndarray, load_events: list[LoadEvent] | None = None, reuse: bool = False
    ) -> Iterator[np.ndarray]:
        """σ_φ of the (hot spot, plane) channels in blocks of channels, each
        (channels_in_block, n_samples), Pa; channel = hot_spot · n_planes + plane.

        ``axle_load`` (n, 6): Fx, Fy, Fz (N), Mx, My, Mz (N·m). Under superposition, samples
        that repeat the previous load row exactly are dropped first (they add no turning point).
        ``reuse``: every block is one array of this thread, overwritten by the next block (for a
        consumer done with each block before it takes the next, as :meth:`flight`; spares the page
        faults of a fresh array per block).
        """
        loads = np.asarray(axle_load, dtype=np.float64)
        if loads.ndim != 2 or loads.shape[1] != 6:
            raise ValueError(f"axle_load must have shape (n, 6), got {loads.shape}")
        if self.load_cases is not None:
            if load_events is None:
                raise ValueError("this model maps load events to load cases: give load_events")
            tensor = load_case_stress(loads, load_events, self.load_cases)
            plane = tensor @ plane_projection(plane_angles(self.plane_step_deg))
            stress = np.ascontiguousarray(plane.reshape(loads.shape[0], -1).T)
            for c in range(0, stress.shape[0], CHANNEL_BLOCK):
                yield stress[c : c + CHANNEL_BLOCK]
            return
        if loads.shape[0] > 1:
            changed = np.concatenate(([True], (loads[1:] != loads[:-1]).any(axis=1)))
            if not changed.all():
                loads = loads[changed]
        loads_t = np.ascontiguousarray(loads.T)
        if reuse:
            size = CHANNEL_BLOCK * loads_t.shape[1]
            block = getattr(self._buffers, "stress", np.empty(0))
            if block.size < size:
                block = self._buffers.stress = np.empty(size)
        for c in range(0, self._plane_weights.shape[0], CHANNEL_BLOCK):
            weights = self._plane_weights[c : c + CHANNEL_BLOCK]
            shape = (weights.shape[0], loads_t.shape[1])
            out = block[: shape[0] * shape[1]].reshape(shape) if reuse else np.empty(shape)
            yield channel_stress(weights, loads_t, out)

    def plane_stress(self, axle_load: np.ndarray, load_events: list[LoadEvent] | None = None) -> np.ndarray:
        """σ_φ histories (n_samples, n_hot_spots, n_planes), Pa, of the given loads."""
        stress = np.concatenate(list(self.plane_stress_blocks(axle_load, load_events)))
        return stress.T.reshape(-1, *self.shape)

    def cycle_damage(self, cycles: Cycles) -> np.ndarray:
        """Miner damage of cycles summed per channel, (n_hot_spots, n_planes)."""
        n_hot_spots, n_planes = self.shape
        channel = cycles.channel
        if channel.size > 1 and not (channel[1:] >= channel[:-1]).all():  # not in channel order (concatenated)
            order = np.argsort(channel, kind="stable")
            cycles = Cycles(*(getattr(cycles, f).take(order) for f in Cycles.__dataclass_fields__))
            channel = cycles.channel
        # a run of hot spots on one curve has consecutive channels: its cycles are one slice, one compiled pass
        bounds = np.searchsorted(channel, np.arange(n_hot_spots + 1) * n_planes).tolist()
        damage = np.zeros(n_hot_spots * n_planes)
        method, neglect = MEAN_STRESS_METHODS.index(self.mean_stress_method), self.compressive_mean == "neglect"
        for first, stop, material, sn_curve in self._curve_runs:
            lowest, highest = accumulate_cycle_damage(
                cycles.stress_range, cycles.mean_stress, cycles.count, channel, bounds[first], bounds[stop],
                first * n_planes, method, correction_parameter(material, self.mean_stress_method), neglect,
                sn_curve.knee_amplitude, sn_curve.knee_cycles, sn_curve.slope, sn_curve.slope_below,
                negligible_ratio(sn_curve.knee_cycles, sn_curve.slope_below),
                damage[first * n_planes : stop * n_planes],
            )  # fmt: skip
            check_mean_stress_range(lowest, highest, material, self.mean_stress_method, self.compressive_mean)
        return damage.reshape(self.shape)

    def flight(
        self,
        state: RainflowState,
        axle_load: np.ndarray,
        load_events: list[LoadEvent] | None = None,
    ) -> FlightDamage:
        """Add one flight: ``(state S, loads) -> (state S', closed-cycle damage)``. Pure."""
        if state.n_channels != self.shape[0] * self.shape[1]:
            raise ValueError("state does not belong to this model (channel count differs)")
        if len(axle_load) == 0:
            return FlightDamage(state, np.zeros(self.shape), 0)
        buffers = getattr(self._buffers, "count", None)
        if buffers is None:
            buffers = self._buffers.count = CountBuffers()
        blocks = self.plane_stress_blocks(axle_load, load_events, reuse=True)
        next_state, closed = advance_blocks(state, blocks, buffers)
        return FlightDamage(next_state, self.cycle_damage(closed), len(closed))

    def assess(
        self,
        closed_damage: np.ndarray,
        state: RainflowState,
        flight_cycles: int,
        scatter_factor: float = DEFAULT_SCATTER_FACTOR,
        damage_rate: float = 1.0,
    ) -> GearAssessment:
        """Damage so far (closed cycles + the residue's half cycles) and remaining life.

        ``closed_damage`` (n_hot_spots, n_planes): sum of the flights' ``damage``;
        ``flight_cycles``: flights flown so far.
        """
        damage = np.asarray(closed_damage, dtype=np.float64) + self.cycle_damage(residue_cycles(state))
        worst = np.unravel_index(np.argmax(damage), damage.shape)
        gear_damage = float(damage[worst])
        return GearAssessment(
            damage=damage,
            hot_spot_damage=damage.max(axis=1),
            gear_damage=gear_damage,
            governing_hot_spot=self.hot_spots.names[worst[0]],
            governing_plane_deg=float(self.plane_angles_deg[worst[1]]),
            remaining=remaining_flight_cycles(gear_damage, flight_cycles, scatter_factor, damage_rate),
        )


def pack_streaming_state(state: RainflowState, closed_damage: np.ndarray) -> bytes:
    """A component's streaming state (rainflow residues and closed-cycle damage per hot spot and plane) as
    bytes, lossless: :data:`_STREAMING_STATE_HEADER`, then the channel offsets (int64, ``n_channels + 1``),
    the residues end to end (float64, Pa) and the damage row-major (float64), all little-endian."""
    damage = np.asarray(closed_damage, dtype=np.float64)
    if damage.ndim != 2:
        raise ValueError(f"closed damage must be (n_hot_spots, n_planes), got shape {damage.shape}")
    header = _STREAMING_STATE_HEADER.pack(
        STREAMING_STATE_MAGIC,
        STREAMING_STATE_LAYOUT,
        state.n_channels,
        state.residue_values.size,
        *damage.shape,
    )
    return b"".join(
        (
            header,
            state.offsets.astype("<i8", copy=False).tobytes(),
            state.residue_values.astype("<f8", copy=False).tobytes(),
            damage.astype("<f8", copy=False).tobytes(),
        )
    )


def unpack_streaming_state(blob: bytes) -> tuple[RainflowState, np.ndarray]:
    """Inverse of :func:`pack_streaming_state`: the rainflow state and a writable copy of the closed damage."""
    size = _STREAMING_STATE_HEADER.size
    if len(blob) < size:
        raise ValueError("not a streaming state: too short")
    magic, layout, channels, values, hot_spots, planes = _STREAMING_STATE_HEADER.unpack_from(blob)
    if magic != STREAMING_STATE_MAGIC or layout != STREAMING_STATE_LAYOUT:
        raise ValueError(f"not a streaming state of layout {STREAMING_STATE_LAYOUT}: {magic!r} layout {layout}")
    if len(blob) != size + 8 * (channels + 1 + values + hot_spots * planes):
        raise ValueError("streaming state of the wrong length for its header")
    offsets = np.frombuffer(blob, "<i8", channels + 1, size)
    residues = np.frombuffer(blob, "<f8", values, size + 8 * (channels + 1))
    damage = np.frombuffer(blob, "<f8", hot_spots * planes, size + 8 * (channels + 1 + values))
    return RainflowState(residues, offsets), damage.reshape(hot_spots, planes).astype(np.float64)
