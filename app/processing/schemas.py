"""Response bodies of the processing API: a flight's observation, landings and damage; jobs."""

from __future__ import annotations

from datetime import datetime
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from app.uncertainty.schemas import GearLandingBand
from app.vocabulary import GearPositionName, JobStatus


class GearLanding(BaseModel):
    """One main gear in one landing: observed peaks and the damage it added to the component fitted there."""

    position: Literal[GearPositionName.MLG_L, GearPositionName.MLG_R]
    peaks: dict[str, dict[str, float]] = Field(description="Per load component: signed peak (N, N·m) and time (s).")
    n_samples: int
    component_id: int | None = Field(description="Component the log card had fitted at touchdown (null: none).")
    damage_increment: float | None = Field(description="Rise of the component's D_LG from this landing.")
    fatigue_index_after: float | None
    band: GearLandingBand | None = Field(
        None, description="Monte Carlo load and damage band of this gear (null: bands off or not computed yet)."
    )


class LandingRead(BaseModel):
    landing_index: int
    touchdown_at: datetime
    touchdown_time_s: float = Field(description="s from the start of the recording.")
    bounced: bool
    sink_speed: float = Field(description="m/s at touchdown.")
    normal_load_factor: float = Field(description="Peak normal acceleration around touchdown, g.")
    gross_weight: float = Field(description="kg.")
    hard_landing: bool
    hard_landing_checks: list[dict[str, Any]] = Field(description="Each criterion: value, threshold, unit, exceeded.")
    gears: list[GearLanding]


class FlightProcessing(BaseModel):
    """What the pipeline made of a flight under the model version in force (null parts: not yet)."""

    observer_version: str
    aircraft_sha256: str
    file_sha256: str
    channels_used: list[str]
    quality: dict[str, Any]
    landings: list[LandingRead]


class JobRead(BaseModel):
    model_config = ConfigDict(from_attributes=True)

    id: int
    kind: str
    status: JobStatus
    flight_id: int | None
    component_id: int | None
    attempts: int
    error: str | None
    result: dict[str, Any] | None
    created_at: datetime
    started_at: datetime | None
    finished_at: datetime | None


class JobAccepted(BaseModel):
    job: JobRead
    status_url: str
    flights_requeued: int = Field(0, description="Flights queued again to be observed under the versions in force.")


class GearLoadSeries(BaseModel):
    """The observed axle loads of one main gear over one landing (x forward, y left, z up)."""

    position: Literal[GearPositionName.MLG_L, GearPositionName.MLG_R]
    time_s: list[float] = Field(description="s from the start of the recording, one entry per sample.")
    Fx: list[float] = Field(description="N")
    Fy: list[float] = Field(description="N")
    Fz: list[float] = Field(description="N")
    Mx: list[float] = Field(description="N·m")
    My: list[float] = Field(description="N·m")
    Mz: list[float] = Field(description="N·m")


class LandingLoads(BaseModel):
    """The loads observer's axle-load time series of one landing, per main gear."""

    flight_id: int
    landing_index: int
    touchdown_time_s: float
    gears: list[GearLoadSeries]
