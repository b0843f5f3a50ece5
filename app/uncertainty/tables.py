"""Monte Carlo bands: per landing and main gear the per-sample damage and peak loads, per component the band.

:class:`LandingBand` is unique per (landing, gear position, model version, band version): the samples of one
landing are stored once whatever the number of deliveries, and belong to the observation (so to one file
hash, observer version and aircraft definition) through the landing. :class:`ComponentBand` is a summary
kept equal to a pure function of the component's counted landings (its damage contributions) and their
landing bands, refreshed under the component's row lock (:func:`app.uncertainty.service.refresh_component_bands`).
"""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import JSON, ForeignKey, String, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column

from app.db import Base, UTCDateTime, utcnow


class LandingBand(Base):
    """One gear of one landing observed with ``samples`` parameter draws (common random numbers per
    ``band_version``: specification, sample count and seed).

    ``nominal_damage`` is the landing's damage counted alone with the nominal parameters, ``damage`` the same
    per sample (null: the sample could not be observed), ``peaks`` per load component the per-sample peak
    (N, N·m); ``peak_bands`` and ``damage_ratio_band`` their P5/P50/P95 (``{"p5", "p50", "p95"}``, the
    damage per sample over the nominal), kept so a read computes nothing.
    """

    __tablename__ = "landing_bands"
    __table_args__ = (UniqueConstraint("landing_id", "position", "model_version", "band_version"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    landing_id: Mapped[int] = mapped_column(ForeignKey("observed_landings.id", ondelete="CASCADE"))
    flight_id: Mapped[int] = mapped_column(ForeignKey("flights.id", ondelete="CASCADE"), index=True)
    position: Mapped[str] = mapped_column(String(8))
    model_version: Mapped[str] = mapped_column(String(128))
    band_version: Mapped[str] = mapped_column(String(128))
    samples: Mapped[int]
    failed_samples: Mapped[int]
    nominal_damage: Mapped[float]
    damage: Mapped[list[float | None]] = mapped_column(JSON)
    peaks: Mapped[dict[str, list[float | None]]] = mapped_column(JSON)
    peak_bands: Mapped[dict[str, dict[str, float | None]]] = mapped_column(JSON)
    damage_ratio_band: Mapped[dict[str, float | None]] = mapped_column(JSON)
    cpu_s: Mapped[float]
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow)


class ComponentBand(Base):
    """The damage band of a component under one model and band version.

    Per usable sample ``s`` the ratio ``q_s`` of the summed per-sample damage to the summed nominal damage
    over the ``landings_covered`` counted landings with a band (``damage_ratios``); ``ratio_p5``..``ratio_p95``
    their prediction band, which a read applies to the component's accumulated D_LG. ``landings_counted`` is
    the component's counted landings when it was refreshed; null ratios: no usable sample.
    """

    __tablename__ = "component_bands"
    __table_args__ = (UniqueConstraint("component_id", "model_version", "band_version"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    component_id: Mapped[int] = mapped_column(ForeignKey("components.id", ondelete="CASCADE"))
    model_version: Mapped[str] = mapped_column(String(128))
    band_version: Mapped[str] = mapped_column(String(128))
    samples: Mapped[int]
    landings_covered: Mapped[int]
    landings_counted: Mapped[int]
    damage_ratios: Mapped[list[float]] = mapped_column(JSON)
    ratio_p5: Mapped[float | None]
    ratio_p50: Mapped[float | None]
    ratio_p95: Mapped[float | None]
    nominal_coverage: Mapped[float]
    provenance: Mapped[dict[str, Any]] = mapped_column(JSON)
    updated_at: Mapped[datetime] = mapped_column(UTCDateTime, default=utcnow, onupdate=utcnow)
