"""The engineering models the pipeline runs, built once per process, and their versions.

``model_version`` names everything a component's damage depends on besides its landings: the
observer version, the aircraft-definition hash and the fatigue model (hot spots, S-N basis and
form, mean-stress method, plane step). Damage rows are keyed by it, so a new version is a new,
separate accumulation (recomputed by the admin endpoint) and never mixes with the old one.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import tempfile
from dataclasses import dataclass
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from app.config import get_settings
from models.fatigue import FatigueModel, HotSpotSet

if TYPE_CHECKING:
    from models.observer import AircraftDefinition


@lru_cache
def fatigue_model() -> FatigueModel:
    """The fatigue model of a main-gear component (representative narrow-body hot spots, design S-N)."""
    return FatigueModel(HotSpotSet.load())


def aircraft_definition() -> AircraftDefinition:
    """The aircraft definition the observer uses: ``GEARLIFE_AIRCRAFT_DEFINITION``, else the shipped narrow-body."""
    return _aircraft_definition(get_settings().aircraft_definition)


@lru_cache
def _aircraft_definition(path: Path | None) -> AircraftDefinition:
    from models.observer import load_aircraft_definition

    return load_aircraft_definition(path)


def observer_version() -> str:
    from models.observer import OBSERVER_VERSION

    return OBSERVER_VERSION


@lru_cache
def fatigue_model_version() -> str:
    """``fatigue-<digest>`` of the hot-spot set and the model options."""
    model = fatigue_model()
    document = {
        "hot_spots": model.hot_spots.to_json(),
        "sn_basis": model.sn_basis,
        "sn_kind": model.sn_kind,
        "mean_stress_method": model.mean_stress_method,
        "compressive_mean": model.compressive_mean,
        "plane_step_deg": model.plane_step_deg,
    }
    digest = hashlib.sha256(json.dumps(document, sort_keys=True).encode()).hexdigest()
    return f"fatigue-{digest[:12]}"


@dataclass(frozen=True)
class Versions:
    """What a result was computed with (stored as provenance)."""

    observer_version: str
    aircraft_sha256: str
    fatigue_model_version: str
    code_version: str

    @property
    def model_version(self) -> str:
        """The key of a component's accumulation: observer, aircraft definition and fatigue model."""
        return f"{self.observer_version}+{self.aircraft_sha256[:12]}+{self.fatigue_model_version}"

    def as_json(self) -> dict[str, Any]:
        return {
            "observer_version": self.observer_version,
            "aircraft_sha256": self.aircraft_sha256,
            "fatigue_model_version": self.fatigue_model_version,
            "code_version": self.code_version,
            "model_version": self.model_version,
        }


def code_version() -> str:
    """Installed gearlife version."""
    try:
        return metadata.version("gearlife")
    except metadata.PackageNotFoundError:
        return "unknown"


def current_versions() -> Versions:
    """The versions in force in this process (the aircraft definition as the settings name it)."""
    return _versions(get_settings().aircraft_definition)


@lru_cache
def _versions(aircraft_path: Path | None) -> Versions:
    definition = _aircraft_definition(aircraft_path).sha256()
    return Versions(observer_version(), definition, fatigue_model_version(), code_version())


# ---------------------------------------------------------------- observed-load files


def save_loads(storage_dir: Path, operator_id: int, loads: np.ndarray) -> tuple[str, str]:
    """Store a float64 array (axle loads (n, 6), or their sample times (n,)) content-addressed under
    ``observed/``; returns (relative path, sha256)."""
    buffer = io.BytesIO()
    np.save(buffer, np.ascontiguousarray(loads, dtype=np.float64), allow_pickle=False)
    content = buffer.getvalue()
    sha256 = hashlib.sha256(content).hexdigest()
    relative = f"observed/{operator_id}/{sha256[:2]}/{sha256}.npy"
    target = storage_dir / relative
    if not target.exists():
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, partial = tempfile.mkstemp(dir=target.parent, suffix=".part")
        with os.fdopen(fd, "wb") as out:
            out.write(content)
        os.replace(partial, target)
    return relative, sha256


def read_loads(storage_dir: Path, relative: str) -> np.ndarray:
    """An array written by :func:`save_loads`."""
    return np.load(storage_dir / relative, allow_pickle=False)
