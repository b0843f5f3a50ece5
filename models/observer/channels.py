"""Preprocessing: the recorded channels the observer reads, in SI, each on its own time base.

Every channel keeps its own rate and offset (sample ``k`` at ``offset + k / frequency``); values
at any instant come from linear interpolation over the valid samples, so channels at different
rates and offsets are aligned in time and masked or non-finite samples (gaps, NaN runs) and
single-sample spikes (:func:`spikes`) are bridged. A required channel missing, without valid samples
or below its minimum rate is an :class:`ObserverError` naming it; a missing optional channel is listed
in the quality report.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from models.flight_data import FlightData
from models.flight_data import parameters as names
from models.flight_data.parameters import G0
from models.observer.definition import AircraftDefinition
from models.observer.result import ObserverError

#: airframe channels the observer needs, with the lowest rate it accepts, Hz. Accelerations: 16 Hz; at the
#: 14 CFR 121 App. M minima (normal 8 Hz, longitudinal/lateral 4 Hz) the point-sampled impact and the aliased
#: gear fore-aft vibration make the loads meaningless (measured at 10 Hz: Fz peak -10 %, Fx nRMS 52 %)
REQUIRED_RATES: dict[str, float] = {
    names.ACCELERATION_NORMAL: 16.0,
    names.ACCELERATION_LONGITUDINAL: 16.0,
    names.ACCELERATION_LATERAL: 16.0,
    names.PITCH: 4.0,
    names.ROLL: 4.0,
    names.HEADING: 1.0,
    names.GROUNDSPEED: 1.0,
    names.VERTICAL_SPEED: 1.0,
    names.GROSS_WEIGHT: 1.0 / 64.0,
}
#: lowest rate of a weight-on-wheels discrete, Hz
WEIGHT_ON_WHEELS_RATE = 4.0
#: optional channels and their lowest useful rate, Hz (body rates are derived from attitudes if absent)
OPTIONAL_RATES: dict[str, float] = {
    names.ROLL_RATE: 4.0,
    names.PITCH_RATE: 4.0,
    names.YAW_RATE: 4.0,
    names.ALTITUDE_RADIO: 1.0,
    names.CENTER_OF_GRAVITY: 1.0 / 64.0,
}
#: lowest rate of a wheel-speed channel used for the spin-up alignment, Hz
WHEEL_SPEED_RATE = 8.0
BODY_RATES = (names.ROLL_RATE, names.PITCH_RATE, names.YAW_RATE)
#: spike limits (SI): a single sample this far off its agreeing neighbours is a recorder/transmission
#: error, not motion (touchdown transients span several samples at >= 8 Hz and do not return at once)
SPIKE_LIMITS: dict[str, float] = {
    names.ACCELERATION_NORMAL: 1.5 * G0,
    names.ACCELERATION_LONGITUDINAL: 1.0 * G0,
    names.ACCELERATION_LATERAL: 1.0 * G0,
    names.PITCH: np.deg2rad(5.0),
    names.ROLL: np.deg2rad(5.0),
    names.HEADING: np.deg2rad(5.0),
    names.PITCH_RATE: np.deg2rad(20.0),
    names.ROLL_RATE: np.deg2rad(20.0),
    names.YAW_RATE: np.deg2rad(20.0),
    names.GROUNDSPEED: 10.0,
    names.VERTICAL_SPEED: 10.0,
    names.ALTITUDE_RADIO: 15.0,
}
#: channels that prescribe the airframe motion: the simulation ends with the first of them
MOTION_CHANNELS = (
    names.ACCELERATION_NORMAL,
    names.ACCELERATION_LONGITUDINAL,
    names.ACCELERATION_LATERAL,
    names.PITCH,
    names.ROLL,
    names.HEADING,
)


@dataclass(frozen=True)
class Series:
    """Valid samples of one channel in SI: ``time`` (n,) s from file start, ``values`` (n,)."""

    name: str
    time: np.ndarray
    values: np.ndarray
    frequency: float

    def at(self, instants: np.ndarray | float) -> np.ndarray:
        """Values at ``instants`` s (linear interpolation, held beyond the ends)."""
        return np.interp(instants, self.time, self.values)

    @property
    def end(self) -> float:
        """Last valid sample time, s."""
        return float(self.time[-1])


@dataclass
class FlightChannels:
    """The channels of one flight the observer reads, with the data-quality findings."""

    series: dict[str, Series]
    missing_optional: list[str] = field(default_factory=list)
    invalid_samples: dict[str, int] = field(default_factory=dict)
    spikes: dict[str, int] = field(default_factory=dict)

    def __getitem__(self, name: str) -> Series:
        return self.series[name]

    def __contains__(self, name: str) -> bool:
        return name in self.series

    def with_offsets(self, offsets: dict[str, float]) -> FlightChannels:
        """A copy with the constant ``offsets`` (SI, per channel name) subtracted: the channels corrected for
        known biases (recorded = true + bias); channels not recorded are left out."""
        series = {
            n: dataclasses.replace(s, values=s.values - offsets[n]) if n in offsets else s
            for n, s in self.series.items()
        }
        return dataclasses.replace(self, series=series)

    def quality(self) -> dict[str, Any]:
        """JSON-safe summary: missing optional channels, invalid samples and spikes bridged, rates."""
        return {
            "missing_optional_channels": sorted(self.missing_optional),
            "invalid_samples": dict(sorted(self.invalid_samples.items())),
            "spikes": dict(sorted(self.spikes.items())),
            "rates_hz": {name: s.frequency for name, s in sorted(self.series.items())},
        }


def spikes(values: np.ndarray, limit: float) -> np.ndarray:
    """Single-sample spikes: a sample more than ``limit`` from the mean of its neighbours while the
    neighbours agree within ``limit / 2`` (out and straight back), (n,) bool."""
    out = np.zeros(values.size, dtype=bool)
    if values.size >= 3:
        before, sample, after = values[:-2], values[1:-1], values[2:]
        out[1:-1] = (np.abs(sample - 0.5 * (before + after)) > limit) & (np.abs(after - before) < 0.5 * limit)
    return out


def _series(flight: FlightData, name: str, unwrap: bool = False) -> tuple[Series, int, int]:
    """Valid SI samples of ``name``, the number of invalid (masked, non-finite) samples and of spikes dropped."""
    parameter = flight[name]
    values = parameter.si()
    valid = np.isfinite(values)
    if valid.sum() < 2:
        raise ObserverError(f"channel {name!r} has fewer than 2 valid samples")
    time, values = parameter.time[valid], values[valid]
    if unwrap:
        values = np.unwrap(values)
    spiky = spikes(values, SPIKE_LIMITS[name]) if name in SPIKE_LIMITS else np.zeros(values.size, dtype=bool)
    series = Series(name, time[~spiky], values[~spiky], float(parameter.frequency))
    return series, int((~valid).sum()), int(spiky.sum())


def channel_rates(aircraft: AircraftDefinition) -> tuple[dict[str, float], dict[str, float]]:
    """The channels the observer reads, required and optional, each with its lowest accepted rate, Hz."""
    required = dict(REQUIRED_RATES)
    required.update({name: WEIGHT_ON_WHEELS_RATE for name in aircraft.weight_on_wheels.values()})
    optional = dict(OPTIONAL_RATES)
    optional.update({name: WHEEL_SPEED_RATE for names_ in aircraft.wheel_speeds.values() for name in names_})
    return required, optional


def read_channels(flight: FlightData, aircraft: AircraftDefinition) -> FlightChannels:
    """Check and convert the observer's channels of ``flight`` (see the module docstring)."""
    required, optional = channel_rates(aircraft)
    missing = [name for name in required if name not in flight]
    if missing:
        raise ObserverError(f"required channel(s) not recorded: {', '.join(repr(n) for n in missing)}")
    channels = FlightChannels({})
    for name, rate in [*required.items(), *optional.items()]:
        if name not in flight:
            channels.missing_optional.append(name)
            continue
        frequency = flight[name].frequency
        if frequency < rate * (1.0 - 1e-9):
            if name in required:
                raise ObserverError(f"channel {name!r} recorded at {frequency:g} Hz, the observer needs >= {rate:g} Hz")
            channels.missing_optional.append(name)
            continue
        try:
            series, invalid, spiky = _series(flight, name, unwrap=name == names.HEADING)
        except ObserverError:
            if name in required:
                raise
            channels.missing_optional.append(name)
            continue
        channels.series[name] = series
        if invalid:
            channels.invalid_samples[name] = invalid
        if spiky:
            channels.spikes[name] = spiky
    return channels
