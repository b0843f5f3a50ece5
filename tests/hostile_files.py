"""A corpus of hostile HDF5 flight files, built fresh by each test (nothing generated is kept in git).

``refused_corpus`` files must be refused before anything is stored, by the upload check and the
worker's reader alike, with the message fragment given; ``accepted_corpus`` files are safe once
their hostile part is left out or bounded, and say what the stored flight must (not) contain.
Files that point outside themselves point at ``victim`` (another operator's stored flight, a
server secret...), so a reader that followed them would show its content.
"""

from __future__ import annotations

import ctypes
import pickle
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import h5py
import numpy as np

Builder = Callable[[h5py.File, Path], None]


def write_victim(path: Path) -> Path:
    """A valid FDA-layout file holding a 'secret' parameter the attacker must never see."""
    with h5py.File(path, "w") as f:
        g = f.create_group("series/Victim Secret")
        g.create_dataset("data", data=np.arange(64.0))
        g.attrs.update({"frequency": 8.0, "supf_offset": 0.0, "units": "g"})
    return path


def _pitch(f: h5py.File, **attrs: object) -> h5py.Group:
    g = f.create_group("series/Pitch")
    g.create_dataset("data", data=np.linspace(0.0, 5.0, 32))
    g.attrs.update({"frequency": 8.0, "supf_offset": 0.0, "units": "deg", **attrs})
    return g


def _with_pitch(extra: Callable[[h5py.File, Path], object]) -> Builder:
    def build(f: h5py.File, victim: Path) -> None:
        _pitch(f)
        extra(f, victim)

    return build


def _virtual(f: h5py.File, victim: Path) -> None:
    layout = h5py.VirtualLayout(shape=(64,), dtype="f8")
    layout[:] = h5py.VirtualSource(str(victim), "series/Victim Secret/data", shape=(64,))
    g = f.create_group("series/Stolen")
    g.create_virtual_dataset("data", layout)
    g.attrs.update({"frequency": 8.0, "units": "g"})


def _external_storage(target: str) -> Builder:
    def build(f: h5py.File, _: Path) -> None:
        g = f.create_group("series/Stolen")
        g.create_dataset("data", shape=(8,), dtype="f8", external=[(target, 0, 64)])
        g.attrs.update({"frequency": 8.0, "units": "g"})

    return build


def _deep(f: h5py.File, _: Path) -> None:
    _pitch(f)
    group = f.create_group("series/Deep")
    for i in range(20):
        group = group.create_group(f"level{i}")


def _chunk_bomb(f: h5py.File, _: Path) -> None:
    # one 32 MB chunk of zeros (about 32 kB compressed): a single read would decode it whole
    g = f.create_group("series/Zeros")
    g.create_dataset("data", data=np.zeros(1 << 22), chunks=(1 << 22,), compression="gzip", maxshape=(None,))
    g.attrs.update({"frequency": 8.0, "units": "g"})


def _many_attributes(f: h5py.File, _: Path) -> None:
    g = _pitch(f)
    for i in range(300):
        g.attrs[f"a{i}"] = i


def _cycle_with_reference(f: h5py.File, _: Path) -> None:
    g = _pitch(f)
    g["loop"] = f["series"]  # a hard-link cycle: the walk must visit each object once
    f.create_dataset("refs", data=[g.ref], dtype=h5py.ref_dtype)


class _Boom:
    """Unpickling this would create ``marker`` (it must never happen)."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def _root(key: str, value: object) -> Builder:
    return _with_pitch(lambda f, _: f.attrs.__setitem__(key, value))


def _link(where: str, link: Callable[[Path], object]) -> Builder:
    return _with_pitch(lambda f, victim: f.__setitem__(where, link(victim)))


def _dataset(**kwargs: object) -> Builder:
    return _with_pitch(lambda f, _: f.create_dataset("extra", **kwargs))


def _external_link(target: str) -> Callable[[Path], object]:
    return lambda victim: h5py.ExternalLink(str(victim), target)


#: a filter id libhdf5 does not have built in (a plugin's): it runs, as an identity, only while a file is built
LINK_FILTER = 32015


def _hdf5_library() -> ctypes.CDLL:
    """The libhdf5 h5py runs on (loaded in this process), for the calls h5py does not wrap."""
    for line in Path("/proc/self/maps").read_text().splitlines():
        path = line.split()[-1]
        if "/libhdf5" in path and "libhdf5_hl" not in path:
            return ctypes.CDLL(path)
    raise RuntimeError("libhdf5 is not loaded")


@contextmanager
def _identity_filter(filter_id: int) -> Iterator[ctypes.CDLL]:
    """``filter_id`` registered with libhdf5 as a filter that changes nothing, unregistered on leaving."""
    signature = ctypes.CFUNCTYPE(
        ctypes.c_size_t,
        ctypes.c_uint,
        ctypes.c_size_t,
        ctypes.POINTER(ctypes.c_uint),
        ctypes.c_size_t,
        ctypes.POINTER(ctypes.c_size_t),
        ctypes.POINTER(ctypes.c_void_p),
    )

    class FilterClass(ctypes.Structure):  # H5Z_class2_t
        _fields_ = [
            ("version", ctypes.c_int),
            ("id", ctypes.c_int),
            ("encoder_present", ctypes.c_uint),
            ("decoder_present", ctypes.c_uint),
            ("name", ctypes.c_char_p),
            ("can_apply", ctypes.c_void_p),
            ("set_local", ctypes.c_void_p),
            ("filter", signature),
        ]

    library = _hdf5_library()
    library.H5Pset_filter.argtypes = [ctypes.c_int64, ctypes.c_int, ctypes.c_uint, ctypes.c_size_t, ctypes.c_void_p]
    identity = signature(lambda _flags, _n, _values, size, _buffer_size, _buffer: size)
    assert library.H5Zregister(ctypes.byref(FilterClass(1, filter_id, 1, 1, b"identity", None, None, identity))) >= 0
    try:
        yield library
    finally:
        library.H5Zunregister(ctypes.c_int(filter_id))


def _filtered_links(library: ctypes.CDLL, plist: h5py.h5p.PropID) -> h5py.h5p.PropID:
    assert library.H5Pset_filter(plist.id, LINK_FILTER, 0, 0, None) >= 0  # mandatory
    return plist


def _filtered_group(f: h5py.File, _: Path, library: ctypes.CDLL) -> None:
    _pitch(f)
    gcpl = _filtered_links(library, h5py.h5p.create(h5py.h5p.GROUP_CREATE))
    group = h5py.Group(h5py.h5g.create(f["series"].id, b"Filtered", gcpl=gcpl))
    for i in range(20):  # dense link storage (a fractal heap, whose blocks go through the filter)
        group.create_group(f"x{i}")


def _filtered_root(f: h5py.File, _: Path, _library: ctypes.CDLL) -> None:
    _pitch(f)
    for i in range(20):
        f.create_group(f"x{i}")


#: builders of files whose link storage is filtered (by :data:`LINK_FILTER`, registered while :func:`build` runs):
#: the filtered group is /series/Filtered, or the root (the file creation property list's filter)
_LINK_FILTER_BUILDERS = {_filtered_group: False, _filtered_root: True}


def refused_corpus(victim: Path) -> dict[str, tuple[Builder, str]]:
    """name -> (builder, fragment of the 422 message)."""
    external = "external raw storage are refused"
    references = "references are refused"
    compound_ref = np.dtype([("x", "f8"), ("r", h5py.ref_dtype)])
    return {
        "external-link": (
            _link("series/Stolen", _external_link("/series/Victim Secret")),
            "external links are refused",
        ),
        "external-link-as-data": (
            _link("series/Stolen/data", _external_link("/series/Victim Secret/data")),
            "external links are refused",
        ),
        "external-link-at-root": (
            lambda f, v: f.__setitem__("series", h5py.ExternalLink(str(v), "/series")),
            "external links are refused",
        ),
        "soft-link": (_link("series/Roll", lambda _: h5py.SoftLink("/series/Pitch")), "soft links are refused"),
        "virtual-dataset": (_virtual, "virtual datasets are refused"),
        "external-raw-storage": (_external_storage(str(victim)), external),
        "external-raw-storage-missing-file": (_external_storage("/nonexistent/secret"), external),
        "external-raw-storage-relative": (_external_storage("var/demo-api-key"), external),
        "plugin-filter": (
            _dataset(data=np.zeros(16), chunks=(16,), compression=32015, allow_unknown_filter=True),
            "filter 32015 is refused",
        ),
        "lzf-filter": (_dataset(data=np.zeros(16), compression="lzf"), "filter 32000 is refused"),
        "object-reference-dataset": (
            _with_pitch(lambda f, _: f.create_dataset("refs", data=[f["series"].ref])),
            references,
        ),
        "region-reference-attribute": (
            _with_pitch(lambda f, _: f.attrs.__setitem__("region", f["series/Pitch/data"].regionref[0:4])),
            references,
        ),
        "reference-in-compound": (_dataset(shape=(1,), dtype=compound_ref), references),
        "filtered-group-links": (_filtered_group, "/series/Filtered: groups with filtered link storage are refused"),
        "filtered-root-links": (_filtered_root, "/: groups with filtered link storage are refused"),
        "reference-cycle": (_cycle_with_reference, references),
        "deep-nesting": (_deep, "nested deeper than"),
        "chunk-bomb": (_chunk_bomb, "chunks of 33554432 bytes"),
        "many-attributes": (_many_attributes, "attributes, more than 256"),
        "huge-parameter-attribute": (lambda f, _: _pitch(f, units="x" * 200_000), "attribute 'units' of"),
        "array-frequency": (lambda f, _: _pitch(f, frequency=np.array([8.0, 16.0])), "'frequency' must be one number"),
        "denormal-frequency": (lambda f, _: _pitch(f, frequency=5e-324), "frequency must be"),
        "infinite-frequency": (lambda f, _: _pitch(f, frequency=np.inf), "frequency must be"),
        "nan-frequency": (lambda f, _: _pitch(f, frequency=np.nan), "frequency must be"),
        "negative-frequency": (lambda f, _: _pitch(f, frequency=-8.0), "frequency must be"),
        "too-slow-frequency": (lambda f, _: _pitch(f, frequency=1e-4), "frequency must be"),
        "huge-offset": (lambda f, _: _pitch(f, supf_offset=1.7e308), "offset must be finite"),
        "nan-offset": (lambda f, _: _pitch(f, supf_offset=np.nan), "offset must be finite"),
        "start-datetime-overflow": (
            _root("start_datetime", "9999-12-31T23:59:59-01:00"),
            "'start_datetime' must be POSIX seconds or ISO 8601",
        ),
        "start-timestamp-huge": (_root("start_timestamp", 1e300), "'start_timestamp' must be"),
        "start-timestamp-nan": (_root("start_timestamp", np.nan), "'start_timestamp' must be"),
        "start-timestamp-array": (_root("start_timestamp", np.arange(3.0)), "'start_timestamp' must be"),
        "duration-infinite": (_root("duration", np.inf), "'duration' must be"),
        "duration-array": (_root("duration", np.arange(3.0)), "'duration' must be one number"),
    }


def accepted_corpus(marker: Path) -> dict[str, tuple[Builder, Callable[[dict], bool]]]:
    """name -> (builder, check of the stored ``file_attributes``); hostile root attributes are bounded or left out."""
    return {
        "array-valued-root-attribute": (
            _root("frequencies", np.array([0.25, 1.0, 8.0])),
            lambda a: a["frequencies"] == [0.25, 1.0, 8.0],
        ),
        "huge-array-root-attribute": (
            _root("big", np.zeros(100_000)),
            lambda a: "big" not in a,
        ),
        "huge-text-root-attribute": (
            _root("essay", "x" * 1_000_000),
            lambda a: "essay" not in a,
        ),
        "non-finite-root-attributes": (
            _with_pitch(lambda f, v: f.attrs.update({"nan": np.nan, "inf": -np.inf})),
            lambda a: a["nan"] == "nan" and a["inf"] == "-inf",
        ),
        "compound-root-attribute": (
            _root("pair", np.zeros(1, dtype=[("a", "f8"), ("b", "i4")])),
            lambda a: "pair" not in a,
        ),
        "pickled-object-root-attribute": (
            _root("aircraft_info", pickle.dumps(_Boom(marker), protocol=0)),
            lambda a: "aircraft_info" not in a and not marker.exists(),
        ),
    }


def build(path: Path, builder: Builder, victim: Path) -> bytes:
    """Write one corpus file at ``path`` and return its bytes."""
    if builder in _LINK_FILTER_BUILDERS:
        with _identity_filter(LINK_FILTER) as library:
            fcpl = h5py.h5p.create(h5py.h5p.FILE_CREATE)
            if _LINK_FILTER_BUILDERS[builder]:
                _filtered_links(library, fcpl)
            fapl = h5py.h5p.create(h5py.h5p.FILE_ACCESS)
            fapl.set_libver_bounds(h5py.h5f.LIBVER_LATEST, h5py.h5f.LIBVER_LATEST)
            with h5py.File(h5py.h5f.create(str(path).encode(), h5py.h5f.ACC_TRUNC, fcpl=fcpl, fapl=fapl)) as f:
                builder(f, victim, library)  # type: ignore[call-arg]
        return path.read_bytes()
    with h5py.File(path, "w", libver="latest") as f:  # dense attribute storage: attributes beyond 64 kB
        builder(f, victim)
    return path.read_bytes()
