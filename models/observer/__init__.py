"""Model-based loads observer (paper sec. 4.1; method.md sec. 3): axle loads of each main gear from QAR data alone.

Public API (contract: ``observer-interface.md`` of the coordination notes)::

    from models.observer import observe, load_aircraft_definition
    loads = observe(flight, load_aircraft_definition())
    loads.landings[0].gears["MLG-L"].axle_load  # (n, 6) N, N m, gear axle frame

- :mod:`models.observer.definition`: :class:`AircraftDefinition` (versioned JSON, published schema).
- :mod:`models.observer.channels`: required/optional channels, rates, SI conversion, alignment in time.
- :mod:`models.observer.landings`: landing cycles from weight on wheels (bounces, touch-and-go).
- :mod:`models.observer.kinematics`: airframe motion from the record (attitude, rates, CG acceleration).
- :mod:`models.observer.simulation`: free phase until wheel spin-up, then prescribed airframe motion.
- :mod:`models.observer.uncertainty`: Monte Carlo over parameter uncertainty, P5/P50/P95 bands.
"""

from models.observer.definition import AircraftDefinition, aircraft_definition_from_dict, load_aircraft_definition
from models.observer.observation import observe
from models.observer.result import (
    OBSERVER_VERSION,
    GearLoads,
    ObservedLanding,
    ObservedLoads,
    ObserverError,
    ObserverOptions,
)
from models.observer.uncertainty import (
    Band,
    ParameterSample,
    UncertainLoads,
    UncertaintySpecification,
    band_coverage,
    damage_ratio_band,
    landing_damage,
    load_uncertainty_specification,
    observe_uncertainty,
    prediction_band,
)

__all__ = [
    "OBSERVER_VERSION",
    "AircraftDefinition",
    "Band",
    "GearLoads",
    "ObservedLanding",
    "ObservedLoads",
    "ObserverError",
    "ObserverOptions",
    "ParameterSample",
    "UncertainLoads",
    "UncertaintySpecification",
    "aircraft_definition_from_dict",
    "band_coverage",
    "damage_ratio_band",
    "landing_damage",
    "load_aircraft_definition",
    "load_uncertainty_specification",
    "observe",
    "observe_uncertainty",
    "prediction_band",
]
