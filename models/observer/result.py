"""What the observer returns, its options and its error (contract: /work/coord/observer-interface.md)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from models.gear.result import AXLE_LOAD_COMPONENTS

#: bump when the result changes for the same input (loads, or loads becoming an ObserverError): an
#: observation stored under another version is not reused. 1.1: an implausible touchdown gross weight
#: or CG is an ObserverError (1.0 turned it into loads). 1.2: angular acceleration low-passed at 20 Hz.
#: 1.3: prescribed phase by velocity Verlet with linearly implicit strut damping (as models.gear). 1.4: at 1 ms.
#: 1.5: free phase by velocity Verlet too, tyre relaxation reset per run; lateral-velocity fit window 0.3-1.0 s
#: (was 0.6), up to 3 Newton trial runs (were 2) stopping below 0.05 m/s; world x axis from the fused heading
#: (was the noisy channel); gear mass matrix reused while the gear coordinates move less than 1 mm / 1 mrad.
#: 1.6: the lateral-velocity fit compares simulated and recorded side force low-passed at 2 Hz (the aliased gear
#: sway of a 20 Hz record biased the crab)
OBSERVER_VERSION = "observer-1.6"


class ObserverError(ValueError):
    """The flight data cannot be observed; the message names the channel, rate or problem."""


@dataclass(frozen=True)
class ObserverOptions:
    """Observer settings; the defaults give the converged, recommended result.

    - ``output_rate`` Hz of the returned load series (the simulation runs at ``1 / time_step``).
    - ``time_step`` s: velocity Verlet with linearly implicit strut damping (``models.gear.dynamics``), in the
      prescribed phase on the gear coordinates only, in the free phase since observer-1.5; at most 1 ms.
      observer-1.4 runs at 1 ms: against the base model (52 scenarios) Fx/Fz impact P95 1.37 / 0.50 % and
      damage ratio median 1.019,
      at 0.5 ms 1.40 / 0.45 % and 1.048, at 0.25 ms the same floor, for 0.63x the CPU of 0.5 ms
      (tests/models/observer/test_accuracy.py checks Fx, Fz within 0.5 % of a quarter step).
    - ``landing_duration`` s simulated from each landing's first contact (clipped to the record).
    - ``wheel_speed_threshold`` rad/s: the free simulation ends when a simulated main wheel passes it,
      aligned with the recorded crossing (paper sec. 4.1, omega_w,th).
    - ``ambient_temperature`` K of the strut gas (not recorded by the standard suite).
    - ``initial_clearance`` m of the lowest main tyre above the runway at the start.
    - ``kinematics``: "fused" corrects the integrated CG velocity by the constant that best fits the
      recorded groundspeed and vertical speed over the landing; "paper" integrates the recorded
      accelerations from the free phase's state only (paper sec. 4.1).
    - ``lateral_velocity``: "side_force" estimates the CG's lateral velocity at contact (crab and
      drift are not recorded by the standard suite) from the recorded side force over a trial run;
      "zero" assumes the CG moves along the heading at contact.
    - ``bounce_gap`` s: weight-on-wheels off for less than this is a bounce of the same landing,
      longer starts a new landing cycle (touch-and-go).
    - ``contact_alignment``: "spin_up" lays the simulated wheel spin-up over the recorded wheel speeds (paper;
      the squat switch without wheel speeds); "radio_altitude" anchors the CG height to the recorded radio
      altitude over the approach (fused kinematics only) and takes contact where the lowest extended tyre
      meets the runway (beyond the paper; falls back to "spin_up" without an altimeter).
    - ``runway``: ``"even"`` or a known longitudinal profile (``models.gear.Runway.from_spec``: a shipped
      profile name or a CSV path) with ``touchdown_distance``, the estimated distance of the main gears' first
      contact from the threshold, m (not in the standard QAR suite: from GPS or the airport's records); the
      observer's x axis along the heading at contact is taken as the runway's (crab <= 5 deg: < 0.4 % of the
      distance rolled).
    """

    output_rate: float = 1000.0
    time_step: float = 1e-3
    landing_duration: float = 3.0
    wheel_speed_threshold: float = 20.0
    ambient_temperature: float = 288.15
    initial_clearance: float = 0.0
    bounce_gap: float = 5.0
    kinematics: Literal["fused", "paper"] = "fused"
    lateral_velocity: Literal["side_force", "zero"] = "side_force"
    contact_alignment: Literal["spin_up", "radio_altitude"] = "spin_up"
    runway: str = "even"
    touchdown_distance: float | None = None


@dataclass(frozen=True)
class GearLoads:
    """Observed axle-midpoint loads of one main gear.

    ``axle_load`` (n, 6) Fx Fy Fz Mx My Mz in N and N m in the gear axle frame (x forward, y left,
    z up along the strut), the load the wheels apply to the gear, as
    ``models.gear.TouchdownSimulation.axle_load``; ``axle_load_body`` the same in airframe body axes
    (x forward, y left, z up); ``time`` (n,) s from file start; ``peaks`` component -> (signed
    value of largest magnitude, its time s).
    """

    position: str
    time: np.ndarray
    axle_load: np.ndarray
    axle_load_body: np.ndarray
    peaks: dict[str, tuple[float, float]]


def load_peaks(time: np.ndarray, load: np.ndarray) -> dict[str, tuple[float, float]]:
    """Signed peak (largest magnitude) and its time per component of ``load`` (n, 6)."""
    if time.size == 0:
        return {}
    index = np.abs(load).argmax(axis=0)
    return {c: (float(load[i, k]), float(time[i])) for k, (c, i) in enumerate(zip(AXLE_LOAD_COMPONENTS, index))}


@dataclass(frozen=True)
class ObservedLanding:
    """One landing cycle: first main-gear weight-on-wheels time s, bounces, loads per main gear.

    ``sink_speed`` m/s (positive down) of the CG at contact from the record, ``normal_load_factor``
    the peak recorded normal acceleration in g around the touchdown, ``gross_weight`` kg.
    """

    touchdown_time: float
    bounced: bool
    gears: dict[str, GearLoads]
    sink_speed: float
    normal_load_factor: float
    gross_weight: float
    contact_time: float  # s from file start, estimated first main-gear tyre contact


@dataclass(frozen=True)
class ObservedLoads:
    """All landing cycles of a flight, the channels used and a JSON-safe data-quality report."""

    landings: list[ObservedLanding]
    channels_used: list[str]
    quality: dict[str, Any]
    observer_version: str
    aircraft_sha256: str
