"""HDF5 flight files in the FlightDataAccessor (FDA) layout, read without trusting the file.

Layout (FDA ``hdfaccess/file.py``): one group per parameter ``/series/<Name>/`` with datasets
``data`` and ``mask`` (``set_param``, file.py:819-827, gzip level 6, file.py:44) and attributes
``frequency`` (Hz), ``supf_offset`` (s), ``units``, ``data_type``, ``lfl``, ``values_mapping``
(JSON, file.py:860-880); root attributes ``duration`` (s, file.py:303-326), ``start_timestamp``
(POSIX s, file.py:417-453) and free-form ones, pickled by ``set_attr`` (file.py:551-568).

Safety: before any sample or attribute value is read, every object reachable from the root is
checked (:func:`check_structure`): only hard links (no soft, external or user-defined link), no
dataset with external raw storage or a virtual layout, only the gzip/shuffle/fletcher32 filters
libhdf5 has built in (an unknown filter id would make libhdf5 load a plugin), no group (the root
included) whose link storage is filtered (libhdf5 would look for the filter's plugin when the
group's links are listed, before any check of the filter could run), no object or region
reference in any datatype (looked for twice: by the HDF5 datatype class and by h5py's numpy dtype), bounded
object count, depth, attributes per object and chunk size.
So the HDF5 library never opens a second file. Error messages are gearlife's own, never
libhdf5's (which would name files on the server).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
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
STRUCTURE_CHECK_VERSION = 2  # 2: groups with filtered link storage refused
#: samples decoded per block when verifying a dataset without holding it in memory
VERIFY_BLOCK_SAMPLES = 1 << 20
UNREADABLE = "unreadable HDF5 file (corrupt, truncated or not HDF5)"
#: an object header's filter pipeline message (HDF5 message type 0x000B), as a bit of ``ObjInfo.hdr.mesg.present``
_PIPELINE_MESSAGE = 1 << 0x000B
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


#: where a refusal happened: the text, or a function making it (built only when something is refused)
Where = str | Callable[[], str]


def _where(where: Where) -> str:
    return where if isinstance(where, str) else where()


def _plain_dtype(dtype: np.dtype) -> bool:
    """A numpy dtype that cannot hold a reference: no h5py metadata (h5py marks references, variable-length
    and enum types by metadata, which :func:`h5py.check_dtype` reads), no fields, no subarray, not object."""
    return dtype.metadata is None and dtype.names is None and dtype.subdtype is None and dtype.kind != "O"


def _check_dtype(dtype: np.dtype, where: Where) -> None:
    import h5py

    if _plain_dtype(dtype):
        return
    if h5py.check_dtype(ref=dtype) is not None:
        raise _Refused(f"{_where(where)}: object or region references are refused")
    if dtype.fields:
        for field_dtype, *_ in dtype.fields.values():
            _check_dtype(field_dtype, where)
    if dtype.subdtype is not None:
        _check_dtype(dtype.subdtype[0], where)
    base = h5py.check_dtype(vlen=dtype)
    if base is not None and base not in (str, bytes):
        _check_dtype(np.dtype(base), where)


def _refuse_reference_class(type_id: h5py.h5t.TypeID, where: Where) -> None:
    """Refuse an HDF5 datatype that is or holds (as a compound member, array or variable-length base) one of
    the reference class, whatever numpy form h5py gives it; :func:`_check_dtype` checks h5py's numpy form as
    well."""
    from h5py import h5t

    kind = type_id.get_class()
    if kind == h5t.REFERENCE:
        raise _Refused(f"{_where(where)}: object or region references are refused")
    if kind == h5t.COMPOUND:
        for index in range(type_id.get_nmembers()):
            _refuse_reference_class(type_id.get_member_type(index), where)
    elif kind in (h5t.ARRAY, h5t.VLEN):
        _refuse_reference_class(type_id.get_super(), where)


def _check_attributes(oid: h5py.h5o.ObjectID, count: int, where: str, limits: ReadLimits) -> None:
    """Every attribute of the object ``oid`` (``count`` of them, from its object info): each is opened and its
    datatype checked (:func:`_refuse_reference_class`, :func:`_check_dtype`), none read. The attribute's name
    is read for a refusal's message only."""
    from h5py import h5a

    if count > limits.max_attributes:
        raise _Refused(f"{where}: {count} attributes, more than {limits.max_attributes}")
    for index in range(count):
        attribute = h5a.open(oid, index=index)

        def context(attribute: h5py.h5a.AttrID = attribute) -> str:
            return f"{where} attribute {attribute_name(attribute.name.decode('utf-8', 'replace'))!r}"

        try:
            type_id = attribute.get_type()
            dtype = type_id.dtype
        except _H5_ERRORS:
            raise _Refused(f"{where}: attribute of an unsupported datatype") from None
        _refuse_reference_class(type_id, context)
        _check_dtype(dtype, context)


def _check_dataset(dataset: h5py.h5d.DatasetID, where: str, limits: ReadLimits) -> None:
    from h5py import h5d

    plist = dataset.get_create_plist()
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
        type_id = dataset.get_type()
        dtype = dataset.dtype
    except _H5_ERRORS:
        raise _Refused(f"{where}: unsupported datatype") from None
    _refuse_reference_class(type_id, where)
    _check_dtype(dtype, where)
    if layout == h5d.CHUNKED:
        chunk_bytes = math.prod(plist.get_chunk()) * dtype.itemsize
        if chunk_bytes > limits.max_chunk_bytes:
            raise _Refused(f"{where}: chunks of {chunk_bytes} bytes, more than {limits.max_chunk_bytes}")


def _check_named_type(type_id: h5py.h5t.TypeID, where: str) -> None:
    try:
        dtype = type_id.dtype
    except _H5_ERRORS:
        raise _Refused(f"{where}: unsupported datatype") from None
    _refuse_reference_class(type_id, where)
    _check_dtype(dtype, where)


def _links(group: h5py.h5g.GroupID, budget: int) -> list[tuple[bytes, int]]:
    """Name and type of every link of ``group``, in one pass; the listing stops after ``budget`` + 1 links."""
    links: list[tuple[bytes, int]] = []

    def visit(raw: bytes, info: h5py.h5l.LinkInfo) -> bool | None:
        links.append((raw, info.type))
        return True if len(links) > budget else None  # anything but None stops h5py's iteration

    group.links.iterate(visit, info=True)
    return links


def _check_group(info: h5py.h5o.ObjInfo, where: str) -> None:
    """Refuse a group whose links are stored through a filter pipeline (any group creation property list, the
    file's for the root, may set one for its dense link storage): listing its links would run the pipeline, and
    for a filter libhdf5 lacks it searches the plugin directories and loads libraries from them. Checked from the
    object header, before the group's links are listed; h5py writes no such group."""
    if info.hdr.mesg.present & _PIPELINE_MESSAGE:
        raise _Refused(f"{where}: groups with filtered link storage are refused")


def check_structure(f: h5py.File, limits: ReadLimits) -> None:
    """Refuse a file with anything that makes libhdf5 open another file or decode without bound.

    Walks every object reachable from the root by hard links (each once), reading no data, on h5py's
    low-level identifiers (no high-level object is made per link).
    """
    from h5py import h5l, h5o

    root = f.id
    stack: list[tuple[h5py.h5g.GroupID, str, int]] = [(root, "", 0)]
    root_info = h5o.get_info(root)
    _check_group(root_info, "/")
    _check_attributes(root, root_info.num_attrs, "/", limits)
    seen: set[tuple[int, int]] = set()
    listed = 0
    while stack:
        group, path, depth = stack.pop()
        links = _links(group, limits.max_links - listed)
        listed += len(links)
        if listed > limits.max_links:
            raise _Refused(f"more than {limits.max_links} HDF5 links")
        for raw, link_type in links:
            where = f"{path}/{raw.decode('utf-8', 'replace')}"
            if link_type != h5l.TYPE_HARD:
                kind = {h5l.TYPE_SOFT: "soft", h5l.TYPE_EXTERNAL: "external"}.get(link_type, "user-defined")
                raise _Refused(f"{where}: {kind} links are refused (only hard links)")
            oid = h5o.open(group, raw)
            info = h5o.get_info(oid)
            key = (info.fileno, info.addr)
            if key in seen:
                continue
            seen.add(key)
            if len(seen) > limits.max_objects:
                raise _Refused(f"more than {limits.max_objects} HDF5 objects")
            _check_attributes(oid, info.num_attrs, where, limits)
            if info.type == h5o.TYPE_GROUP:
                if depth + 1 > limits.max_depth:
                    raise _Refused(f"{where}: groups nested deeper than {limits.max_depth}")
                _check_group(info, where)
                stack.append((oid, where, depth + 1))
            elif info.type == h5o.TYPE_DATASET:
                _check_dataset(oid, where, limits)
            else:  # a named datatype
                _check_named_type(oid, where)


# ---------------------------------------------------------------- attributes


def _attribute_value(attribute: h5py.h5a.AttrID, dtype: np.dtype, shape: tuple[int, ...] | None) -> Any:
    """The value of an open attribute of numpy type ``dtype`` (its ``attribute.dtype``), read as h5py's
    ``AttributeManager.__getitem__`` reads it (h5py 3, ``_hl/attrs.py``: ``Empty`` for a null dataspace, a
    top-level array type as extra dimensions, variable-length strings decoded, a scalar unwrapped), without
    opening it and converting its datatype a second time (tests check it against h5py's on every kind). ``shape``:
    ``attribute.shape``, already read."""
    import h5py

    if shape is None:
        return h5py.Empty(dtype)
    memory_type = h5py.h5t.py_create(dtype)
    if dtype.subdtype is not None:
        dtype, extra = dtype.subdtype
        shape = shape + extra
    array = np.zeros(shape, dtype=dtype, order="C")
    attribute.read(array, mtype=memory_type)
    string_info = h5py.h5t.check_string_dtype(dtype)
    if string_info and string_info.length is None:
        array = np.array([b.decode("utf-8", "surrogateescape") for b in array.flat], dtype=dtype).reshape(array.shape)
    if array.ndim == 0:
        return array[()]
    return array


def _nested_variable_length(dtype: np.dtype, vlen: Any) -> bool:
    """A variable-length string or sequence below the top level of an attribute's type (a compound member, an
    array's or a sequence's base; ``vlen``: ``h5py.check_dtype(vlen=dtype)``). Its storage size counts 16 bytes per
    such element whatever it holds, and every element may name the same large heap object: 500 members naming one
    8 MB string, in an 8 MB file, decode to 4 GB. No attribute gearlife stores is of such a type."""
    if dtype.names is not None or dtype.subdtype is not None:
        return dtype.hasobject
    return vlen is not None and vlen not in (str, bytes) and np.dtype(vlen).hasobject


def _attribute(oid: h5py.h5o.ObjectID, key: str, where: str, limits: ReadLimits) -> Any:
    """Value of attribute ``key`` of the object ``oid`` (None if absent); its size is checked before it is read."""
    import h5py

    raw = key.encode()
    if not h5py.h5a.exists(oid, raw):
        return None
    attribute = h5py.h5a.open(oid, raw)
    size, shape = attribute.get_storage_size(), attribute.shape
    if size > limits.max_attribute_bytes:
        raise _Refused(f"{where}: attribute {key!r} of {size} bytes, more than {limits.max_attribute_bytes}")
    dtype = attribute.dtype
    vlen = h5py.check_dtype(vlen=dtype)
    if vlen is not None and shape not in ((), (1,)):
        raise _Refused(f"{where}: attribute {key!r} must be one value, got shape {shape}")
    if _nested_variable_length(dtype, vlen):
        raise _Refused(f"{where}: attribute {key!r} holds variable-length members (not read)")
    value = _attribute_value(attribute, dtype, shape)
    if isinstance(value, h5py.Empty):
        raise _Refused(f"{where}: attribute {key!r} is empty")
    if isinstance(value, str | bytes) and len(value) > limits.max_attribute_bytes:  # variable-length text
        raise _Refused(f"{where}: attribute {key!r} of {len(value)} bytes, more than {limits.max_attribute_bytes}")
    return value


def _number(obj: h5py.h5o.ObjectID, key: str, where: str, limits: ReadLimits, default: float | None = None) -> float:
    value = _attribute(obj, key, where, limits)
    if value is None:
        if default is None:
            raise FlightDataError(f"{where} lacks the {key!r} attribute")
        return default
    array = np.asarray(value)
    if array.shape not in ((), (1,)) or array.dtype.kind not in "iuf":
        raise FlightDataError(f"{where}: attribute {key!r} must be one number, got {array.dtype} {array.shape}")
    return float(array.reshape(()))


def _text(obj: h5py.h5o.ObjectID, key: str, where: str, limits: ReadLimits) -> str | None:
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
        if isinstance(key, bytes):  # h5py gives a name that is not UTF-8 as bytes
            name = attribute_name(key.decode("utf-8", "replace"))
            notes.append(f"file attribute {name!r} left out: its name is not UTF-8")
            continue
        name = attribute_name(key)
        try:
            value = _attribute(f.id, key, "/", limits)
            attributes[name] = json_value(value, max_bytes=limits.max_attribute_bytes)
        except (_Refused, NotPlain) as exc:
            notes.append(f"file attribute {name!r} left out: {exc}")
    return attributes, notes


# ---------------------------------------------------------------- series


@dataclass(frozen=True)
class _Series:
    name: str
    data: h5py.h5d.DatasetID
    mask: h5py.h5d.DatasetID | None
    header: ParameterHeader


def _decoded_name(raw: bytes) -> str | bytes:
    """A link name as h5py's high-level objects give it (``HLObject._d``: UTF-8 text, else the bytes)."""
    try:
        return raw.decode("utf8")
    except UnicodeDecodeError:
        return raw


def _member(group: h5py.h5g.GroupID, raw: bytes) -> h5py.h5o.ObjectID | None:
    """The object linked as ``raw`` in ``group`` (``Group.get``), None when there is no such link."""
    import h5py

    if not group.links.exists(raw):
        return None
    return h5py.h5o.open(group, raw)


def _series(f: h5py.File, limits: ReadLimits, notes: list[str], mapping: ParameterMapping) -> list[_Series]:
    """Every parameter's header and datasets, on h5py's low-level identifiers (one open per object)."""
    import h5py

    GroupID, DatasetID = h5py.h5g.GroupID, h5py.h5d.DatasetID  # noqa: N806 - classes
    series = _member(f.id, b"series")
    if not isinstance(series, GroupID):
        raise FlightDataError("HDF5 file has no /series group (FlightDataAccessor layout expected)")
    out = []
    for raw in list(series):  # the high-level Group's order (it iterates this identifier)
        name: Any = _decoded_name(raw)
        where = f"/series/{name}"
        if isinstance(name, bytes):
            notes.append(f"parameter {raw.decode('utf-8', 'replace')!r}: its name is not UTF-8, skipped")
            continue
        group = h5py.h5o.open(series, raw)
        if not isinstance(group, GroupID):
            raise FlightDataError(f"{where} must be a group")
        data, mask = _member(group, b"data"), _member(group, b"mask")
        if isinstance(data, DatasetID) and data.rank == 1 and data.dtype.kind in "SUO":
            notes.append(f"parameter {name!r}: text samples ({data.dtype}) skipped")
            continue
        if (
            not isinstance(data, DatasetID)
            or data.rank != 1
            or data.dtype.kind not in "biuf"
            or data.dtype.itemsize > 8
        ):
            raise FlightDataError(f"{where}/data must be a 1-D numeric dataset")
        shape = data.shape
        if mask is not None and (
            not isinstance(mask, DatasetID) or mask.shape != shape or mask.dtype.kind not in "biu"
        ):
            raise FlightDataError(f"{where}/mask must be a boolean dataset shaped like data")
        resolved = mapping.resolve(name, _text(group, "units", where, limits))
        states = _values_mapping(group, name, where, limits, notes)
        header = ParameterHeader(
            name=resolved.name,
            frequency=_number(group, "frequency", where, limits),
            offset=_number(group, "supf_offset", where, limits, 0.0),
            units=resolved.units or "",
            samples=int(shape[0]),
            values_mapping=states if states is not None else resolved.values_mapping,
        )
        out.append(_Series(header.name, data, mask, header))
    limits.check_samples(sum(s.header.samples for s in out))
    return out


def _samples(dataset: h5py.h5d.DatasetID, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Every sample of a dataset (of ``shape``, when known), in its own dtype (``Dataset[()]``)."""
    import h5py

    array = np.empty(dataset.shape if shape is None else shape, dtype=dataset.dtype)
    dataset.read(h5py.h5s.ALL, h5py.h5s.ALL, array)
    return array


def _verify(dataset: h5py.h5d.DatasetID, size: int, block: int = 0) -> None:
    """Decode every sample of a 1-D dataset of ``size`` samples, ``block`` at a time (memory bounded), keeping
    none."""
    import h5py

    block = block or VERIFY_BLOCK_SAMPLES
    if size <= block:
        _samples(dataset, (size,))
        return
    space = dataset.get_space()
    buffer = np.empty((block,), dtype=dataset.dtype)
    for start in range(0, size, block):
        count = min(block, size - start)
        space.select_hyperslab((start,), (count,))
        target = buffer[:count]
        dataset.read(h5py.h5s.create_simple((count,)), space, target)


def _values_mapping(
    group: h5py.h5g.GroupID, name: str, where: str, limits: ReadLimits, notes: list[str]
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
    return check_duration(_number(f.id, "duration", "/", limits))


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
                            data=np.asarray(_samples(s.data, (s.header.samples,)), dtype=np.float64),
                            frequency=s.header.frequency,
                            offset=s.header.offset,
                            units=s.header.units,
                            mask=None
                            if s.mask is None
                            else np.asarray(_samples(s.mask, (s.header.samples,)), dtype=bool),
                            values_mapping=s.header.values_mapping,
                        )
                    )
                return flight
            header = FlightHeader(attributes=attributes, stated_duration=duration, notes=notes)
            for s in series:
                for dataset in (s.data, s.mask) if s.mask is not None else (s.data,):
                    _verify(dataset, s.header.samples)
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
