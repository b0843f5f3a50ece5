"""Response bodies of the fatigue API: per component, per gear position, the fleet and FI history."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import BaseModel, Field

from app.uncertainty.schemas import FatigueBand
from app.vocabulary import GearPositionName


class Fatigue(BaseModel):
    """A component's fatigue and remaining life under the model version in force (paper eqs. 5-8).

    Null figures mean no landing has been counted yet (``flight_cycles`` 0) or, for the remaining
    figures, that they cannot be given (``remaining_reason``).
    """

    fatigue_index: float | None = Field(description="FI = SF · D_LG (eq. 6); 1 is the end of the fatigue life.")
    d_lg: float | None = Field(description="Gear damage D_LG (eq. 5): Miner sum at the governing hot spot and plane.")
    governing_hot_spot: str | None
    governing_plane_deg: float | None
    flight_cycles: int = Field(description="Landings counted (one flight cycle per landing).")
    scatter_factor: float | None = Field(description="SF of eq. 6.")
    damage_rate: float | None = Field(description="d of eq. 7: recent against lifetime damage per cycle.")
    remaining_useful_life: float | None = Field(description="RUL (eq. 7), fraction of the life.")
    remaining_flight_cycles: float | None = Field(description="Fatigue remaining flight cycles (eq. 8).")
    remaining_reason: str | None
    cycles_since_new: int | None = Field(description="Log-card CSN plus landings processed since its latest reading.")
    certified_life_remaining: int | None = Field(description="Life limit minus cycles since new.")
    remaining_cycles: float | None = Field(description="The lesser of the fatigue and the certified remaining cycles.")
    governing_limit: Literal["fatigue", "certified_life"] | None
    coverage: dict[str, Any] | None
    provenance: dict[str, Any] | None
    computed_at: datetime | None
    band: FatigueBand | None = Field(
        None,
        description="Monte Carlo P5/P50/P95 of D_LG, FI and remaining flight cycles over parameter uncertainty, "
        "with the share of counted landings it covers (null: bands off or none computed yet).",
    )


class Installation(BaseModel):
    aircraft_id: int
    registration: str
    position: GearPositionName


class ComponentFatigue(BaseModel):
    """A component (P/N + S/N), where it is fitted now and its fatigue."""

    component_id: int
    part_number: str
    serial_number: str
    life_limit_cycles: int
    installed: Installation | None
    fatigue: Fatigue


class GearFatigue(BaseModel):
    """A gear position of an aircraft, the component fitted there now (if any) and its fatigue."""

    aircraft_id: int
    registration: str
    aircraft_type: str
    position: GearPositionName
    component_id: int | None
    part_number: str | None
    serial_number: str | None
    life_limit_cycles: int | None
    fatigue: Fatigue | None
    hard_landings: int = Field(0, description="Counted landings of the fitted component flagged as hard landings.")


class FatigueHistoryPoint(BaseModel):
    """The assessment after one counted landing."""

    flight_cycles: int = Field(description="Landings counted up to and including this one.")
    touchdown_at: datetime
    flight_id: int
    aircraft_id: int
    position: GearPositionName
    fatigue_index: float
    d_lg: float
    damage_increment: float = Field(description="Rise of D_LG this landing caused.")
    hard_landing: bool = Field(False, description="The landing was flagged as a hard landing (see the flight).")
