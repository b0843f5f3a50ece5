"""Hostile HDF5 files: refused by the reader before libhdf5 opens anything else, with gearlife's own message."""

from __future__ import annotations

from pathlib import Path

import pytest

from models.flight_data import FlightDataError, ReadLimits, read_flight_file, read_flight_header
from models.flight_data.summary import summarise_flight
from tests.hostile_files import accepted_corpus, build, refused_corpus, write_victim

REFUSED = sorted(refused_corpus(Path("victim.h5")))
ACCEPTED = sorted(accepted_corpus(Path("marker")))


@pytest.mark.parametrize("name", REFUSED)
@pytest.mark.parametrize("reader", [read_flight_file, read_flight_header])
def test_hostile_file_is_refused_without_following_it(tmp_path, name, reader):
    victim = write_victim(tmp_path / "victim.h5")
    builder, message = refused_corpus(victim)[name]
    path = tmp_path / f"{name}.h5"
    build(path, builder, victim)
    with pytest.raises(FlightDataError, match=message) as caught:
        flight = reader(path, limits=ReadLimits(max_samples=10_000_000))
        summarise_flight(flight if reader is read_flight_header else flight.header())
    text = str(caught.value)
    assert str(victim) not in text and "Victim" not in text and "nonexistent" not in text


def test_external_storage_gives_no_file_existence_oracle(tmp_path):
    victim = write_victim(tmp_path / "victim.h5")
    corpus = refused_corpus(victim)
    messages = []
    for name in ("external-raw-storage", "external-raw-storage-missing-file"):
        path = tmp_path / f"{name}.h5"
        build(path, corpus[name][0], victim)
        with pytest.raises(FlightDataError) as caught:
            read_flight_header(path)
        messages.append(str(caught.value))
    assert messages[0] == messages[1]


@pytest.mark.parametrize("name", ACCEPTED)
def test_hostile_root_attributes_are_bounded_or_left_out(tmp_path, name):
    marker = tmp_path / "unpickled"
    builder, check = accepted_corpus(marker)[name]
    path = tmp_path / f"{name}.h5"
    build(path, builder, tmp_path / "victim.h5")
    summary = summarise_flight(read_flight_header(path))
    assert summary.parameters == ["Pitch"]
    assert check(summary.file_attributes), summary.file_attributes
    assert len(str(summary.file_attributes)) < 300_000


def test_object_count_is_bounded(tmp_path):
    import h5py
    import numpy as np

    path = tmp_path / "many.h5"
    with h5py.File(path, "w") as f:
        for i in range(40):
            g = f.create_group(f"series/P{i}")
            g.create_dataset("data", data=np.zeros(4))
            g.attrs.update({"frequency": 1.0})
    assert len(read_flight_header(path).parameters) == 40
    with pytest.raises(FlightDataError, match="more than 50 HDF5 objects"):
        read_flight_header(path, limits=ReadLimits(max_objects=50))


def test_link_count_is_bounded_with_hard_links_to_one_object(tmp_path):
    """Links, not only objects, are bounded: many hard links to one dataset make one object."""
    import h5py
    import numpy as np

    path = tmp_path / "links.h5"
    with h5py.File(path, "w", libver="latest") as f:
        g = f.create_group("series/Pitch")
        g.create_dataset("data", data=np.zeros(4))
        g.attrs.update({"frequency": 1.0, "units": "deg"})
        aliases = f.create_group("aliases")
        for i in range(300):
            aliases[str(i)] = g["data"]
    assert list(read_flight_header(path).parameters) == ["Pitch"]
    with pytest.raises(FlightDataError, match="more than 200 HDF5 links"):
        read_flight_header(path, limits=ReadLimits(max_objects=50, max_links=200))


def test_variable_length_members_naming_one_heap_object_are_not_decoded(tmp_path):
    """A root attribute of a compound type whose 200 variable-length strings all name one 1 MB heap object (the
    file patched so): 200 MB once decoded from a 1 MB file. It is left out unread."""
    import struct
    import tracemalloc

    import h5py
    import numpy as np

    fields, big = 200, 1_000_003  # a length no other bytes of the file spell
    dtype = np.dtype([(f"f{i}", h5py.string_dtype()) for i in range(fields)])
    value = np.zeros((), dtype=dtype)
    value["f0"] = "B" * big
    for i in range(1, fields):
        value[f"f{i}"] = "a"
    path = tmp_path / "amplified.h5"
    with h5py.File(path, "w") as f:  # version 1 object headers: no checksum to mend after the patch
        g = f.create_group("series/Pitch")
        g.create_dataset("data", data=np.zeros(32))
        g.attrs.update({"frequency": 8.0, "units": "deg"})
        f.attrs.create("amplified", value, dtype=dtype)
    data = bytearray(path.read_bytes())
    first = data.find(struct.pack("<I", big))  # the first member's descriptor: length, then its heap object's id
    for i in range(1, fields):
        at = first + 16 * i
        assert data[at : at + 4] == struct.pack("<I", 1)
        data[at : at + 16] = data[first : first + 16]
    path.write_bytes(bytes(data))
    with h5py.File(path, "r") as f:  # the patch took: h5py decodes every member as the large string
        assert len(f.attrs["amplified"][f"f{fields - 1}"]) == big
    tracemalloc.start()
    try:
        header = read_flight_header(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20 * big, peak  # (200 MB before)
    assert list(header.parameters) == ["Pitch"] and "amplified" not in header.attributes
    assert any("amplified" in note and "variable-length members" in note for note in header.notes), header.notes
