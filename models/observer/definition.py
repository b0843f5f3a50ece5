"""Aircraft definition: what the observer needs to know about one aircraft type (versioned JSON).

``data/aircraft_definition.schema.json`` is the published JSON schema; ``data/narrowbody_v1.json``
the shipped narrow-body (``models.gear`` narrowbody_v1 and the ``models.synth`` sensor suite). The
gear model is referenced (a shipped ``models/gear/data`` file or a path relative to the definition)
or embedded; :meth:`AircraftDefinition.sha256` hashes the definition with the gear model resolved,
so the provenance covers every parameter. Positions in m in the gear definition's datum axes.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from models.gear.definition import DEFAULT_DEFINITION, GearDefinition, gear_definition_from_dict
from models.gear.result import MAIN_GEAR_POSITIONS
from models.observer.result import ObserverError

DATA_DIR = Path(__file__).parent / "data"
DEFAULT_AIRCRAFT = DATA_DIR / "narrowbody_v1.json"
SCHEMA_PATH = DATA_DIR / "aircraft_definition.schema.json"
FORMAT = "gearlife-aircraft-definition"
FORMAT_VERSION = 1


@dataclass(frozen=True)
class SquatSwitch:
    """Weight-on-wheels sensor: ground once the strut closes beyond ``threshold_stroke`` m, after ``delay`` s."""

    threshold_stroke: float
    delay: float


@dataclass(frozen=True)
class RadioAltimeter:
    """Antenna ``position`` (3,) m in datum axes; reads 0 with the extended main wheels just touching an even
    runway at ``zero_pitch`` rad, wings level."""

    position: np.ndarray
    zero_pitch: float


@dataclass(frozen=True)
class AircraftDefinition:
    """One aircraft type for the observer (see the module docstring); build with :func:`load_aircraft_definition`."""

    name: str
    version: str
    gear: GearDefinition
    default_cg_mac: float  # fraction of MAC, used when Center Of Gravity is not recorded
    imu_position: np.ndarray  # (3,) m, datum axes
    squat_switch: SquatSwitch
    weight_on_wheels: dict[str, str]  # main gear -> recorder parameter
    wheel_speeds: dict[str, tuple[str, ...]]  # main gear -> recorder parameters
    document: dict[str, Any]  # the JSON with the gear definition embedded (canonical form hashed)
    radio_altimeter: RadioAltimeter | None = None

    def sha256(self) -> str:
        """Hex SHA-256 of the canonical JSON (sorted keys, no whitespace, gear definition embedded)."""
        canonical = json.dumps(self.document, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
        return hashlib.sha256(canonical.encode()).hexdigest()


def _require(document: dict[str, Any], key: str, where: str) -> Any:
    if not isinstance(document, dict) or key not in document:
        raise ObserverError(f"aircraft definition: {where}{key!r} is missing")
    return document[key]


def _position(value: Any, where: str) -> np.ndarray:
    array = np.asarray(value, dtype=float) if isinstance(value, list) else np.empty(0)
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise ObserverError(f"aircraft definition: {where} must be 3 finite numbers (m)")
    return array


def _gear_document(spec: Any, base: Path) -> dict[str, Any]:
    """The gear-definition JSON object referenced or embedded by ``spec``."""
    if isinstance(spec, dict) and len(spec) == 1:
        kind, value = next(iter(spec.items()))
        if kind == "embedded" and isinstance(value, dict):
            return value
        if kind in ("shipped", "path") and isinstance(value, str):
            path = DEFAULT_DEFINITION.parent / value if kind == "shipped" else base / value
            try:
                return json.loads(path.read_text())
            except (OSError, ValueError):
                raise ObserverError(f"aircraft definition: gear definition {value!r} not found or not JSON") from None
    raise ObserverError(
        "aircraft definition: gear_definition must be {shipped: name}, {path: file} or {embedded: {...}}"
    )


def aircraft_definition_from_dict(document: dict[str, Any], base: Path = DATA_DIR) -> AircraftDefinition:
    """Parse a definition object; relative gear paths resolve against ``base``."""
    if _require(document, "format", "") != FORMAT or _require(document, "format_version", "") != FORMAT_VERSION:
        raise ObserverError(f"aircraft definition: format must be {FORMAT!r} version {FORMAT_VERSION}")
    gear_document = _gear_document(_require(document, "gear_definition", ""), base)
    try:
        gear = gear_definition_from_dict(gear_document)
    except (KeyError, TypeError, ValueError) as exc:
        raise ObserverError(f"aircraft definition: gear definition incomplete ({exc})") from None
    mass = _require(document, "mass_properties", "")
    radii = mass.get("radii_of_gyration", "gear_definition")
    if radii != "gear_definition":
        gear = dataclasses.replace(gear, radii_of_gyration=_position(radii, "mass_properties.radii_of_gyration"))
    sensors = _require(document, "sensors", "")
    switch = _require(sensors, "squat_switch", "sensors.")
    channels = _require(document, "channels", "")
    wow = _require(channels, "weight_on_wheels", "channels.")
    wheels = channels.get("wheel_speed", {})
    for position in MAIN_GEAR_POSITIONS:
        _require(wow, position, "channels.weight_on_wheels.")
    cg = float(_require(mass, "default_cg_mac", "mass_properties."))
    if not 0.0 <= cg <= 1.0:
        raise ObserverError("aircraft definition: mass_properties.default_cg_mac must be a fraction of MAC in [0, 1]")
    altimeter = sensors.get("radio_altimeter")
    radio_altimeter = (
        None
        if altimeter is None
        else RadioAltimeter(
            _position(_require(altimeter, "antenna_position", "sensors.radio_altimeter."), "antenna_position"),
            float(np.deg2rad(float(_require(altimeter, "zero_pitch_deg", "sensors.radio_altimeter.")))),
        )
    )
    resolved = {**document, "gear_definition": {"embedded": gear_document}}
    return AircraftDefinition(
        name=str(_require(document, "name", "")),
        version=str(_require(document, "version", "")),
        gear=gear,
        default_cg_mac=cg,
        imu_position=_position(_require(sensors, "imu_position", "sensors."), "sensors.imu_position"),
        squat_switch=SquatSwitch(
            float(_require(switch, "threshold_stroke", "sensors.squat_switch.")),
            float(_require(switch, "delay", "sensors.squat_switch.")),
        ),
        weight_on_wheels={p: str(wow[p]) for p in MAIN_GEAR_POSITIONS},
        wheel_speeds={p: tuple(str(n) for n in wheels.get(p, ())) for p in MAIN_GEAR_POSITIONS},
        document=resolved,
        radio_altimeter=radio_altimeter,
    )


def load_aircraft_definition(path: str | Path | None = None) -> AircraftDefinition:
    """Read an aircraft definition JSON (default: the shipped narrow-body, ``data/narrowbody_v1.json``)."""
    path = Path(path or DEFAULT_AIRCRAFT)
    try:
        document = json.loads(path.read_text())
    except (OSError, ValueError):
        raise ObserverError(f"aircraft definition {path.name}: not found or not JSON") from None
    return aircraft_definition_from_dict(document, path.parent)
