"""HDF5 flight files in the FlightDataAccessor (FDA) layout, read without trusting the file.

Layout (FDA ``hdfaccess/file.py``): one group per parameter ``/series/<Name>/`` with datasets
``data`` and ``mask`` (``set_param``, file.py:819-827, gzip level 6, file.py:44) and attributes
``frequency`` (Hz), ``supf_offset`` (s), ``units``, ``data_type``, ``lfl``, ``values_mapping``
(JSON, file.py:860-880); root attributes ``duration`` (s, file.py:303-326), ``start_timestamp``
(POSIX s, file.py:417-453) and free-form ones, pickled by ``set_attr`` (file.py:551-568).

Safety: before any sample or attribute value is read, every object reachable from the root is
checked (:func:`check_structure`): only hard links (no soft, external or user-defined link), no
dataset with external raw storage or a virtual layout, only the gzip/shuffle/fletcher32 filters
libhdf5 has built in (an unknown filter id would make libhdf5 load a plugin), no object or region
reference in any datatype, bounded object count, depth, attributes per object and chunk size.
So the HDF5 library never opens a second file. Error messages are gearlife's own, never
libhdf5's (which would name files on the server).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, overload

import numpy as np

from models.flight_data.attributes import NotPlain, attribute_name, json_value
from models.flight_data.container import FlightData, FlightHeader, Parameter, ParameterHeader
from models.flight_data.errors import FlightDataError
from models.flight_data.limits import ReadLimits, check_duration
from models.flight_data.mapping import BUILTIN, ParameterMapping
from models.flight_data.parameters import ON_GROUND_PARAMETERS, standard_name, standard_unit

if TYPE_CHECKING:  # h5py is imported where a file is read (the API process does not load it otherwise)
    import h5py

#: filters built into libhdf5 that FDA-style files use (FDA writes gzip, hdfaccess/file.py:44)
ALLOWED_FILTERS = {1: "deflate (gzip)", 2: "shuffle", 3: "fletcher32"}
#: dataset options of FDA's writer (hdfaccess/file.py:44)
FDA_DATASET_KWARGS = {"compression": "gzip", "compression_opts": 6}
#: states a values_mapping may name, and characters per state name
MAX_STATES, MAX_STATE_LENGTH = 256, 64
#: version of :func:`check_structure`'s rules (raise it when they change): a file recorded as having passed
#: this version (at upload) is not walked again when it is read
STRUCTURE_CHECK_VERSION = 1
#: samples decoded per block when verifying a dataset without holding it in memory
VERIFY_BLOCK_SAMPLES = 1 << 20
UNREADABLE = "unreadable HDF5 file (corrupt, truncated or not HDF5)"
_H5_ERRORS = (OSError, KeyError, ValueError, TypeError, RuntimeError, AttributeError, IndexError)


class _Refused(FlightDataError):
    pass


# ---------------------------------------------------------------- writing


def write_hdf5(flight: FlightData, path: str | Path) -> None:
    """Write ``flight`` as FlightDataAccessor writes a file, so FDA's ``hdf_file`` and FlightDataAnalyzer
    read it as their own.

    Root: ``hdfaccess_version`` 1 (file.py:93-99), an integer ``duration`` in whole seconds covering
    every sample (file.py:303-326; FDA's validator wants an int, tools/hdfvalidator.py:757-770),
    ``start_timestamp`` POSIX seconds from the recording start (file.py:434-453), ``frequencies``
    (file.py:329-362), then the flight's attributes. Per parameter (``set_param``, file.py:770-880):
    ``data`` and ``mask`` gzip level 6 (file.py:44, 819-827), ``supf_offset``, ``frequency``,
    ``invalid`` 0, ``invalidity_reason``, ``units`` in FlightDataUtilities spelling, ``lfl``,
    ``data_type`` (``Discrete`` with integer samples for a parameter with a ``values_mapping``, else
    ``Signed`` float, hdfvalidator.py:331-342), ``values_mapping`` as JSON (file.py:877-879),
    ``description`` and ``name`` (file.py:767).
    """
    import h5py

    start = flight.header().recorded_start
    with h5py.File(path, "w") as f:
        f.attrs["hdfaccess_version"] = 1
        f.attrs["duration"] = int(math.ceil(flight.duration - 1e-9))
        if start is not None:
            f.attrs["start_timestamp"] = start.timestamp()
        f.attrs["frequencies"] = np.array(sorted({float(p.frequency) for p in flight.parameters.values()}))
        for key, value in flight.attributes.items():
            f.attrs[key] = value
        series = f.create_group("series")
        for p in flight.parameters.values():
            g = series.create_group(p.name)
            g.attrs["name"] = p.name
            data: np.ndarray = p.data
            if p.values_mapping is not None:
                if not np.array_equal(data, np.round(data)):
                    raise FlightDataError(f"parameter {p.name!r}: a discrete parameter needs integer samples")
                data = data.astype(np.int64)
            g.create_dataset("data", data=data, **FDA_DATASET_KWARGS)
            mask = p.mask if p.mask is not None else np.zeros(p.data.shape, dtype=bool)
            g.create_dataset("mask", data=mask, **FDA_DATASET_KWARGS)
            g.attrs["supf_offset"] = float(p.offset)
            g.attrs["frequency"] = float(p.frequency)
            g.attrs["invalid"] = 0
            g.attrs["invalidity_reason"] = ""
            g.attrs["units"] = standard_unit(p.units)
            g.attrs["lfl"] = bool(p.lfl)
            g.attrs["data_type"] = p.data_type or ("Discrete" if p.values_mapping is not None else "Signed")
            if p.values_mapping is not None:
                g.attrs["values_mapping"] = json.dumps({str(k): v for k, v in p.values_mapping.items()})
            g.attrs["description"] = ""


# ---------------------------------------------------------------- structure checks


def _open(path: str | Path) -> h5py.File:
    import h5py

    try:
        return h5py.File(path, "r", locking=False)
    except _H5_ERRORS:
        raise FlightDataError(UNREADABLE) from None


def _link_names(group: h5py.Group) -> list[bytes]:
    names: list[bytes] = []
    group.id.links.iterate(names.append)
    return names


def _check_dtype(dtype: np.dtype, where: str) -> None:
    import h5py

    if h5py.check_dtype(ref=dtype) is not None:
        raise _Refused(f"{where}: object or region references are refused")
    if dtype.fields:
        for field_dtype, *_ in dtype.fields.values():
            _check_dtype(field_dtype, where)
    if dtype.subdtype is not None:
        _check_dtype(dtype.subdtype[0], where)
    base = h5py.check_dtype(vlen=dtype)
    if base is not None and base not in (str, bytes):
        _check_dtype(np.dtype(base), where)


def _check_attributes(obj: h5py.HLObject, where: str, limits: ReadLimits) -> None:
    from h5py import h5a, h5o

    count = h5o.get_info(obj.id).num_attrs
    if count > limits.max_attributes:
        raise _Refused(f"{where}: {count} attributes, more than {limits.max_attributes}")
    for index in range(count):
        attribute = h5a.open(obj.id, index=index)
        try:
            dtype = attribute.dtype
        except _H5_ERRORS:
            raise _Refused(f"{where}: attribute of an unsupported datatype") from None
        _check_dtype(dtype, f"{where} attribute {attribute_name(attribute.name.decode('utf-8', 'replace'))!r}")


def _check_dataset(dataset: h5py.Dataset, where: str, limits: ReadLimits) -> None:
    from h5py import h5d

    plist = dataset.id.get_create_plist()
    layout = plist.get_layout()
    if layout == h5d.VIRTUAL:
        raise _Refused(f"{where}: virtual datasets are refused")
    if plist.get_external_count() > 0:
        raise _Refused(f"{where}: datasets with external raw storage are refused")
    for index in range(plist.get_nfilters()):
        filter_id = plist.get_filter(index)[0]
        if filter_id not in ALLOWED_FILTERS:
            raise _Refused(f"{where}: filter {filter_id} is refused (allowed: {', '.join(ALLOWED_FILTERS.values())})")
    try:
        dtype = dataset.dtype
    except _H5_ERRORS:
        raise _Refused(f"{where}: unsupported datatype") from None
    _check_dtype(dtype, where)
    if layout == h5d.CHUNKED:
        chunk_bytes = math.prod(plist.get_chunk()) * dtype.itemsize
        if chunk_bytes > limits.max_chunk_bytes:
            raise _Refused(f"{where}: chunks of {chunk_bytes} bytes, more than {limits.max_chunk_bytes}")


def check_structure(f: h5py.File, limits: ReadLimits) -> None:
    """Refuse a file with anything that makes libhdf5 open another file or decode without bound.

    Walks every object reachable from the root by hard links (each once), reading no data.
    """
    from h5py import h5l, h5o

    stack = [(f, "", 0)]
    seen: set[tuple[int, int]] = set()
    while stack:
        group, path, depth = stack.pop()
        _check_attributes(group, path or "/", limits)
        for raw in _link_names(group):
            name = raw.decode("utf-8", "replace")
            where = f"{path}/{name}"
            link_type = group.id.links.get_info(raw).type
            if link_type != h5l.TYPE_HARD:
                kind = {h5l.TYPE_SOFT: "soft", h5l.TYPE_EXTERNAL: "external"}.get(link_type, "user-defined")
                raise _Refused(f"{where}: {kind} links are refused (only hard links)")
            info = h5o.get_info(h5o.open(group.id, raw))
            key = (info.fileno, info.addr)
            if key in seen:
                continue
            seen.add(key)
            if len(seen) > limits.max_objects:
                raise _Refused(f"more than {limits.max_objects} HDF5 objects")
            obj = group[raw]
            _check_attributes(obj, where, limits)
            if info.type == h5o.TYPE_GROUP:
                if depth + 1 > limits.max_depth:
                    raise _Refused(f"{where}: groups nested deeper than {limits.max_depth}")
                stack.append((obj, where, depth + 1))
            elif info.type == h5o.TYPE_DATASET:
                _check_dataset(obj, where, limits)
            else:  # a named datatype
                _check_dtype(obj.dtype, where)


# ---------------------------------------------------------------- attributes


def _attribute(obj: h5py.HLObject, key: str, where: str, limits: ReadLimits) -> Any:
    """Value of attribute ``key`` (None if absent); its size is checked before it is read."""
    import h5py
    from h5py import h5a

    if key not in obj.attrs:
        return None
    attribute = h5a.open(obj.id, key.encode())
    size, shape = attribute.get_storage_size(), attribute.shape
    if size > limits.max_attribute_bytes:
        raise _Refused(f"{where}: attribute {key!r} of {size} bytes, more than {limits.max_attribute_bytes}")
    if h5py.check_dtype(vlen=attribute.dtype) is not None and shape not in ((), (1,)):
        raise _Refused(f"{where}: attribute {key!r} must be one value, got shape {shape}")
    value = obj.attrs[key]
    if isinstance(value, h5py.Empty):
        raise _Refused(f"{where}: attribute {key!r} is empty")
    if isinstance(value, str | bytes) and len(value) > limits.max_attribute_bytes:  # variable-length text
        raise _Refused(f"{where}: attribute {key!r} of {len(value)} bytes, more than {limits.max_attribute_bytes}")
    return value


def _number(obj: h5py.HLObject, key: str, where: str, limits: ReadLimits, default: float | None = None) -> float:
    value = _attribute(obj, key, where, limits)
    if value is None:
        if default is None:
            raise FlightDataError(f"{where} lacks the {key!r} attribute")
        return default
    array = np.asarray(value)
    if array.shape not in ((), (1,)) or array.dtype.kind not in "iuf":
        raise FlightDataError(f"{where}: attribute {key!r} must be one number, got {array.dtype} {array.shape}")
    return float(array.reshape(()))


def _text(obj: h5py.HLObject, key: str, where: str, limits: ReadLimits) -> str | None:
    value = _attribute(obj, key, where, limits)
    if isinstance(value, np.ndarray) and value.shape in ((), (1,)) and value.dtype.kind in "SUO":
        value = value.reshape(())[()]
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    raise FlightDataError(f"{where}: attribute {key!r} must be text")


def root_attributes(f: h5py.File, limits: ReadLimits) -> tuple[dict[str, Any], list[str]]:
    """Root attributes as JSON-safe values, and a note per attribute left out (too large, not plain data)."""
    attributes: dict[str, Any] = {}
    notes: list[str] = []
    for key in f.attrs:
        name = attribute_name(key)
        try:
            value = _attribute(f, key, "/", limits)
            attributes[name] = json_value(value, max_bytes=limits.max_attribute_bytes)
        except (_Refused, NotPlain) as exc:
            notes.append(f"file attribute {name!r} left out: {exc}")
    return attributes, notes


# ---------------------------------------------------------------- series


@dataclass(frozen=True)
class _Series:
    name: str
    data: h5py.Dataset
    mask: h5py.Dataset | None
    header: ParameterHeader


def _series(f: h5py.File, limits: ReadLimits, notes: list[str], mapping: ParameterMapping) -> list[_Series]:
    import h5py

    series = f.get("series")
    if not isinstance(series, h5py.Group):
        raise FlightDataError("HDF5 file has no /series group (FlightDataAccessor layout expected)")
    out = []
    for name, group in series.items():
        where = f"/series/{name}"
        if not isinstance(group, h5py.Group):
            raise FlightDataError(f"{where} must be a group")
        data, mask = group.get("data"), group.get("mask")
        if isinstance(data, h5py.Dataset) and data.ndim == 1 and data.dtype.kind in "SUO":
            notes.append(f"parameter {name!r}: text samples ({data.dtype}) skipped")
            continue
        if (
            not isinstance(data, h5py.Dataset)
            or data.ndim != 1
            or data.dtype.kind not in "biuf"
            or data.dtype.itemsize > 8
        ):
            raise FlightDataError(f"{where}/data must be a 1-D numeric dataset")
        if mask is not None and (
            not isinstance(mask, h5py.Dataset) or mask.shape != data.shape or mask.dtype.kind not in "biu"
        ):
            raise FlightDataError(f"{where}/mask must be a boolean dataset shaped like data")
        resolved = mapping.resolve(name, _text(group, "units", where, limits))
        states = _values_mapping(group, name, where, limits, notes)
        header = ParameterHeader(
            name=resolved.name,
            frequency=_number(group, "frequency", where, limits),
            offset=_number(group, "supf_offset", where, limits, 0.0),
            units=resolved.units or "",
            samples=int(data.size),
            values_mapping=states if states is not None else resolved.values_mapping,
        )
        out.append(_Series(header.name, data, mask, header))
    limits.check_samples(sum(s.header.samples for s in out))
    return out


def _values_mapping(
    group: h5py.Group, name: str, where: str, limits: ReadLimits, notes: list[str]
) -> dict[int, str] | None:
    """FDA's ``values_mapping`` (JSON object raw value -> state, file.py:713-717, keys made numbers as in
    hdfaccess/parameter.py:371-378); only integer raw values are read. A mapping that cannot be read is
    refused for a weight-on-wheels parameter and left out with a note for any other."""
    text = _text(group, "values_mapping", where, limits)
    if text is None or not text.strip():
        return None
    try:
        raw = json.loads(text)
        if not isinstance(raw, dict) or not 0 < len(raw) <= MAX_STATES:
            raise ValueError
        mapping = {int(key): str(state)[:MAX_STATE_LENGTH] for key, state in raw.items()}
    except (ValueError, TypeError):
        if standard_name(name) in ON_GROUND_PARAMETERS:
            raise FlightDataError(
                f"{where}: attribute 'values_mapping' must be a JSON object of integer raw values to state names"
            ) from None
        notes.append(f"parameter {name!r}: values_mapping not readable, left out")
        return None
    return mapping


def _stated_duration(f: h5py.File, limits: ReadLimits) -> float | None:
    if "duration" not in f.attrs:
        return None
    return check_duration(_number(f, "duration", "/", limits))


@overload
def _read(
    path: str | Path,
    limits: ReadLimits,
    samples: Literal[True],
    mapping: ParameterMapping,
    only: frozenset[str] | None = None,
    structure_checked: bool = False,
) -> FlightData: ...
@overload
def _read(
    path: str | Path,
    limits: ReadLimits,
    samples: Literal[False],
    mapping: ParameterMapping,
    only: frozenset[str] | None = None,
    structure_checked: bool = False,
) -> FlightHeader: ...
def _read(
    path: str | Path,
    limits: ReadLimits,
    samples: bool,
    mapping: ParameterMapping,
    only: frozenset[str] | None = None,
    structure_checked: bool = False,
) -> FlightData | FlightHeader:
    with _open(path) as f:
        try:
            if not structure_checked:
                check_structure(f, limits)
            notes: list[str] = []
            series = _series(f, limits, notes, mapping)
            attributes, attribute_notes = root_attributes(f, limits)
            attributes.pop("duration", None)
            notes.extend(attribute_notes)
            duration = _stated_duration(f, limits)
            if samples:
                flight = FlightData(attributes=attributes, stated_duration=duration, notes=notes)
                if only is not None:
                    flight.recorded = {s.name: s.header for s in series}
                for s in series:
                    if only is not None and s.name not in only:
                        continue
                    flight.add(
                        Parameter(
                            name=s.name,
                            data=np.asarray(s.data[()], dtype=np.float64),
                            frequency=s.header.frequency,
                            offset=s.header.offset,
                            units=s.header.units,
                            mask=None if s.mask is None else np.asarray(s.mask[()], dtype=bool),
                            values_mapping=s.header.values_mapping,
                        )
                    )
                return flight
            header = FlightHeader(attributes=attributes, stated_duration=duration, notes=notes)
            for s in series:
                for dataset in (s.data, s.mask) if s.mask is not None else (s.data,):
                    for start in range(0, dataset.size, VERIFY_BLOCK_SAMPLES):
                        dataset[start : start + VERIFY_BLOCK_SAMPLES]
                header.parameters[s.name] = s.header
            return header
        except FlightDataError:
            raise
        except _H5_ERRORS:
            raise FlightDataError(UNREADABLE) from None


def read_hdf5(
    path: str | Path,
    max_samples: int | None = None,
    *,
    limits: ReadLimits | None = None,
    mapping: ParameterMapping = BUILTIN,
    only: frozenset[str] | None = None,
    structure_checked: bool = False,
) -> FlightData:
    """Read an HDF5 file in the FlightDataAccessor layout, after :func:`check_structure` (unless
    ``structure_checked``: the file passed it before, under these limits, e.g. at upload).

    ``max_samples`` (or ``limits.max_samples``) bounds what is decoded; sizes are checked before
    any sample is read. With ``only`` (standard names) only those parameters' samples are decoded.
    """
    return _read(path, limits or ReadLimits(max_samples=max_samples), True, mapping, only, structure_checked)


def read_hdf5_header(
    path: str | Path,
    max_samples: int | None = None,
    *,
    limits: ReadLimits | None = None,
    mapping: ParameterMapping = BUILTIN,
) -> FlightHeader:
    """Parameters and attributes of an HDF5 flight file, every dataset decoded block by block
    (memory bounded by ``VERIFY_BLOCK_SAMPLES``) so a corrupt chunk is found now; no sample kept."""
    return _read(path, limits or ReadLimits(max_samples=max_samples), False, mapping)
