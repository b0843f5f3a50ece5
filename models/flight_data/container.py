"""In-memory flight data: recorded parameters at their own rates, as a QAR file holds them."""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

import numpy as np

from models.flight_data.attributes import recorded_start
from models.flight_data.errors import FlightDataError
from models.flight_data.limits import check_timing
from models.flight_data.parameters import (
    ON_GROUND_PARAMETERS,
    check_units,
    on_ground_states,
    standard_name,
    to_si_factor,
)


@dataclass(frozen=True)
class Parameter:
    """One recorded parameter.

    ``data`` holds the samples in ``units``; sample ``k`` is at ``offset + k / frequency`` seconds
    from the start of the file. ``mask`` marks invalid samples (True = invalid), as in
    FlightDataAccessor's masked arrays. ``values_mapping`` names the states of a discrete or
    multistate parameter (raw value -> state, FDA's ``MappedArray``); ``data_type`` and ``lfl``
    are FDA's (the recorder's data type, and whether the parameter was recorded or derived).
    """

    name: str
    data: np.ndarray
    frequency: float
    offset: float = 0.0
    units: str = ""
    mask: np.ndarray | None = None
    values_mapping: dict[int, str] | None = None
    data_type: str = ""
    lfl: bool = True

    def __post_init__(self) -> None:
        data = np.asarray(self.data, dtype=np.float64)
        if data.ndim != 1:
            raise FlightDataError(f"parameter {self.name!r}: data must be 1-D, got shape {data.shape}")
        check_timing(self.name, self.frequency, self.offset, data.size)
        object.__setattr__(self, "data", data)
        if self.mask is not None:
            mask = np.asarray(self.mask, dtype=bool)
            if mask.shape != data.shape:
                raise FlightDataError(f"parameter {self.name!r}: mask shape {mask.shape} != data shape {data.shape}")
            object.__setattr__(self, "mask", mask)

    @property
    def time(self) -> np.ndarray:
        """Sample times, s from file start."""
        return self.offset + np.arange(self.data.size) / self.frequency

    @property
    def duration(self) -> float:
        """Time span covered by the samples, s (one sample period per sample)."""
        return self.data.size / self.frequency

    def si(self) -> np.ndarray:
        """Samples converted to SI units (masked samples become NaN).

        A weight-on-wheels parameter with a ``values_mapping`` reads 1.0 on ground and 0.0 in the air
        whatever its raw encoding (e.g. an inverted squat switch), NaN for a raw value not mapped."""
        if self.values_mapping is not None and self.name in ON_GROUND_PARAMETERS:
            states = on_ground_states(self.name, self.values_mapping)
            values = np.full(self.data.shape, np.nan)
            for raw, ground in states.items():
                values[self.data == raw] = float(ground)
        else:
            values = self.data * to_si_factor(self.units)
        if self.mask is not None and self.mask.any():
            values = values.copy()
            values[self.mask] = np.nan
        return values


@dataclass(frozen=True)
class ParameterHeader:
    """What a file says about one parameter without its samples: rate (Hz), offset (s), units, sample count."""

    name: str
    frequency: float
    offset: float
    units: str
    samples: int
    values_mapping: dict[int, str] | None = None

    def __post_init__(self) -> None:
        check_timing(self.name, self.frequency, self.offset, self.samples)
        check_units(self.name, self.units)
        if self.values_mapping is not None and self.name in ON_GROUND_PARAMETERS:
            on_ground_states(self.name, self.values_mapping)

    @property
    def duration(self) -> float:
        """Time span covered by the samples, s."""
        return self.samples / self.frequency


@dataclass
class FlightHeader:
    """A flight file's parameters and attributes, without the samples (cheap to read, bounded memory).

    ``stated_duration`` is the file's own ``duration`` attribute (s), ``notes`` say what a reader
    left out (text parameters, attributes that are not plain data).
    """

    parameters: dict[str, ParameterHeader] = field(default_factory=dict)
    attributes: dict[str, Any] = field(default_factory=dict)
    stated_duration: float | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def duration(self) -> float:
        """The stated duration, else the longest parameter time span including its offset, s."""
        if self.stated_duration is not None:
            return self.stated_duration
        return max((p.offset + p.duration for p in self.parameters.values()), default=0.0)

    @property
    def recorded_start(self) -> datetime | None:
        """Recording start (UTC) from the attributes (``FlightDataError`` if present but not a valid time)."""
        return recorded_start(self.attributes)

    @property
    def total_samples(self) -> int:
        """Samples over all parameters (what a full read decodes)."""
        return sum(p.samples for p in self.parameters.values())


@dataclass
class FlightData:
    """A flight's recorded parameters plus file-level attributes (tail mark, start time, source...).

    ``stated_duration`` (s) and ``notes`` as in :class:`FlightHeader`; ``recorded``, when a reader
    kept only some parameters' samples (``parameters=``), the headers of every parameter of the file.
    """

    parameters: dict[str, Parameter] = field(default_factory=dict)
    attributes: dict[str, Any] = field(default_factory=dict)
    stated_duration: float | None = None
    notes: list[str] = field(default_factory=list)
    recorded: dict[str, ParameterHeader] | None = None

    def add(self, parameter: Parameter) -> None:
        """Add a parameter; a second parameter of the same name is an error (a file must not repeat one)."""
        if parameter.name in self.parameters:
            raise FlightDataError(f"parameter {parameter.name!r} recorded twice")
        self.parameters[parameter.name] = parameter

    def header(self) -> FlightHeader:
        """The rates, offsets, units and sample counts of every parameter of the file, and the attributes."""
        return FlightHeader(
            parameters=dict(self.recorded)
            if self.recorded is not None
            else {
                p.name: ParameterHeader(p.name, p.frequency, p.offset, p.units, p.data.size, p.values_mapping)
                for p in self.parameters.values()
            },
            attributes=dict(self.attributes),
            stated_duration=self.stated_duration,
            notes=list(self.notes),
        )

    def __getitem__(self, name: str) -> Parameter:
        """The parameter recorded under ``name`` or, for an alias (``Yaw Rate``), under its standard name."""
        try:
            return self.parameters[name if name in self.parameters else standard_name(name)]
        except KeyError:
            raise FlightDataError(f"parameter {name!r} not recorded; have {sorted(self.parameters)}") from None

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and (name in self.parameters or standard_name(name) in self.parameters)

    @property
    def duration(self) -> float:
        """The stated duration, else the longest parameter time span including its offset, s."""
        if self.stated_duration is not None:
            return self.stated_duration
        return max((p.offset + p.duration for p in self.parameters.values()), default=0.0)
