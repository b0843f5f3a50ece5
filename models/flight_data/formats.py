"""QAR file formats: detection, gzip, and one entry point for every reader.

Formats: HDF5 in the FlightDataAccessor layout (:mod:`models.flight_data.hdf5`), CSV (gearlife's
dialect and FDM exports) and Parquet (:mod:`models.flight_data.tabular`), HDF5 and CSV also
gzip-compressed. The header readers check everything the worker will use (structure, timing,
units, states) in memory bounded independently of the file's size.
"""

from __future__ import annotations

import gzip
import tempfile
import zlib
from collections.abc import Collection, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Literal

from models.flight_data.container import FlightData, FlightHeader
from models.flight_data.errors import FlightDataError, UnknownFormatError
from models.flight_data.hdf5 import read_hdf5, read_hdf5_header
from models.flight_data.limits import ReadLimits
from models.flight_data.mapping import BUILTIN, ParameterMapping
from models.flight_data.parameters import standard_name
from models.flight_data.tabular import (
    CSV_MAGIC,
    PARQUET_MAGIC,
    is_export_csv,
    read_csv,
    read_csv_header,
    read_parquet,
    read_parquet_header,
)

FileFormat = Literal["hdf5", "csv", "parquet", "hdf5.gz", "csv.gz"]

HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
GZIP_SIGNATURE = b"\x1f\x8b"
_GZIP_BLOCK = 1 << 20
_GZIP_ERRORS = (OSError, EOFError, zlib.error)


def detect_format(head: bytes, mapping: ParameterMapping = BUILTIN) -> Literal["hdf5", "csv", "parquet", "gzip"]:
    """Format of a file from its first bytes (at least 64 recommended); ``"gzip"`` for a compressed file."""
    if head.startswith(HDF5_SIGNATURE):
        return "hdf5"
    if head.startswith(PARQUET_MAGIC):
        return "parquet"
    if head.lstrip(b"\xef\xbb\xbf").startswith(CSV_MAGIC.encode()) or is_export_csv(head, mapping):
        return "csv"
    if head.startswith(GZIP_SIGNATURE):
        return "gzip"
    raise UnknownFormatError(
        "unknown flight-data format: expected HDF5 (FlightDataAccessor layout), Parquet, CSV starting with "
        f"{CSV_MAGIC!r} or with a time column ('Time [s]'), HDF5 or CSV gzip-compressed (.hdf5.gz)"
    )


def detect_file_format(path: str | Path, mapping: ParameterMapping = BUILTIN) -> FileFormat:
    """Format of the file at ``path`` from its first bytes (of the decompressed content for gzip)."""
    try:
        with Path(path).open("rb") as fh:
            head = fh.read(64)
    except OSError:
        raise FlightDataError("flight file not found or unreadable") from None
    outer = detect_format(head, mapping)
    if outer != "gzip":
        return outer
    try:
        with gzip.open(path, "rb") as fh:
            inner = detect_format(fh.read(64), mapping)
    except _GZIP_ERRORS:
        raise FlightDataError("unreadable gzip file (corrupt or truncated)") from None
    if inner in ("gzip", "parquet"):
        raise UnknownFormatError(f"{inner} inside gzip is not read (Parquet compresses its own columns)")
    return "hdf5.gz" if inner == "hdf5" else "csv.gz"


@contextmanager
def decompressed(
    path: str | Path, limits: ReadLimits, mapping: ParameterMapping = BUILTIN
) -> Iterator[tuple[Path, FileFormat]]:
    """The file as its reader needs it, with its format: a gzip file is decompressed block by block
    into a temporary file next to it (removed on exit), at most ``limits.max_decompressed_bytes``."""
    path = Path(path)
    file_format = detect_file_format(path, mapping)
    if not file_format.endswith(".gz"):
        yield path, file_format
        return
    with tempfile.TemporaryDirectory(dir=path.parent, prefix=".gunzip-") as scratch:
        plain = Path(scratch) / "flight"
        written = 0
        try:
            with gzip.open(path, "rb") as source, plain.open("wb") as out:
                while block := source.read(_GZIP_BLOCK):
                    written += len(block)
                    if written > limits.max_decompressed_bytes:
                        raise FlightDataError(
                            f"gzip file expands to more than the limit of {limits.max_decompressed_bytes} bytes"
                        )
                    out.write(block)
        except _GZIP_ERRORS:
            raise FlightDataError("unreadable gzip file (corrupt or truncated)") from None
        yield plain, "hdf5" if file_format == "hdf5.gz" else "csv"


def read_flight_file(
    path: str | Path,
    max_samples: int | None = None,
    *,
    limits: ReadLimits | None = None,
    mapping: ParameterMapping = BUILTIN,
    parameters: Collection[str] | None = None,
    structure_checked: bool = False,
) -> FlightData:
    """Read a QAR file of any supported format (``max_samples`` or ``limits`` bound what is decoded),
    parameter names, units and states resolved by ``mapping`` (the operator's). With ``parameters``
    (standard names or aliases) only those are kept, e.g. the observer's channels of a full FDA file;
    the others are still checked as the header reader checks them. ``structure_checked``: the file
    already passed :func:`read_flight_header` (an accepted upload, under the rules of
    :data:`~models.flight_data.hdf5.STRUCTURE_CHECK_VERSION`), so an HDF5 file's object walk
    (:func:`~models.flight_data.hdf5.check_structure`) is not repeated; sizes are still checked."""
    limits = limits or ReadLimits(max_samples=max_samples)
    only = None if parameters is None else frozenset(standard_name(p) for p in parameters)
    with decompressed(path, limits, mapping) as (plain, file_format):
        if file_format == "hdf5":
            return read_hdf5(plain, limits=limits, mapping=mapping, only=only, structure_checked=structure_checked)
        if file_format == "parquet":
            return read_parquet(plain, limits, mapping, only)
        return read_csv(plain, mapping, limits, only)


def read_flight_header(
    path: str | Path,
    max_samples: int | None = None,
    *,
    limits: ReadLimits | None = None,
    mapping: ParameterMapping = BUILTIN,
) -> FlightHeader:
    """Header of a QAR file of any supported format, every sample checked readable, none kept
    (memory bounded independently of the file's size)."""
    limits = limits or ReadLimits(max_samples=max_samples)
    with decompressed(path, limits, mapping) as (plain, file_format):
        if file_format == "hdf5":
            return read_hdf5_header(plain, limits=limits, mapping=mapping)
        if file_format == "parquet":
            return read_parquet_header(plain, limits, mapping)
        return read_csv_header(plain, mapping, limits)
