"""Data-quality report of a flight file, JSON-safe, for the pipeline to store next to the flight.

:func:`quality_report` lists what would make the observer's result doubtful or impossible:
required parameters missing, rates too low (which parameter, which rate), runs of invalid
(masked or unmapped) samples, values outside a plausible range, what the readers left out or
repaired (text parameters, attributes, repeated rows), and the tail number the file records (a
note when it records none: nothing then confirms the aircraft it was uploaded for). The required
rates are the caller's (the loads observer publishes them, ``models.observer.channels.channel_rates``);
the plausible ranges are representative limits of a transport aircraft's recorder.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from models.flight_data import parameters as names
from models.flight_data.attributes import recorded_tail_numbers
from models.flight_data.container import FlightData
from models.flight_data.parameters import G0

QUALITY_VERSION = "quality-2"
NO_TAIL_NUMBER = (
    "no tail number recorded (root attribute 'tailmark'): nothing in the file confirms the aircraft it was uploaded for"
)
_DEG = np.pi / 180.0
_KT = 1852.0 / 3600.0
_FT = 0.3048

#: plausible SI range of each parameter (representative transport-aircraft recorder ranges)
PLAUSIBLE_RANGES: dict[str, tuple[float, float]] = {
    names.ACCELERATION_NORMAL: (-3.0 * G0, 6.0 * G0),
    names.ACCELERATION_LONGITUDINAL: (-2.0 * G0, 2.0 * G0),
    names.ACCELERATION_LATERAL: (-2.0 * G0, 2.0 * G0),
    names.PITCH: (-30.0 * _DEG, 45.0 * _DEG),
    names.ROLL: (-90.0 * _DEG, 90.0 * _DEG),
    names.HEADING: (0.0, 2.0 * np.pi),
    names.PITCH_RATE: (-128.0 * _DEG, 128.0 * _DEG),
    names.ROLL_RATE: (-128.0 * _DEG, 128.0 * _DEG),
    names.YAW_RATE: (-128.0 * _DEG, 128.0 * _DEG),
    names.GROUNDSPEED: (0.0, 250.0 * _KT),
    names.VERTICAL_SPEED: (-10_000.0 * _FT / 60.0, 10_000.0 * _FT / 60.0),
    names.ALTITUDE_RADIO: (-20.0 * _FT, 10_000.0 * _FT),
    names.GROSS_WEIGHT: (5_000.0, 600_000.0),
    names.CENTER_OF_GRAVITY: (0.0, 1.0),
    names.GEAR_L_ON_GROUND: (0.0, 1.0),
    names.GEAR_R_ON_GROUND: (0.0, 1.0),
    names.GEAR_N_ON_GROUND: (0.0, 1.0),
}
WHEEL_SPEED_RANGE = (0.0, 5_000.0 * 2.0 * np.pi / 60.0)
#: invalid-sample runs shorter than this are not reported, s
MIN_REPORTED_GAP_S = 0.5


def longest_invalid_run(values: np.ndarray) -> tuple[int, int]:
    """(length, first index) of the longest run of NaN in ``values``; (0, -1) without any."""
    invalid = np.isnan(values)
    if not invalid.any():
        return 0, -1
    edges = np.diff(np.concatenate(([0], invalid.view(np.int8), [0])))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    longest = int(np.argmax(ends - starts))
    return int(ends[longest] - starts[longest]), int(starts[longest])


def quality_report(
    flight: FlightData,
    required_rates: Mapping[str, float] | None = None,
    optional_rates: Mapping[str, float] | None = None,
    ranges: Mapping[str, tuple[float, float]] = PLAUSIBLE_RANGES,
) -> dict[str, Any]:
    """JSON-safe report: ``ok`` (nothing required missing or too slow), ``missing_required``,
    ``rates_too_low`` [{parameter, rate_hz, required_hz}], ``invalid_runs`` [{parameter, longest_s,
    start_s, invalid_samples}], ``implausible`` [{parameter, samples, min_si, max_si, range_si}],
    ``tail_number`` (recorded, or ``None``), ``notes`` (what the readers left out or repaired, and
    :data:`NO_TAIL_NUMBER`) and ``version``."""
    required_rates = dict(required_rates or {})
    wanted = {**dict(optional_rates or {}), **required_rates}
    missing = sorted(name for name in required_rates if name not in flight)
    too_low = [
        {"parameter": name, "rate_hz": flight[name].frequency, "required_hz": float(rate)}
        for name, rate in sorted(wanted.items())
        if name in flight and flight[name].frequency < rate
    ]
    runs, implausible = [], []
    for name, parameter in flight.parameters.items():
        values = parameter.si()
        length, start = longest_invalid_run(values)
        if length and length / parameter.frequency >= MIN_REPORTED_GAP_S:
            runs.append(
                {
                    "parameter": name,
                    "longest_s": length / parameter.frequency,
                    "start_s": parameter.offset + start / parameter.frequency,
                    "invalid_samples": int(np.isnan(values).sum()),
                }
            )
        low, high = ranges.get(name, WHEEL_SPEED_RANGE if name.startswith("Wheel Speed (") else (-np.inf, np.inf))
        valid = values[~np.isnan(values)]
        outside = int(np.count_nonzero((valid < low) | (valid > high)))
        if outside:
            implausible.append(
                {
                    "parameter": name,
                    "samples": outside,
                    "min_si": float(valid.min()),
                    "max_si": float(valid.max()),
                    "range_si": [float(low), float(high)],
                }
            )
    tail_number = next(iter(recorded_tail_numbers(flight.attributes)), None)
    return {
        "version": QUALITY_VERSION,
        "ok": not missing and not any(r["parameter"] in required_rates for r in too_low),
        "missing_required": missing,
        "rates_too_low": too_low,
        "invalid_runs": runs,
        "implausible": implausible,
        "tail_number": tail_number,
        "notes": [*flight.notes, *([] if tail_number else [NO_TAIL_NUMBER])],
    }
