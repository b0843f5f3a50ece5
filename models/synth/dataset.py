"""Synthetic in-service data set: per flight a QAR file (what the aircraft records) and a truth file.

``generate_dataset`` draws scenarios from a seed, simulates each touchdown with the base model
(``models.gear.simulate_touchdown``), records it with the virtual sensor suite and writes::

    <out>/manifest.json                 per flight: scenario, file names, sha256
    <out>/<flight_id>.qar.h5|.qar.csv   QAR file (models.flight_data writers)
    <out>/<flight_id>.truth.h5          truth (models.synth.truth)

Same arguments and seed give byte-identical files.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable, Sequence
from datetime import UTC, datetime, timedelta
from importlib import metadata
from pathlib import Path
from typing import Any, Literal, get_args

import numpy as np

from models.flight_data import FlightData, on_csv_grid, write_csv, write_hdf5
from models.gear import LandingScenario, Runway, TouchdownSimulation, load_gear_definition, simulate_touchdown
from models.synth.scenarios import LANDING_KINDS, draw_scenarios, load_scenario_ranges
from models.synth.sensors import GroundElevation, SensorSuite, load_sensor_suite, record, true_signals
from models.synth.trajectory import prepend_approach
from models.synth.truth import write_truth

Noise = Literal["none", "white"]
QarFormat = Literal["hdf5", "csv", "both"]

SOURCE = "gearlife-synth"
MANIFEST_NAME = "manifest.json"
DEFAULT_TAILS = ("D-AGLA", "D-AGLB", "D-AGLC")
#: start of the first synthetic record; flight i starts i * FLIGHT_SPACING later
FIRST_START = datetime(2026, 1, 1, 6, 0, tzinfo=UTC)
FLIGHT_SPACING = timedelta(minutes=97)


def gearlife_version() -> str:
    """Installed gearlife version, or ``"unknown"`` when running from a source tree."""
    try:
        return metadata.version("gearlife")
    except metadata.PackageNotFoundError:
        return "unknown"


def record_length(sim_duration: float, approach_duration: float, suite: SensorSuite, primary_rate: float) -> float:
    """Record length, s: approach plus simulation rounded up to whole periods of the slowest channel."""
    slowest = min(c.frequency(primary_rate) for c in suite.channels)
    return float(np.ceil((approach_duration + sim_duration) * slowest - 1e-9) / slowest)


def record_flight(
    sim: TouchdownSimulation,
    scenario: LandingScenario,
    suite: SensorSuite,
    cg_from_datum: np.ndarray,
    *,
    rate: float,
    noise: Noise = "none",
    bias: bool = False,
    quantise: bool = False,
    approach_duration: float = 2.0,
    runway_heading: float = 0.0,
    ground_elevation: GroundElevation | None = None,
) -> tuple[FlightData, float]:
    """QAR record of one touchdown and its time offset (record time = simulation time + offset), s.

    A steady approach of at least ``approach_duration`` s is prepended
    (:func:`models.synth.trajectory.prepend_approach`) so that the record, a whole number of the
    slowest channel's periods, ends with the simulation. White noise is seeded by ``scenario.seed``.
    """
    if noise not in get_args(Noise):
        raise ValueError(f"noise must be one of {get_args(Noise)}, got {noise!r}")
    span = float(sim.time[-1] - sim.time[0])
    length = record_length(span, approach_duration, suite, rate)
    extended = prepend_approach(sim, length - span)
    signals = true_signals(
        extended, scenario, suite, cg_from_datum, runway_heading=runway_heading, ground_elevation=ground_elevation
    )
    rng = np.random.default_rng(scenario.seed) if noise == "white" else None
    flight = record(signals, suite, primary_rate=rate, record_length=length, rng=rng, bias=bias, quantise=quantise)
    return flight, float(extended.info["time_offset"])


def sha256(path: Path) -> str:
    """Hex SHA-256 of a file."""
    return hashlib.sha256(path.read_bytes()).hexdigest()


def check_csv_grid(suite: SensorSuite, rate: float) -> None:
    """Raise ``ValueError`` before any simulation if ``suite`` at ``rate`` Hz cannot be written as CSV
    (one time column: every channel must fall on the fastest channel's sample grid)."""
    fastest = max(c.frequency(rate) for c in suite.channels)
    start = min(c.offset for c in suite.channels)
    off_grid = [c.name for c in suite.channels if not on_csv_grid(c.frequency(rate), c.offset, fastest, start)]
    if off_grid:
        raise ValueError(
            f"sensor suite {suite.label} at {rate} Hz cannot be written as CSV: {', '.join(off_grid)} not on the "
            f"{fastest} Hz grid; use format 'hdf5'"
        )


def generate_dataset(
    out: str | Path,
    flights: int,
    seed: int,
    *,
    rate: float = 50.0,
    noise: Noise = "none",
    bias: bool = False,
    quantise: bool = False,
    format: QarFormat = "hdf5",
    kinds: Sequence[str] = LANDING_KINDS,
    runways: Sequence[str] = ("even",),
    tails: Sequence[str] = DEFAULT_TAILS,
    approach_duration: float = 2.0,
    runway_heading_deg: float = 284.0,
    suite_path: str | Path | None = None,
    time_step: float | None = None,
    on_flight: Callable[[dict[str, Any]], None] | None = None,
) -> dict[str, Any]:
    """Write ``flights`` synthetic flights and ``manifest.json`` into ``out``; returns the manifest.

    ``rate`` Hz is the primary recorder rate, ``noise`` "white" adds the suite's white noise,
    ``bias``/``quantise`` apply the suite's constant offsets and quantisation, ``format`` picks the
    QAR writers, ``runway_heading_deg`` is the magnetic heading of the runway centreline (default
    284 deg, San Francisco 28R). ``time_step`` s is passed to the simulation; ``on_flight`` is
    called with each flight's manifest entry (progress reporting).
    """
    if format not in get_args(QarFormat):
        raise ValueError(f"format must be one of {get_args(QarFormat)}, got {format!r}")
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"rate must be a positive number of Hz, got {rate}")
    definition = load_gear_definition()
    suite = load_sensor_suite(suite_path, definition)
    if format in ("csv", "both"):
        check_csv_grid(suite, rate)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ranges = load_scenario_ranges()
    scenarios = draw_scenarios(flights, seed, kinds=kinds, runways=runways, ranges=ranges)
    versions = {"gearlife_version": gearlife_version(), "sensor_suite": suite.label}
    entries = []
    for index, scenario in enumerate(scenarios):
        sim = simulate_touchdown(scenario, definition, time_step=time_step)
        flight, time_offset = record_flight(
            sim,
            scenario,
            suite,
            definition.cg_from_datum(scenario.cg_mac),
            rate=rate,
            noise=noise,
            bias=bias,
            quantise=quantise,
            approach_duration=approach_duration,
            runway_heading=float(np.deg2rad(runway_heading_deg)),
            ground_elevation=Runway.from_spec(scenario.runway).elevation,
        )
        tail = tails[index % len(tails)]
        flight_id = f"{tail}-{index:05d}"
        flight.attributes.update(
            tailmark=tail,
            flight_id=flight_id,
            flight_number=f"GL{1000 + index}",
            start_datetime=(FIRST_START + index * FLIGHT_SPACING).isoformat(),
            source=SOURCE,
            model_version=sim.model_version,
            **versions,
        )
        files = _write_flight(out, flight_id, flight, format)
        truth_name = f"{flight_id}.truth.h5"
        write_truth(out / truth_name, scenario, sim, time_offset=time_offset, attributes={"source": SOURCE, **versions})
        files["truth"] = truth_name
        entry = {
            "index": index,
            "flight_id": flight_id,
            "tailmark": tail,
            "scenario": scenario.to_dict(),
            "time_offset": time_offset,
            "files": {role: {"name": name, "sha256": sha256(out / name)} for role, name in files.items()},
        }
        entries.append(entry)
        if on_flight is not None:
            on_flight(entry)
    manifest = {
        "source": SOURCE,
        **versions,
        "scenario_ranges": f"{ranges.name} v{ranges.version}",
        "seed": seed,
        "flights": entries,
        "options": {
            "rate": rate,
            "noise": noise,
            "bias": bias,
            "quantise": quantise,
            "format": format,
            "kinds": list(kinds),
            "runways": list(runways),
            "approach_duration": approach_duration,
            "runway_heading_deg": runway_heading_deg,
            "time_step": time_step,
        },
    }
    (out / MANIFEST_NAME).write_text(json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    return manifest


def _write_flight(out: Path, flight_id: str, flight: FlightData, format: QarFormat) -> dict[str, str]:
    files = {}
    if format in ("hdf5", "both"):
        files["qar_hdf5"] = f"{flight_id}.qar.h5"
        write_hdf5(flight, out / files["qar_hdf5"])
    if format in ("csv", "both"):
        files["qar_csv"] = f"{flight_id}.qar.csv"
        write_csv(flight, out / files["qar_csv"])
    return files
