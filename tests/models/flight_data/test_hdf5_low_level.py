"""The HDF5 reader's low-level paths (one open per attribute and object) against h5py's high-level reads."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from models.flight_data import FlightDataError, read_flight_header
from models.flight_data import hdf5 as reader


def _vlen_ints() -> np.ndarray:
    value = np.empty(2, dtype=object)
    value[0], value[1] = np.arange(3, dtype="i4"), np.arange(2, dtype="i4")
    return value


#: name -> (value, dtype, shape) given to ``attrs.create`` (None: h5py's choice)
ATTRIBUTE_KINDS = {
    "float": (8.0, None, None),
    "float32": (np.float32(1.25), None, None),
    "float16": (np.float16(1.5), None, None),
    "int8": (np.int8(-3), None, None),
    "uint64": (np.uint64(2**63 + 5), None, None),
    "bool": (np.bool_(True), None, None),
    "complex": (np.complex128(1 + 2j), None, None),
    "text": ("deg", None, None),
    "text-array": (np.array(["a", "bb"], dtype=h5py.string_dtype()), None, None),
    "fixed-bytes": (np.bytes_(b"abc"), None, None),
    "fixed-utf8": (np.array("héllo".encode(), dtype=h5py.string_dtype("utf-8", 6)), None, None),
    "not-utf8": (np.void(b"\xff\xfe"), None, None),
    "bytes": (b"\x80abc", None, None),
    "empty": (h5py.Empty("f8"), None, None),
    "float-array": (np.arange(5.0), None, None),
    "two-d": (np.zeros((2, 3)), None, None),
    "list": ([1, 2, 3], None, None),
    "enum": (1, h5py.enum_dtype({"A": 1, "B": 2}, basetype="i1"), None),
    "array-type": (np.arange(6.0).reshape(2, 3), np.dtype("(3,)f8"), (2, 3)),
    "compound": (np.zeros(2, dtype=[("a", "f8"), ("b", "S3")]), None, None),
    "vlen-ints": (_vlen_ints(), h5py.vlen_dtype("i4"), None),
}


def _same(got: object, want: object) -> bool:
    if isinstance(want, h5py.Empty):
        return isinstance(got, h5py.Empty) and got.dtype == want.dtype
    if type(got) is not type(want):
        return False
    if isinstance(want, np.ndarray):
        assert isinstance(got, np.ndarray)
        if want.dtype != got.dtype or want.shape != got.shape:
            return False
        if want.dtype.kind == "O":
            return all(_same(g, w) for g, w in zip(got.flat, want.flat, strict=True))
        return want.tobytes() == got.tobytes()
    if isinstance(want, np.generic):
        return got.dtype == want.dtype and got.tobytes() == want.tobytes()  # type: ignore[attr-defined]
    return got == want


@pytest.mark.parametrize("kind", sorted(ATTRIBUTE_KINDS))
def test_an_attribute_reads_as_h5py_reads_it(tmp_path, kind):
    value, dtype, shape = ATTRIBUTE_KINDS[kind]
    path = tmp_path / "a.h5"
    with h5py.File(path, "w") as f:
        group = f.create_group("series/Pitch")
        for owner in (f, group):
            owner.attrs.create("x", value, dtype=dtype, shape=shape)
    with h5py.File(path, "r") as f:
        for owner in (f, f["series/Pitch"]):
            attribute = h5py.h5a.open(owner.id, b"x")
            got, want = reader._attribute_value(attribute, attribute.dtype, attribute.shape), owner.attrs["x"]
            assert _same(got, want), (got, want)


@pytest.mark.parametrize("dtype", ["f8", "f4", "i8", "u1", "bool"])
def test_samples_read_as_h5py_reads_them(tmp_path, dtype):
    data = (np.arange(1000) % 7).astype(dtype)
    path = tmp_path / "d.h5"
    with h5py.File(path, "w") as f:
        f.create_dataset("data", data=data, chunks=(100,), compression="gzip")
        f.create_dataset("none", data=np.zeros(0, dtype=dtype))
    with h5py.File(path, "r") as f:
        for name in ("data", "none"):
            got, want = reader._samples(f[name].id), f[name][()]
            assert got.dtype == want.dtype and got.tobytes() == want.tobytes()


@pytest.mark.parametrize("chunk", range(5))
def test_the_header_check_decodes_every_block(tmp_path, monkeypatch, chunk):
    """Blocks of 20,000 samples over 50,000 (chunks of 10,000): a corrupt chunk anywhere, the last partial block
    included, is found."""
    path = tmp_path / "corrupt.h5"
    with h5py.File(path, "w") as f:
        g = f.create_group("series/Noise")
        g.create_dataset(
            "data", data=np.random.default_rng(0).standard_normal(50_000), chunks=(10_000,), compression="gzip"
        )
        g.attrs.update({"frequency": 8.0, "units": "g"})
        info = g["data"].id.get_chunk_info(chunk)
    intact = path.read_bytes()
    monkeypatch.setattr(reader, "VERIFY_BLOCK_SAMPLES", 20_000)
    assert read_flight_header(path).total_samples == 50_000
    raw = bytearray(intact)
    raw[info.byte_offset + 10 : info.byte_offset + 60] = b"\xff" * 50
    path.write_bytes(bytes(raw))
    with pytest.raises(FlightDataError, match="unreadable"):
        read_flight_header(path)


@pytest.mark.parametrize("where", ["root", "group", "dataset"])
def test_the_walk_refuses_a_reference_attribute_on_any_object(tmp_path, where):
    path = tmp_path / "ref.h5"
    with h5py.File(path, "w") as f:
        g = f.create_group("series/Pitch")
        g.create_dataset("data", data=np.arange(4.0))
        g.attrs.update({"frequency": 1.0, "units": "deg"})
        owner = {"root": f, "group": g, "dataset": g["data"]}[where]
        owner.attrs["ref"] = g.ref
    with pytest.raises(FlightDataError, match="attribute 'ref': object or region references are refused"):
        read_flight_header(path)


REFERENCE_FILES = ["object-reference-dataset", "region-reference-attribute", "reference-in-compound", "reference-cycle"]


@pytest.mark.parametrize("name", REFERENCE_FILES)
@pytest.mark.parametrize("alone", ["hdf5 class", "h5py dtype"])
def test_each_reference_check_alone_refuses_references(tmp_path, monkeypatch, name, alone):
    """The walk looks for references twice, by the HDF5 datatype class and by h5py's numpy dtype metadata:
    either alone refuses every reference file of the corpus."""
    from tests.hostile_files import build, refused_corpus, write_victim

    victim = write_victim(tmp_path / "victim.h5")
    builder, message = refused_corpus(victim)[name]
    path = tmp_path / f"{name}.h5"
    build(path, builder, victim)
    off = "_check_dtype" if alone == "hdf5 class" else "_refuse_reference_class"
    monkeypatch.setattr(reader, off, lambda *_: None)
    with pytest.raises(FlightDataError, match=message):
        read_flight_header(path)


def test_names_that_are_not_utf8_are_left_out_with_a_note(tmp_path):
    """A root attribute or a parameter named in another encoding (h5py gives such names as bytes) is left out with a
    note; the file is read (it was refused whole as unreadable)."""
    path = tmp_path / "latin1.h5"
    with h5py.File(path, "w") as f:
        series = f.create_group("series")
        for raw in (b"Pitch", b"P\xe9tch"):
            group = h5py.Group(h5py.h5g.create(series.id, raw))
            group.create_dataset("data", data=np.linspace(0.0, 5.0, 32))
            group.attrs.update({"frequency": 8.0, "supf_offset": 0.0, "units": "deg"})
        f.attrs[b"caf\xe9"] = 1.0
        f.attrs["tailmark"] = "D-AGLA"
    header = read_flight_header(path)
    assert list(header.parameters) == ["Pitch"]
    assert header.attributes == {"tailmark": "D-AGLA"}
    assert any("P\ufffdtch" in note and "not UTF-8" in note for note in header.notes), header.notes
    assert any("caf\ufffd" in note and "not UTF-8" in note for note in header.notes), header.notes
    flight = reader.read_hdf5(path)
    assert list(flight.parameters) == ["Pitch"] and flight.attributes == {"tailmark": "D-AGLA"}
