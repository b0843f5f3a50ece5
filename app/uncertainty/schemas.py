"""Response parts of the Monte Carlo bands: per component (fatigue views) and per landing gear (flight view)."""

from __future__ import annotations

from pydantic import BaseModel, Field


class Band(BaseModel):
    """P5, P50 (median) and P95 over the parameter samples (distribution-free prediction band: the order
    statistics that hold a further draw with probability ``nominal_coverage``); null: not available."""

    p5: float | None
    p50: float | None
    p95: float | None


class BandBasis(BaseModel):
    samples: int = Field(description="Usable parameter samples the band is taken over.")
    nominal_coverage: float = Field(
        description="Probability that the P5-P95 band holds a further draw, (n+1-2k)/(n+1)."
    )
    band_version: str = Field(description="Uncertainty specification, sample count and seed of the draws.")
    model_version: str


class FatigueBand(BandBasis):
    """The component's accumulated damage with the parameter uncertainty: per sample the ratio of its summed
    damage to the summed nominal damage over the covered landings, applied to the accumulated D_LG."""

    d_lg: Band
    fatigue_index: Band
    remaining_flight_cycles: Band = Field(description="Eq. 8 at each D_LG bound (P5 from the P95 damage).")
    damage_ratio: Band = Field(description="Damage with the drawn parameters over the nominal damage.")
    landings_covered: int = Field(description="Counted landings whose band is computed.")
    landings_counted: int = Field(description="Landings counted on the component.")
    coverage: float = Field(description="landings_covered / landings_counted.")
    fatigue_index_with_imputed: Band | None = Field(
        None,
        description="SF (D_LG bound + the imputed damage of the cycles without flight data: a conservative constant, "
        "not sampled); null while the imputed damage is unknown.",
    )
    remaining_flight_cycles_with_imputed: Band | None = Field(
        None, description="Eq. 8 at each whole-life damage bound over the flight cycles incl. those without data."
    )


class GearLandingBand(BandBasis):
    """One gear of one landing observed with every parameter sample."""

    failed_samples: int
    peaks: dict[str, Band] = Field(description="Per load component, the peak of the nominal peak's sign (N, N·m).")
    damage: Band = Field(description="The landing's damage counted alone (fresh streaming state).")
    damage_ratio: Band = Field(description="Damage with the drawn parameters over the nominal, landing alone.")
    damage_increment: Band | None = Field(description="The counted increment scaled by the damage ratio.")
