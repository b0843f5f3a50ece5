"""CSV as FDM tools export it, operator mappings, Parquet, streaming memory and the quality report."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from models.flight_data import (
    FlightData,
    FlightDataError,
    Parameter,
    ReadLimits,
    load_mapping,
    read_flight_file,
    read_flight_header,
    write_csv,
    write_hdf5,
    write_parquet,
)
from models.flight_data import parameters as names
from models.flight_data.parameters import G0
from models.flight_data.quality import NO_TAIL_NUMBER, quality_report


def export_csv(path, rows=64, jitter=0.002, seed=0):
    """An FDM export: 8 Hz normal acceleration, 2 Hz pitch (blank between samples), jittered time stamps."""
    rng = np.random.default_rng(seed)
    lines = ["Time [s],Acceleration Normal [g],Pitch [deg],Flight Number []"]
    for i in range(rows):
        t = 100.0 + i / 8.0 + rng.uniform(-jitter, jitter)
        pitch = f"{2.0 + i / 100:.3f}" if i % 4 == 1 else ""
        lines.append(f"{t:.4f},{1.0 + 0.01 * (i % 5):.3f},{pitch},{'GL12' if i == 0 else ''}")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_fdm_export_with_jitter_blank_cells_and_a_text_column(tmp_path):
    flight = read_flight_file(export_csv(tmp_path / "export.csv"))
    accel, pitch = flight[names.ACCELERATION_NORMAL], flight[names.PITCH]
    assert accel.frequency == 8.0 and pitch.frequency == 2.0  # mean spacing snapped to recorder rates
    assert accel.offset == pytest.approx(100.0, abs=0.003) and pitch.offset == pytest.approx(100.125, abs=0.003)
    assert accel.data.size == 64 and pitch.data.size == 16
    assert pitch.data[0] == pytest.approx(2.01)
    assert "Flight Number" not in flight and any("Flight Number" in n for n in flight.notes)
    assert read_flight_header(tmp_path / "export.csv") == flight.header()


def test_jitter_beyond_the_tolerance_is_uneven(tmp_path):
    path = tmp_path / "e.csv"
    path.write_text("Time [s],Pitch [deg]\n0,1\n0.25,1\n0.31,1\n0.75,1\n")
    with pytest.raises(FlightDataError, match="'Pitch': samples are not evenly spaced"):
        read_flight_header(path)


@pytest.mark.parametrize(
    ("body", "message"),
    [
        (
            "Time [s],Pitch [deg]\n0,1\n0.5,2\n0.25,3\n",
            "line 4: Time \\[s\\] must be strictly increasing \\(got .0.25. after 0.5\\)$",
        ),
        ("Time [s],Pitch [deg]\n0,1\n0.5,2\n0.5,3\n", "line 4: Time \\[s\\] must be strictly increasing"),
        ("Time [s],Pitch [deg]\n0,1\n0.5,level\n1.0,3\n", "line 3, column 'Pitch': not a finite number"),
        ("Time [s],Pitch [furlong]\n0,1\n0.5,2\n1.0,3\n", "'Pitch': unknown unit"),
    ],
)
def test_export_errors_name_the_line(tmp_path, body, message):
    path = tmp_path / "e.csv"
    path.write_text(body)
    with pytest.raises(FlightDataError, match=message):
        read_flight_header(path)


def test_repeated_rows_are_dropped_and_nan_cells_masked(tmp_path):
    path = tmp_path / "e.csv"
    path.write_text("Time [s],Pitch [deg]\n0,1\n0.5,2\n0.5,2\n1.0,NaN\n1.5,4\n")
    flight = read_flight_file(path)
    assert flight[names.PITCH].data.size == 4 and flight[names.PITCH].mask.tolist() == [False, False, True, False]
    assert any("1 repeated row" in n for n in flight.notes)


def test_dashlink_mnemonics_map_with_inverted_squat_switch(tmp_path):
    path = tmp_path / "dashlink.csv"
    rows = ["TIME,VRTG,PTCH,MSQT_1,IVV"]
    for i in range(16):
        rows.append(f"{i / 4:.2f},{1.0 + (i > 8) * 0.2:.2f},{3.0:.1f},{0 if i > 8 else 1},{-600 if i <= 8 else 0}")
    path.write_text("\n".join(rows) + "\n")
    flight = read_flight_file(path, mapping=load_mapping("dashlink"))
    assert set(flight.parameters) == {
        names.ACCELERATION_NORMAL,
        names.PITCH,
        names.GEAR_L_ON_GROUND,
        names.VERTICAL_SPEED,
    }
    np.testing.assert_array_equal(flight[names.GEAR_L_ON_GROUND].si(), (np.arange(16) > 8).astype(float))
    assert flight[names.ACCELERATION_NORMAL].si()[-1] == pytest.approx(1.2 * G0)
    assert flight[names.VERTICAL_SPEED].si()[0] == pytest.approx(-600 * 0.3048 / 60)  # ft/min -> m/s
    unmapped = read_flight_file(path)  # without the operator's mapping: kept as recorded, not the observer's
    assert "VRTG" in unmapped and names.ACCELERATION_NORMAL not in unmapped


def sample_flight() -> FlightData:
    flight = FlightData(attributes={"tailmark": "D-AGLA", "start_datetime": "2026-01-01T06:00:00+00:00"})
    flight.add(Parameter(names.ACCELERATION_NORMAL, 1.0 + 0.01 * np.arange(80) % 3, 16.0, 0.0, "g"))
    mask = np.zeros(20, dtype=bool)
    mask[3] = True
    flight.add(Parameter(names.PITCH, np.linspace(1.0, 3.0, 20), 4.0, 0.25, "deg", mask=mask))
    flight.add(
        Parameter(
            names.GEAR_L_ON_GROUND, np.r_[np.zeros(40), np.ones(40)], 16.0, values_mapping=names.ON_GROUND_MAPPING
        )
    )
    return flight


def test_parquet_round_trip(tmp_path):
    flight = sample_flight()
    write_parquet(flight, tmp_path / "f.parquet", row_group_rows=16)  # several row groups
    back = read_flight_file(tmp_path / "f.parquet")
    for name, p in flight.parameters.items():
        q = back[name]
        assert (q.frequency, q.offset, q.data.size) == (p.frequency, p.offset, p.data.size)
        np.testing.assert_array_equal(np.nan_to_num(q.si(), nan=-1), np.nan_to_num(p.si(), nan=-1))
    assert back.attributes["tailmark"] == "D-AGLA"
    assert read_flight_header(tmp_path / "f.parquet") == back.header()
    with pytest.raises(FlightDataError, match="exceed the limit of 50"):
        read_flight_header(tmp_path / "f.parquet", limits=ReadLimits(max_samples=50))


def test_csv_header_check_memory_does_not_grow_with_the_file(tmp_path):
    """The upload check streams: its peak memory is the same for a 1 MB and a 10 MB CSV."""
    peaks = []
    for seconds in (150, 1500):
        flight = FlightData()
        n = seconds * 16
        flight.add(Parameter(names.ACCELERATION_NORMAL, 1.0 + 0.001 * np.sin(np.arange(n)), 16.0, 0.0, "g"))
        flight.add(Parameter(names.PITCH, np.cos(np.arange(n)), 16.0, 0.0, "deg"))
        flight.add(Parameter(names.ROLL, np.sin(np.arange(n // 4)), 4.0, 0.0, "deg"))
        path = tmp_path / f"{seconds}.csv"
        write_csv(flight, path)
        tracemalloc.start()
        header = read_flight_header(path)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
        assert header.parameters[names.PITCH].samples == n
    assert path.stat().st_size > 1_000_000
    assert peaks[1] < 1.5 * peaks[0] + 200_000 and peaks[1] < 8_000_000, peaks


def test_quality_report_names_what_is_wrong(tmp_path):
    flight = FlightData(notes=["parameter 'Flight Number': text samples skipped"])
    mask = np.zeros(64, dtype=bool)
    mask[10:30] = True  # 2.5 s of invalid samples at 8 Hz
    flight.add(Parameter(names.ACCELERATION_NORMAL, np.ones(64), 8.0, 0.0, "g", mask=mask))
    flight.add(Parameter(names.PITCH, np.r_[np.full(7, 2.0), 95.0], 1.0, 0.0, "deg"))
    report = quality_report(flight, required_rates={names.ACCELERATION_NORMAL: 8.0, names.PITCH: 4.0, names.ROLL: 4.0})
    assert report["ok"] is False
    assert report["missing_required"] == [names.ROLL]
    assert report["rates_too_low"] == [{"parameter": names.PITCH, "rate_hz": 1.0, "required_hz": 4.0}]
    assert report["invalid_runs"] == [
        {"parameter": names.ACCELERATION_NORMAL, "longest_s": 2.5, "start_s": 1.25, "invalid_samples": 20}
    ]
    assert report["implausible"][0]["parameter"] == names.PITCH and report["implausible"][0]["samples"] == 1
    assert report["tail_number"] is None and report["notes"] == [*flight.notes, NO_TAIL_NUMBER]
    import json

    assert json.loads(json.dumps(report, allow_nan=False)) == report
    clean = quality_report(sample_flight(), required_rates={names.ACCELERATION_NORMAL: 8.0})
    assert clean["ok"] and not clean["implausible"] and not clean["rates_too_low"]
    assert clean["tail_number"] == "D-AGLA" and NO_TAIL_NUMBER not in clean["notes"]


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("Time [s]," + ",".join(f"P{i} [g]" for i in range(5000)) + "\n0" + ",1" * 5000 + "\n", "5001 columns, more"),
        ("Time [s],Pitch [deg]\n0,1\n0.5," + "9" * (1 << 21) + "\n", "line 3: longer than 1048576 characters"),
        ("# gearlife-qar-csv 1\n" + "".join(f"# k{i}: v\n" for i in range(1001)), "more than 1000 metadata lines"),
    ],
)
def test_hostile_csv_structure_is_refused_in_bounded_memory(tmp_path, content, message):
    path = tmp_path / "hostile.csv"
    path.write_text(content)
    tracemalloc.start()
    with pytest.raises(FlightDataError, match=message):
        read_flight_header(path)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 12_000_000, peak


@pytest.mark.parametrize("writer", [write_csv, write_parquet, write_hdf5])
def test_only_the_wanted_parameters_are_kept(tmp_path, writer):
    path = tmp_path / "f.qar"
    writer(sample_flight(), path)
    flight = read_flight_file(path, parameters=[names.PITCH, "Yaw Rate"])
    assert list(flight.parameters) == [names.PITCH]
    assert flight[names.PITCH].data.size == 20 and flight.attributes["tailmark"] == "D-AGLA"
    assert flight.header().parameters == read_flight_header(path).parameters  # every parameter's header, in order
