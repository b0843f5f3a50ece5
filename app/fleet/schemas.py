"""Request and response bodies of the fleet API (aircraft, components, log card)."""

from __future__ import annotations

from datetime import datetime, timedelta
from typing import Annotated

from pydantic import AfterValidator, BaseModel, ConfigDict, Field

from app.db import utcnow
from app.fields import BodyId, Cycles, FreeText, Registration, SingleLine, UTCTimestamp
from app.vocabulary import GearPositionName, LogCardEvent

#: how far past the server clock a log-card event may be dated (client clocks run ahead)
CLOCK_SKEW = timedelta(minutes=5)


def _not_in_future(performed_at: datetime) -> datetime:
    if performed_at > utcnow() + CLOCK_SKEW:
        raise ValueError(f"the event lies in the future (more than {CLOCK_SKEW} past the server clock)")
    return performed_at


class _Input(BaseModel):
    model_config = ConfigDict(extra="forbid")


class _Output(BaseModel):
    model_config = ConfigDict(from_attributes=True)


class AircraftCreate(_Input):
    registration: Registration = Field(examples=["D-AGLA"])
    msn: Annotated[str, SingleLine(32, description="Manufacturer serial number.")] = Field(examples=["4711"])
    aircraft_type: Annotated[str, SingleLine(64)] = Field(examples=["A320-214"])


class GearPositionRead(_Output):
    id: int
    position: GearPositionName


class AircraftRead(_Output):
    id: int
    registration: str
    msn: str
    aircraft_type: str
    created_at: datetime
    gear_positions: list[GearPositionRead]


class RegistrationChangeCreate(_Input):
    registration: Registration = Field(examples=["D-AGLZ"], description="The registration from ``effective_at`` on.")
    effective_at: Annotated[UTCTimestamp, AfterValidator(_not_in_future)] = Field(
        description="When the new registration took effect (timezone required, not in the future, after the "
        "aircraft's previous change)."
    )


class RegistrationChangeRead(_Output):
    id: int
    aircraft_id: int
    previous_registration: str
    registration: str
    effective_at: datetime
    recorded_at: datetime


class FittedComponent(BaseModel):
    """The component in a gear position now, from the log card."""

    position: GearPositionName
    component_id: int
    installed_at: datetime
    install_entry_id: int


class AircraftDetail(AircraftRead):
    fitted: list[FittedComponent]


class ComponentCreate(_Input):
    part_number: Annotated[str, SingleLine(64)] = Field(examples=["D23189000-7"])
    serial_number: Annotated[str, SingleLine(64)] = Field(examples=["MAL1234"])
    description: Annotated[str, SingleLine(200, min_length=0)] = Field("", examples=["MLG shock strut"])
    life_limit_cycles: Cycles = Field(gt=0, description="Certified safe-life limit, flight cycles.")
    cycles_since_new_at_induction: Cycles = Field(
        0, description="CSN when the component entered this fleet, flight cycles."
    )
    gear_model: Annotated[str, SingleLine(64)] | None = Field(
        None, description="Reference of the gear model used for loads."
    )


class ComponentRead(_Output):
    id: int
    part_number: str
    serial_number: str
    description: str
    life_limit_cycles: int
    cycles_since_new_at_induction: int
    gear_model: str | None
    created_at: datetime


class LogCardEntryCreate(_Input):
    event: LogCardEvent
    aircraft_id: BodyId
    position: GearPositionName
    performed_at: Annotated[UTCTimestamp, AfterValidator(_not_in_future)] = Field(
        description="When the work was done (timezone required, not in the future)."
    )
    aircraft_cycles: Cycles = Field(description="Aircraft flight cycles at the event.")
    reason: Annotated[str, FreeText(2000)] = ""
    release_certificate: Annotated[str, SingleLine(100, min_length=0)] = Field("", examples=["EASA Form 1 #123456"])
    performed_by: Annotated[str, SingleLine(200, min_length=0)] = ""
    supersedes_id: BodyId | None = Field(None, description="Entry this one corrects; it then no longer counts.")


class LogCardEntryRead(_Output):
    id: int
    component_id: int
    event: LogCardEvent
    aircraft_id: int
    position: GearPositionName
    performed_at: datetime
    aircraft_cycles: int
    reason: str
    release_certificate: str
    performed_by: str
    supersedes_id: int | None
    superseded_by_id: int | None = None
    recorded_at: datetime


class Installation(BaseModel):
    """Where a component is fitted now."""

    aircraft_id: int
    position: GearPositionName
    installed_at: datetime
    install_entry_id: int


class LogCardRead(BaseModel):
    """A component's log card: every entry (corrections included) and the derived counters.

    ``cycles_since_new`` = CSN at induction + aircraft cycles accumulated while installed; for a
    component still fitted it counts up to the aircraft's latest cycle reading on any log card,
    taken at ``cycles_as_of``.
    """

    component: ComponentRead
    entries: list[LogCardEntryRead]
    current_installation: Installation | None
    cycles_since_new: int
    cycles_as_of: datetime | None
    remaining_cycles: int = Field(description="Life limit minus cycles since new (may be negative).")
