"""Flight files written the way FlightDataAccessor (FDA, ``hdfaccess``) and FlightDataUtilities (FDU) write them.

FDA does not run on Python 3.11 / numpy 2, so these fixtures follow its writer code line by line
(snapshots of github:geolffrey/FlightDataAccessor, github:mm0070/FlightDataUtilities,
github:geolffrey/FlightDataAnalyzer); each convention cites the file and line it copies.
:func:`fda_get_param` reads a parameter the way ``hdf_file.get_param`` does, to check the files
gearlife writes.
"""

from __future__ import annotations

import gzip
import json
import pickle
import shutil
from datetime import UTC, datetime
from pathlib import Path

import h5py
import numpy as np

#: hdfaccess/file.py:44 — DATASET_KWARGS of every dataset FDA writes
DATASET_KWARGS = {"compression": "gzip", "compression_opts": 6}
START = datetime(2026, 5, 4, 7, 30, 12, tzinfo=UTC)
#: FDA's root 'duration' of the fixture (the parameters' offsets reach 32.79 s)
DURATION = 32


def set_param(
    hdf: h5py.File,
    name: str,
    array: np.ndarray,
    frequency: float,
    offset: float = 0.0,
    units: str | None = None,
    data_type: str = "Signed",
    values_mapping: dict[int, str] | None = None,
    mask: np.ndarray | None = None,
    lfl: bool = True,
) -> None:
    """``hdf_file.set_param`` (hdfaccess/file.py:770-880) for a parameter without submasks."""
    group = hdf["series"].create_group(name)  # get_or_create, file.py:757-768
    group.attrs["name"] = str(name)  # file.py:767
    group.create_dataset("data", data=array, **DATASET_KWARGS)  # file.py:819-820
    mask = np.zeros(array.shape, dtype=bool) if mask is None else mask  # file.py:811-812, 825
    group.create_dataset("mask", data=mask, **DATASET_KWARGS)  # file.py:826-827
    group.attrs["supf_offset"] = offset  # file.py:860
    group.attrs["frequency"] = frequency  # file.py:861
    group.attrs["arinc_429"] = False  # file.py:864-865
    group.attrs["invalid"] = 0  # file.py:868-869
    group.attrs["invalidity_reason"] = ""  # file.py:870-871
    if units is not None:  # file.py:872-873 (discrete parameters have no unit)
        group.attrs["units"] = units
    group.attrs["lfl"] = lfl  # file.py:874-875
    group.attrs["data_type"] = data_type  # file.py:876-877
    if values_mapping is not None:  # file.py:878-880: simplejson.dumps, so integer keys become strings
        group.attrs["values_mapping"] = json.dumps(values_mapping)
    group.attrs["source_name"] = name.upper()  # file.py:881-882
    group.attrs["description"] = ""  # file.py:883-884


def set_attr(hdf: h5py.File, name: str, value: object) -> None:
    """``hdf_file.set_attr`` (hdfaccess/file.py:551-568): objects are pickled to ASCII, protocol 0."""
    hdf.attrs[name] = pickle.dumps(value, protocol=0)


def write_fda_touchdown(
    path: Path,
    gear_right_mapping: dict[int, str] | None = None,
    accel_units: str = "g",
    extra: bool = True,
    tail_number: str = "G-FDAX",
) -> Path:
    """A 32 s touchdown of aircraft ``tail_number`` as an FDM pipeline writes it with FDA: mixed rates and
    offsets, FDU unit spellings, discrete gear with values_mapping (the right gear inverted, as DASHlink's
    squat switch), a text parameter, the converter's root attributes and FlightDataAnalyzer's pickled
    aircraft_info (naming the tail number)."""
    t8 = np.arange(DURATION * 8) / 8.0
    touchdown = t8 >= 20.0
    with h5py.File(path, "w") as hdf:
        hdf.attrs["hdfaccess_version"] = 1  # file.py:93-99 (HDFACCESS_VERSION, file.py:30)
        hdf.create_group("series")  # file.py:101-103
        hdf.attrs["duration"] = DURATION  # file.py:312-326
        hdf.attrs["start_timestamp"] = (START - datetime(1970, 1, 1, tzinfo=UTC)).total_seconds()  # file.py:434-453
        hdf.attrs["frequencies"] = np.array([0.25, 1.0, 4.0, 8.0])  # file.py:348-362
        hdf.attrs["reliable_frame_counter"] = 1  # file.py:374-388
        hdf.attrs["reliable_subframe_counter"] = 1  # file.py:400-414
        hdf.attrs["superframe_present"] = 0  # file.py:496-510
        if extra:
            # FlightDataAnalyzer's aircraft_info, stored with set_attr (pickled dict, file.py:551-568)
            set_attr(hdf, "aircraft_info", {"Tail Number": tail_number, "Model": "A320-214", "Frame": "A320_1"})
        accel = np.where(touchdown, 1.0, 0.99) + 0.3 * np.exp(-((t8 - 20.2) ** 2) / 0.01)
        set_param(hdf, "Acceleration Normal", accel, 8.0, 0.125, accel_units)
        set_param(hdf, "Acceleration Longitudinal", np.where(touchdown, -1.5, -0.2), 8.0, 0.25, "m/s/s")
        set_param(hdf, "Pitch", np.linspace(4.0, 1.0, DURATION * 4), 4.0, 0.5, "deg")
        set_param(hdf, "Roll", np.zeros(DURATION * 4), 4.0, 0.75, "deg")
        set_param(hdf, "Body Yaw Rate", np.zeros(DURATION * 4), 4.0, 0.3, "deg/s")
        set_param(hdf, "Vertical Speed", np.where(t8[::2] < 20.0, -10.0, 0.0), 4.0, 0.6, "fps")
        set_param(hdf, "Groundspeed", np.linspace(150.0, 120.0, DURATION), 1.0, 0.5, "mph")
        set_param(hdf, "Gross Weight", np.full(DURATION // 4, 62.4), 0.25, 0.79, "t")
        on_ground = touchdown.astype(np.int64)  # discrete samples are integers (hdfvalidator.py:338-342)
        set_param(hdf, "Gear (L) On Ground", on_ground, 8.0, 0.0, None, "Discrete", {0: "Air", 1: "Ground"})
        right_mapping = gear_right_mapping or {0: "Ground", 1: "Air"}  # raw 0 = compressed
        set_param(hdf, "Gear (R) On Ground", 1 - on_ground, 8.0, 0.0625, None, "Discrete", right_mapping)
        # a text parameter as FlightDataAnalyzer handles it: data_type ASCII, dtype S6 (hdfvalidator.py:325-330)
        set_param(hdf, "Flight Number", np.array([b"GL1234"] * DURATION, dtype="S6"), 1.0, 0.0, None, "ASCII")
    return path


def gzip_file(path: Path) -> Path:
    """``path`` compressed as FDU's CompressedFile stores it (gzip.GzipFile, level 6; flightdatautilities/
    compression.py:20-24), beside it as ``<name>.gz``."""
    target = path.with_name(path.name + ".gz")
    with path.open("rb") as source, gzip.GzipFile(target, "wb", compresslevel=6) as out:
        shutil.copyfileobj(source, out)
    return target


def fda_get_param(hdf: h5py.File, name: str) -> dict:
    """What ``hdf_file.get_param`` (hdfaccess/file.py:638-743) makes of a parameter: its attributes,
    the values_mapping with numeric keys (hdfaccess/parameter.py:371-378) and the state of each sample."""
    group = hdf["series"][name]
    attrs = group.attrs
    data = group["data"][()]
    out: dict = {"frequency": attrs.get("frequency", 1), "data": data}  # file.py:693-694
    if "values_mapping" in attrs and attrs["values_mapping"].strip():  # file.py:713-717
        mapping = {int(k): v for k, v in json.loads(attrs["values_mapping"]).items()}
        out["values_mapping"] = mapping
        out["states"] = [mapping.get(int(x), "?") for x in data]  # MappedArray, parameter.py:22-24, 93
    out["float_forced"] = "values_mapping" not in out and data.dtype == np.int_  # file.py:719-721
    out["offset"] = attrs["supf_offset"]  # file.py:724-725
    for key in ("arinc_429", "data_type", "description", "lfl", "source_name", "units"):  # file.py:731-732
        if key in attrs:
            out[key] = attrs[key]
    return out
