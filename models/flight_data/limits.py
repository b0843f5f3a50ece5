"""Bounds on what a flight-data file may hold, checked before its samples are decoded.

One :class:`ReadLimits` is used by the upload check and by the worker's reader, so a file the
upload accepted never fails later on a value the worker uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from models.flight_data.errors import FlightDataError

#: slowest and fastest sample rate a recorder parameter may have, Hz (FDA superframe parameters: 1/64 Hz)
MIN_FREQUENCY = 1.0 / 4096.0
MAX_FREQUENCY = 100_000.0
#: longest record a file may span (offset + samples / rate, and the root ``duration``), s
MAX_RECORD_SECONDS = 7 * 24 * 3600.0


@dataclass(frozen=True)
class ReadLimits:
    """Structural bounds of a flight-data file (HDF5 objects, attributes, chunks, decompression)."""

    #: samples over all parameters once decoded (``GEARLIFE_MAX_FLIGHT_SAMPLES``); ``None`` = unbounded
    max_samples: int | None = None
    #: bytes a gzip-compressed upload may expand to
    max_decompressed_bytes: int = 1 << 30
    #: HDF5 groups + datasets + named datatypes reachable from the root
    max_objects: int = 50_000
    #: HDF5 links listed by the structure walk, all groups together (hard links to one object count each time: the
    #: object bound alone let a file of 8 million links to one dataset be listed whole, 1 GB of names and ~90 s)
    max_links: int = 100_000
    #: HDF5 group nesting below the root (FDA layout: /series/<Name>/data is 3)
    max_depth: int = 8
    #: attributes on one HDF5 object
    max_attributes: int = 256
    #: bytes of one attribute that is read (root attributes beyond are left out with a note)
    max_attribute_bytes: int = 64 * 1024
    #: bytes of one HDF5 chunk once decompressed (a chunk is decoded whole)
    max_chunk_bytes: int = 16 * 1024 * 1024

    def check_samples(self, total_samples: int) -> None:
        """Refuse more decoded samples than ``max_samples``."""
        if self.max_samples is not None and total_samples > self.max_samples:
            raise FlightDataError(f"{total_samples} samples in all exceed the limit of {self.max_samples}")


def check_timing(name: str, frequency: float, offset: float, samples: int) -> None:
    """Refuse a parameter whose rate (Hz), offset (s) or span (s) is not a plausible recorder value.

    Rates between ``MIN_FREQUENCY`` and ``MAX_FREQUENCY`` (denormal or huge rates would make
    durations overflow), finite offsets and a span ``offset + samples / frequency`` within
    ``MAX_RECORD_SECONDS``.
    """
    if not (math.isfinite(frequency) and MIN_FREQUENCY <= frequency <= MAX_FREQUENCY):
        raise FlightDataError(
            f"parameter {name!r}: frequency must be {MIN_FREQUENCY:g}..{MAX_FREQUENCY:g} Hz, got {frequency!r}"
        )
    if not (math.isfinite(offset) and abs(offset) <= MAX_RECORD_SECONDS):
        raise FlightDataError(f"parameter {name!r}: offset must be finite, within {MAX_RECORD_SECONDS:g} s")
    if abs(offset) + samples / frequency > MAX_RECORD_SECONDS:
        raise FlightDataError(f"parameter {name!r}: the record spans more than {MAX_RECORD_SECONDS:g} s")


def check_duration(duration: float) -> float:
    """A file's stated duration, s, if it is a plausible record length."""
    if not (math.isfinite(duration) and 0.0 < duration <= MAX_RECORD_SECONDS):
        raise FlightDataError(f"file attribute 'duration' must be 0..{MAX_RECORD_SECONDS:g} s, got {duration!r}")
    return duration
