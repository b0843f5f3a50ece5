"""Every ORM table of the service: import this module to have the complete ``Base.metadata``."""

from app.auth.tables import ApiKey, Operator
from app.db import Base
from app.fatigue.tables import ComponentFatigueState, DamageContribution, FatigueResult
from app.fleet.tables import Aircraft, Component, GearPosition, LogCardEntry
from app.flights.tables import Flight, FlightFile
from app.mappings.tables import ParameterMappingDocument
from app.processing.tables import (
    FlightObservation,
    ObservedGearLoads,
    ObservedLanding,
    ProcessingJob,
    WorkerHeartbeat,
)
from app.uncertainty.tables import ComponentBand, LandingBand

metadata = Base.metadata

__all__ = [
    "Aircraft",
    "ApiKey",
    "Component",
    "ComponentBand",
    "ComponentFatigueState",
    "DamageContribution",
    "FatigueResult",
    "Flight",
    "FlightFile",
    "GearPosition",
    "LandingBand",
    "LogCardEntry",
    "FlightObservation",
    "ObservedGearLoads",
    "ObservedLanding",
    "Operator",
    "ParameterMappingDocument",
    "ProcessingJob",
    "WorkerHeartbeat",
    "metadata",
]
