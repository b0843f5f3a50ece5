"""Ingest benchmark: memory and time of the upload check and of the worker's read, per file format.

Run: ``.venv/bin/python bench/ingest.py [megabytes]`` from the repository root (default 25 MB of
CSV). Prints a table and writes ``bench/results/ingest.json``. Each case runs in a fresh
interpreter that first reads a tiny file of the same format (lazy library initialisation, e.g.
Arrow's, is paid once per worker, not per file), then reports the peak RSS above the RSS before
the call (``VmHWM`` after resetting it, so allocations outside Python count too) and the wall time. Target (issue 10): the request path
(``read_flight_header``: stream, check every cell, keep nothing) in memory that does not grow with
the file, and one parse per file in the worker (``read_flight_file``). The baseline, measured in
the same run, is a whole-file parse of the same CSV into a table (``pandas.read_csv``), as a
reader that holds the text's table in memory does.

Second table: the worker's read of a full recorder file (the observer's channels plus
``OTHER_PARAMETERS`` others at 4 Hz, as an FDA file from a QAR holds, HDF5) decoding every parameter
(before) against only the observer's channels (``parameters=``, what the worker does), same run.
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from models.flight_data import FlightData, Parameter, write_csv, write_hdf5, write_parquet  # noqa: E402
from models.flight_data import parameters as names  # noqa: E402

RESULTS = ROOT / "bench" / "results" / "ingest.json"
BYTES_PER_SECOND_OF_CSV = 16 * 111  # 16 Hz rows of the flight below, about 111 bytes each

CASE = """
import sys, time
sys.path.insert(0, {root!r})
import numpy, pandas, pyarrow.parquet, h5py
from models.flight_data import read_flight_file, read_flight_header
def status_kb(key):
    with open('/proc/self/status') as fh:
        return next(int(l.split()[1]) for l in fh if l.startswith(key))
{warm}  # initialise the libraries on a tiny file of the same format, as a running worker has
with open('/proc/self/clear_refs', 'w') as fh:
    fh.write('5')  # reset the high-water mark to the current RSS
before = status_kb('VmRSS:')
start = time.perf_counter()
result = {call}
print(max(status_kb('VmHWM:') - before, 0), time.perf_counter() - start)
"""

CALLS = {
    "upload check (read_flight_header)": "read_flight_header({path!r})",
    "worker read (read_flight_file)": "read_flight_file({path!r})",
    "baseline: whole-file table (pandas.read_csv)": "pandas.read_csv({path!r}, skiprows=1)",
}


def flight(seconds: int) -> FlightData:
    """A long record: 16 Hz accelerations and attitudes, 4 Hz speeds, 1 Hz weight."""
    rng = np.random.default_rng(0)
    n16, n4 = seconds * 16, seconds * 4
    out = FlightData(attributes={"tailmark": "D-AGLA"})
    for name, units in ((names.ACCELERATION_NORMAL, "g"), (names.ACCELERATION_LONGITUDINAL, "g")):
        out.add(Parameter(name, 1.0 + 0.01 * rng.standard_normal(n16), 16.0, 0.0, units))
    for name in (names.PITCH, names.ROLL, names.HEADING):
        out.add(Parameter(name, rng.uniform(0, 5, n16), 16.0, 0.0, "deg"))
    out.add(Parameter(names.GROUNDSPEED, rng.uniform(100, 140, n4), 4.0, 0.0, "kt"))
    out.add(Parameter(names.GROSS_WEIGHT, np.full(seconds, 62_000.0), 1.0, 0.0, "kg"))
    return out


OTHER_PARAMETERS = 300  # recorded parameters the observer does not use (engines, systems, discretes...)


def full_recorder_flight(seconds: int) -> FlightData:
    """:func:`flight` (observer channels) plus ``OTHER_PARAMETERS`` parameters at 4 Hz."""
    rng = np.random.default_rng(1)
    out = flight(seconds)
    for k in range(OTHER_PARAMETERS):
        out.add(Parameter(f"Recorded Parameter {k:03d}", rng.standard_normal(seconds * 4), 4.0, 0.0, ""))
    return out


def worker_channel_rows(scratch: Path, seconds: int) -> list[dict[str, object]]:
    """Peak RSS and time of the worker's read of a full recorder file: every parameter, then the observer's."""
    from app.processing.observation import observer_channels

    channels = observer_channels()
    record = full_recorder_flight(seconds)
    small = full_recorder_flight(60)
    path, tiny = scratch / "full.h5", scratch / "full-tiny.h5"
    write_hdf5(record, path)
    write_hdf5(small, tiny)
    cases = {
        "every parameter (before)": "read_flight_file({path!r})",
        "observer's channels (parameters=)": f"read_flight_file({{path!r}}, parameters={channels!r})",
    }
    rows = []
    for label, call in cases.items():
        peak, elapsed = run_case(call, path, tiny)
        rows.append(
            {
                "case": label,
                "file_mb": path.stat().st_size / 1e6,
                "parameters": len(record.parameters),
                "samples": sum(p.data.size for p in record.parameters.values()),
                "peak_rss_mb": peak,
                "seconds": elapsed,
            }
        )
    before = rows[0]
    print(f"\nworker read of a {seconds} s full recorder file ({before['parameters']} parameters, HDF5)")
    print(f"{'case':36} {'file MB':>8} {'peak RSS MB':>12} {'s':>7} {'RSS vs before':>14} {'time vs before':>15}")
    for r in rows:
        r["rss_ratio"] = float(r["peak_rss_mb"]) / float(before["peak_rss_mb"])
        r["time_ratio"] = float(r["seconds"]) / float(before["seconds"])
        print(
            f"{r['case']:36} {r['file_mb']:8.1f} {r['peak_rss_mb']:12.1f} {r['seconds']:7.2f} "
            f"{r['rss_ratio']:13.2f}x {r['time_ratio']:14.2f}x"
        )
    return rows


def run_case(call: str, path: Path, tiny: Path) -> tuple[float, float]:
    """(peak MB above the RSS before the call, seconds) of ``call`` in a fresh interpreter."""
    code = CASE.format(root=str(ROOT), call=call.format(path=str(path)), warm=call.format(path=str(tiny)))
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout.split()
    return int(out[0]) / 1024.0, float(out[1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "megabytes",
        nargs="?",
        type=float,
        default=25.0,
        help="size of the large CSV case, MB (a 0.2x case runs too; default %(default)s)",
    )
    megabytes = parser.parse_args().megabytes
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        small = flight(60)
        tiny = {f: Path(scratch) / f"tiny.{f}" for f in ("csv", "hdf5", "parquet")}
        write_csv(small, tiny["csv"])
        write_hdf5(small, tiny["hdf5"])
        write_parquet(small, tiny["parquet"])
        for scale in (0.2, 1.0):
            seconds = int(megabytes * scale * 1e6 / BYTES_PER_SECOND_OF_CSV)
            record = flight(seconds)
            files = {"csv": Path(scratch) / f"{scale}.csv", "hdf5": Path(scratch) / f"{scale}.h5"}
            write_csv(record, files["csv"])
            write_hdf5(record, files["hdf5"])
            files["parquet"] = Path(scratch) / f"{scale}.parquet"
            write_parquet(record, files["parquet"])
            for file_format, path in files.items():
                for label, call in CALLS.items():
                    if label.startswith("baseline") and file_format != "csv":
                        continue
                    peak, elapsed = run_case(call, path, tiny[file_format])
                    rows.append(
                        {
                            "format": file_format,
                            "file_mb": path.stat().st_size / 1e6,
                            "samples": sum(p.data.size for p in record.parameters.values()),
                            "case": label,
                            "peak_rss_mb": peak,
                            "seconds": elapsed,
                        }
                    )
        worker_rows = worker_channel_rows(Path(scratch), seconds=7200)
    baseline = {r["file_mb"]: r["peak_rss_mb"] for r in rows if r["case"].startswith("baseline")}
    print(f"{'format':8} {'file MB':>8} {'case':46} {'peak RSS MB':>12} {'vs baseline':>12} {'s':>7}")
    for r in rows:
        base = next((v for k, v in baseline.items() if r["format"] == "csv" and abs(k - r["file_mb"]) < 1e-9), None)
        ratio = f"{r['peak_rss_mb'] / base:.2f}x" if base else "-"
        r["ratio_to_baseline"] = r["peak_rss_mb"] / base if base else None
        print(
            f"{r['format']:8} {r['file_mb']:8.1f} {r['case']:46} {r['peak_rss_mb']:12.1f} {ratio:>12} {r['seconds']:7.2f}"
        )
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(
        json.dumps({"python": platform.python_version(), "rows": rows, "worker_channels": worker_rows}, indent=2) + "\n"
    )
    print(f"wrote {RESULTS.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
