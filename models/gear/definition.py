"""Gear-definition data: the versioned JSON file behind the base model, as typed records.

Geometry is given relative to a fixed airframe *datum* (the LEMAC point on the fuselage
centreline, body axes x forward, y left, z up), so sensors placed relative to the datum move
correctly when the CG moves. All values SI. The schema (v1 keys and the optional v2 keys: strut
laws, flexibility tables, independent left/right main gears, 1-4 wheels) is documented in
``models/gear/data/SCHEMA.md``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
import numpy.typing as npt

from models.flight_data.parameters import G0

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

DEFAULT_DEFINITION = Path(__file__).parent / "data" / "narrowbody_v1.json"
#: a 5 x 5 matrix per table stroke station, as read from the JSON (nested tuples)
StationTables = tuple[tuple[tuple[float, ...], ...], ...]
Record = TypeVar("Record", bound="DataclassInstance")


@dataclass(frozen=True)
class ShockAbsorberParameters:
    """Shock absorber (eq. 9): spring, damping, bearing friction, end stops.

    ``model`` ``"physical"``: polytropic gas spring and orifices (the gas and oil fields). ``"tabulated"``
    (supplier drop-test data, flight simulators): spring force vs stroke table (or a linear spring
    ``spring_preload + spring_stiffness s``) and damping ``c(s) v`` (``damping_law`` ``"linear"``) or
    ``c(s) v |v|`` (``"square"``) with separate compression and rebound coefficient tables against stroke.
    """

    stroke: float  # m, full closure
    bearing_friction: float
    bearing_separation_extended: float  # m
    sliding_length_extended: float  # m
    friction_velocity_scale: float  # m/s
    stop_stiffness: float  # N/m
    stop_damping: float  # N s/m
    model: str = "physical"
    # physical
    piston_area: float | None = None  # m^2
    gas_pressure_extended: float | None = None  # Pa, absolute, at reference_temperature
    gas_volume_extended: float | None = None  # m^3
    polytropic_exponent: float | None = None
    reference_temperature: float | None = None  # K
    atmospheric_pressure: float | None = None  # Pa
    oil_density: float | None = None  # kg/m^3
    hydraulic_area: float | None = None  # m^2
    discharge_coefficient: float | None = None
    orifice_stroke: tuple[float, ...] = ()  # m
    compression_orifice_area: tuple[float, ...] = ()  # m^2
    recoil_orifice_area: tuple[float, ...] = ()  # m^2
    # tabulated
    spring_table_stroke: tuple[float, ...] = ()  # m
    spring_table_force: tuple[float, ...] = ()  # N
    spring_preload: float | None = None  # N, linear spring (no table)
    spring_stiffness: float | None = None  # N/m, linear spring (no table)
    damping_law: str = "square"  # "square" (N s^2/m^2) or "linear" (N s/m)
    damping_table_stroke: tuple[float, ...] = ()  # m; one entry: constant coefficients
    compression_damping: tuple[float, ...] = ()
    rebound_damping: tuple[float, ...] = ()


@dataclass(frozen=True)
class FlexibilityParameters:
    """Strut flexibility Guyan-condensed to the axle midpoint (eq. 10, 11).

    ``model`` ``"cantilever"``: effective beam properties (the estimate of ``models.gear.flexibility``).
    ``"tables"``: FE-derived (5, 5) matrices K(s) (and optionally C(s), M(s)) at stations ``table_stroke``
    in the coordinates (ux, uy, rx, ry, rz); without C, modal damping at ``damping_ratio``.
    """

    damping_ratio: float
    model: str = "cantilever"
    bending_stiffness_fore_aft: float | None = None  # N m^2
    bending_stiffness_lateral: float | None = None  # N m^2
    torsional_stiffness: float | None = None  # N m^2
    structural_mass: float | None = None  # kg
    section_radius_of_gyration: float | None = None  # m
    table_stroke: tuple[float, ...] = ()  # m
    stiffness_table: StationTables = ()  # (stations, 5, 5)
    damping_table: StationTables = ()  # (stations, 5, 5) or empty
    mass_table: StationTables = ()  # (stations, 5, 5) or empty


@dataclass(frozen=True)
class TyreParameters:
    """Fiala tyre parameters (Blundell & Harty 2004) and first-order relaxation lengths (Pacejka 2012, ch. 7)."""

    unloaded_radius: float  # m
    width: float  # m
    vertical_stiffness: float  # N/m
    vertical_damping: float  # N s/m
    longitudinal_slip_stiffness: float  # N per unit slip
    cornering_stiffness: float  # N/rad
    rolling_resistance: float
    friction_static: float
    friction_sliding: float
    longitudinal_relaxation_length: float = 0.0  # m, 0: no lag
    lateral_relaxation_length: float = 0.0  # m, 0: no lag
    camber_stiffness: float = 0.0  # N/rad, lateral force per camber angle (lean toward -> force toward)
    cornering_stiffness_per_load: float = 0.0  # N/rad per N of normal force, added to cornering_stiffness


@dataclass(frozen=True)
class WheelParameters:
    """Rotating wheel assembly (tyre, rim, brake rotors)."""

    mass: float  # kg
    spin_inertia: float  # kg m^2
    transverse_inertia: float  # kg m^2


@dataclass(frozen=True)
class GearParameters:
    """One landing gear: trunnion position, strut, 1-4 wheels on one axle, optional flexibility."""

    name: str
    attachment: np.ndarray  # (3,) trunnion from the datum, body axes, m
    extended_length: float  # m, trunnion to axle midpoint along the strut
    rake_angle: float  # rad, about body y, axle forward of the trunnion when > 0
    sliding_mass: float  # kg
    wheel_half_spacing: float  # m, largest |lateral offset| of a wheel centre from the axle midpoint
    shock_absorber: ShockAbsorberParameters
    tyre: TyreParameters
    wheel: WheelParameters
    flexibility: FlexibilityParameters | None
    wheel_offsets: tuple[float, ...] = ()  # m, lateral (y, left > 0) wheel centres; () = (+s, -s)

    @property
    def wheel_positions(self) -> tuple[float, ...]:
        """Lateral offsets of the wheel centres from the axle midpoint, m (1-4 wheels)."""
        return self.wheel_offsets or (self.wheel_half_spacing, -self.wheel_half_spacing)

    @property
    def trunnion_to_axle(self) -> np.ndarray:
        """Trunnion to axle midpoint (3,) with the strut fully extended, body axes, m (forward for rake > 0)."""
        return self.extended_length * np.array([np.sin(self.rake_angle), 0.0, -np.cos(self.rake_angle)])

    def static_rolling_radius(self, tyre_load: float) -> float:
        """Effective rolling radius R0 - deflection/3 of a tyre under ``tyre_load`` N, m."""
        deflection = tyre_load / self.tyre.vertical_stiffness
        return self.tyre.unloaded_radius - deflection / 3.0


@dataclass(frozen=True)
class ControllerParameters:
    """Airframe controllers (Euler angles and approach speeds), see ``models.gear.controllers``."""

    attitude_frequency: float  # rad/s
    attitude_damping_ratio: float
    longitudinal_speed_gain: float  # 1/s
    lateral_speed_gain: float  # 1/s
    vertical_speed_gain: float  # 1/s
    release_duration: float  # s
    derotation_damping_fraction: float
    roll_damping_fraction: float
    lift_curve_slope_ratio: float  # 1/rad, (dC_L/d alpha) / C_L at touchdown


@dataclass(frozen=True)
class GearDefinition:
    """Airframe, main gears ``MLG-L``/``MLG-R``, nose gear ``NLG`` and controllers."""

    version: str
    mean_aerodynamic_chord: float  # m
    radii_of_gyration: np.ndarray  # (3,) m, about the CG, body axes
    cg_height_from_datum: float  # m
    main_gears: dict[str, GearParameters]
    nose_gear: GearParameters
    controller: ControllerParameters
    sources: dict[str, str]

    @property
    def gears(self) -> dict[str, GearParameters]:
        """All gears, main gears first."""
        return {**self.main_gears, self.nose_gear.name: self.nose_gear}

    def cg_from_datum(self, cg_mac: float) -> np.ndarray:
        """CG position (3,) in body axes relative to the datum (LEMAC), m; ``cg_mac`` fraction of MAC."""
        return np.array([-cg_mac * self.mean_aerodynamic_chord, 0.0, self.cg_height_from_datum])

    def main_gear_attachment(self, position: str) -> np.ndarray:
        """Trunnion of main gear ``position`` relative to the datum, body axes, m."""
        return self.main_gears[position].attachment.copy()

    @property
    def nose_gear_attachment(self) -> np.ndarray:
        """Nose-gear trunnion relative to the datum, body axes, m."""
        return self.nose_gear.attachment.copy()

    def static_load_shares(self, cg_mac: float) -> dict[str, float]:
        """Fraction of the weight on each gear at rest: rigid lever rule on the axle-midpoint x positions
        (the tyre contacts below them), struts fully extended, airframe level.

        Neglected: the static stroke along the raked main struts (axles ~1 cm aft) and the static pitch
        (about +-0.3 deg over 22-28 % MAC, contacts ~3.8 m below the CG); against
        :func:`models.gear.equilibrium.static_equilibrium` the nose share is within -3.5 % .. +1.5 %.
        """
        cg_x = self.cg_from_datum(cg_mac)[0]
        left, right, nose = self.main_gears["MLG-L"], self.main_gears["MLG-R"], self.nose_gear
        x_main = 0.5 * (left.attachment[0] + left.trunnion_to_axle[0] + right.attachment[0] + right.trunnion_to_axle[0])
        x_nose = nose.attachment[0] + nose.trunnion_to_axle[0]
        nose_share = (cg_x - x_main) / (x_nose - x_main)
        y_left, y_right = left.attachment[1], right.attachment[1]  # lateral lever rule about the centreline CG
        left_share = -y_right / (y_left - y_right)
        return {"MLG-L": left_share * (1 - nose_share), "MLG-R": (1 - left_share) * (1 - nose_share), "NLG": nose_share}

    def rolling_radius(self, mass: float, cg_mac: float) -> dict[str, float]:
        """Static effective rolling radius of the main-gear wheels at ``mass`` kg, m, per main gear."""
        shares = self.static_load_shares(cg_mac)
        return {
            pos: gear.static_rolling_radius(shares[pos] * mass * G0 / len(gear.wheel_positions))
            for pos, gear in self.main_gears.items()
        }


def given_fields(parameters: object, names: tuple[str, ...], model: str) -> dict[str, Any]:
    """The fields ``names`` of a parameter record whose ``model`` needs them (optional for the other models);
    ValueError naming those left out (None)."""
    values = {name: getattr(parameters, name) for name in names}
    missing = [name for name, value in values.items() if value is None]
    if missing:
        raise ValueError(f"{model}: {', '.join(missing)} not given")
    return values


def _tuples(value: Any) -> Any:
    """JSON lists (nested) as tuples."""
    return tuple(_tuples(v) for v in value) if isinstance(value, list) else value


def _record(cls: type[Record], data: dict[str, Any], section: str) -> Record:
    """Build dataclass ``cls`` from a JSON object; optional keys take the dataclass defaults."""
    known = {f.name for f in fields(cls)}
    unknown = set(data) - known
    if unknown:
        raise ValueError(f"gear definition: unknown key(s) {sorted(unknown)} in {section}")
    try:
        return cls(**{k: _tuples(v) for k, v in data.items()})
    except TypeError as exc:
        raise ValueError(f"gear definition: {section}: {exc}") from None


def _gear(name: str, data: dict[str, Any], attachment: npt.ArrayLike) -> GearParameters:
    offsets = tuple(data.get("wheel_offsets", ()))
    if offsets and not 1 <= len(offsets) <= 4:
        raise ValueError(f"gear definition: {name} has {len(offsets)} wheels (1-4 per axle)")
    half_spacing = data.get("wheel_half_spacing", max((abs(o) for o in offsets), default=0.0))
    return GearParameters(
        name=name,
        attachment=np.asarray(attachment, dtype=float),
        extended_length=data["extended_length"],
        rake_angle=data["rake_angle"],
        sliding_mass=data["sliding_mass"],
        wheel_half_spacing=half_spacing,
        wheel_offsets=offsets,
        shock_absorber=_record(ShockAbsorberParameters, data["shock_absorber"], f"{name}.shock_absorber"),
        tyre=_record(TyreParameters, data["tyre"], f"{name}.tyre"),
        wheel=_record(WheelParameters, data["wheel"], f"{name}.wheel"),
        flexibility=_record(FlexibilityParameters, data["flexibility"], f"{name}.flexibility")
        if "flexibility" in data
        else None,
    )


def load_gear_definition(path: str | Path | None = None) -> GearDefinition:
    """Read a gear-definition JSON (default: the shipped ``narrowbody_v1.json``)."""
    return gear_definition_from_dict(json.loads(Path(path or DEFAULT_DEFINITION).read_text()))


def gear_definition_from_dict(data: dict[str, Any]) -> GearDefinition:
    """Gear definition from the parsed JSON object (e.g. embedded in an observer aircraft definition).

    Main gears: ``main_gear`` with ``attachment_left`` (the right gear mirrored, v1), or independent
    ``main_gear_left`` and ``main_gear_right`` objects, each with its own ``attachment`` (v2)."""
    nose = data["nose_gear"]
    if "main_gear_left" in data or "main_gear_right" in data:
        sides = {"MLG-L": data["main_gear_left"], "MLG-R": data["main_gear_right"]}
        main_gears = {pos: _gear(pos, gear, gear["attachment"]) for pos, gear in sides.items()}
    else:
        main = data["main_gear"]
        left = np.asarray(main["attachment_left"], dtype=float)
        main_gears = {
            "MLG-L": _gear("MLG-L", main, left),
            "MLG-R": _gear("MLG-R", main, left * np.array([1.0, -1.0, 1.0])),
        }
    return GearDefinition(
        version=data["version"],
        mean_aerodynamic_chord=data["airframe"]["mean_aerodynamic_chord"],
        radii_of_gyration=np.asarray(data["airframe"]["radii_of_gyration"], dtype=float),
        cg_height_from_datum=data["airframe"]["cg_height_from_datum"],
        main_gears=main_gears,
        nose_gear=_gear("NLG", nose, nose["attachment"]),
        controller=_record(ControllerParameters, data["controller"], "controller"),
        sources=data["sources"],
    )
