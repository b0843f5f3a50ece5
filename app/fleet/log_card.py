"""Log-card rules as pure functions over effective (not superseded) entries.

A component alternates install → remove, each removal from where it was installed, later in
time and at no fewer aircraft cycles; at one gear position stints never overlap (a removal and
the next installation may share an instant); an aircraft's cycle readings never decrease in time.
Cycles since new = CSN at induction + aircraft cycles accumulated while installed.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from datetime import datetime
from itertools import groupby
from typing import Generic, Protocol, TypeVar

from app.vocabulary import LogCardEvent


class LogCardRuleViolation(ValueError):
    """An entry would break a log-card rule; the message says which and where."""


class Event(Protocol):
    """The fields the rules read from a log-card entry."""

    id: int
    component_id: int
    event: str
    aircraft_id: int
    gear_position_id: int
    performed_at: datetime
    aircraft_cycles: int


E = TypeVar("E", bound=Event)
#: what a stint holds; unbound, as with the ``Event`` bound mypy refused ``Stint[LogCardEntry]`` in annotations
Entry = TypeVar("Entry")


@dataclass(frozen=True)
class Stint(Generic[Entry]):
    """A component's time at one gear position: its installation and removal (None while fitted)."""

    install: Entry
    removal: Entry | None


def _chronological(events: Iterable[E]) -> list[E]:
    """``events`` by time; two of one component at the same instant break the rules (no order between them)."""
    ordered = sorted(events, key=lambda e: e.performed_at)
    for earlier, later in zip(ordered, ordered[1:]):
        if later.performed_at == earlier.performed_at:
            at = later.performed_at.isoformat()
            raise LogCardRuleViolation(f"two entries of the component at the same time ({at})")
    return ordered


def component_stints(events: Iterable[E]) -> list[Stint[E]]:
    """A component's stints from its effective entries; raises :class:`LogCardRuleViolation`."""
    stints: list[Stint[E]] = []
    installed: E | None = None
    for e in _chronological(events):
        if e.event == LogCardEvent.INSTALL:
            if installed is not None:
                raise LogCardRuleViolation(
                    f"installation at {e.performed_at.isoformat()} while still installed since "
                    f"{installed.performed_at.isoformat()} (aircraft {installed.aircraft_id}); remove it first"
                )
            installed = e
        else:
            if installed is None:
                raise LogCardRuleViolation(f"removal at {e.performed_at.isoformat()} without a preceding installation")
            if (e.aircraft_id, e.gear_position_id) != (installed.aircraft_id, installed.gear_position_id):
                raise LogCardRuleViolation(
                    f"removal at {e.performed_at.isoformat()} from a position other than the one installed at"
                )
            if e.aircraft_cycles < installed.aircraft_cycles:
                raise LogCardRuleViolation(
                    f"removal at {e.aircraft_cycles} aircraft cycles, "
                    f"fewer than at installation ({installed.aircraft_cycles})"
                )
            stints.append(Stint(installed, e))
            installed = None
    if installed is not None:
        stints.append(Stint(installed, None))
    return stints


def check_position_free(events_at_position: Iterable[Event]) -> None:
    """One gear position holds at most one component at a time (entries of every component there)."""
    by_component = groupby(sorted(events_at_position, key=lambda e: e.component_id), key=lambda e: e.component_id)
    stints = sorted(
        (s for _, events in by_component for s in component_stints(events)), key=lambda s: s.install.performed_at
    )
    for earlier, later in zip(stints, stints[1:]):
        if earlier.removal is None or earlier.removal.performed_at > later.install.performed_at:
            raise LogCardRuleViolation(
                f"position occupied by component {earlier.install.component_id} "
                f"(installed {earlier.install.performed_at.isoformat()}) when component "
                f"{later.install.component_id} is installed at {later.install.performed_at.isoformat()}"
            )


def check_aircraft_cycles(events_on_aircraft: Iterable[Event]) -> None:
    """An aircraft's cycle readings (every entry on it) never decrease with time."""
    readings = sorted((e.performed_at, e.aircraft_cycles) for e in events_on_aircraft)
    for (t0, n0), (t1, n1) in zip(readings, readings[1:]):
        if n1 < n0 or (t1 == t0 and n1 != n0):
            raise LogCardRuleViolation(f"aircraft cycles go from {n0} at {t0.isoformat()} to {n1} at {t1.isoformat()}")


@dataclass(frozen=True)
class CycleCount:
    """Cycles since new and the time of the latest reading it includes (None if never installed)."""

    cycles_since_new: int
    as_of: datetime | None


def cycles_since_new(
    csn_at_induction: int, stints: Sequence[Stint[E]], latest_reading: tuple[datetime, int] | None = None
) -> CycleCount:
    """CSN at induction plus aircraft cycles accumulated over every stint.

    ``latest_reading`` (time, aircraft cycles) is the aircraft's latest known reading, used to
    count an open (still fitted) stint; without one the open stint counts nothing yet.
    """
    total, as_of = csn_at_induction, None
    for stint in stints:
        end = stint.removal
        if end is not None:
            total += end.aircraft_cycles - stint.install.aircraft_cycles
            as_of = end.performed_at
        elif latest_reading is not None and latest_reading[0] >= stint.install.performed_at:
            total += latest_reading[1] - stint.install.aircraft_cycles
            as_of = latest_reading[0]
        else:
            as_of = stint.install.performed_at
    return CycleCount(total, as_of)
