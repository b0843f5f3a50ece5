"""Touchdowns flown in JSBSim, an independent open flight-dynamics model, as QAR files and per-gear truth.

Test/bench helper (needs the ``jsbsim`` package of the ``test`` extra; ``models/`` never imports it).
The aircraft is JSBSim's shipped ``737`` (``aircraft/737/737.xml``): BOGEY contacts, i.e. a point
spring-damper per gear along body z, linear spring and linear damping with its own rebound
coefficient, the strut force never pulling (``min(0, -k s - c v)``), rolling friction on the wheel
heading and a Pacejka side-force coefficient on the slip angle, no wheel inertia (no spin-up), no
strut mass, no gear flexibility.

:func:`aircraft_definition_document` expresses that aircraft as a gearlife ``AircraftDefinition``
(gear schema v2, tabulated linear strut) from the XML values alone; :func:`fly` flies one touchdown
(:class:`Touchdown`); :func:`qar_record` samples the recorder channels with the standard sensor
suite's rates, offsets and noise (``models.synth.sensors.record``) and :func:`write_touchdowns`
writes ``<id>.qar.h5`` (``models.flight_data.write_hdf5``, as ``gearlife synth``), ``<id>.truth.h5``
and ``manifest.json``.

Units and axes. JSBSim: structural frame inches, x aft, y right, z up; body axes x forward, y right,
z down; forces lbf, mass slug. gearlife: SI, datum axes x forward, y left, z up from the LEMAC point
on the centreline at the CG height (``datum_position``). Truth forces are the force of the ground
on the airframe at each gear (``FGLGear`` body forces, friction included), in gearlife body axes
(x forward, y left, z up), N, which for a vertical (unraked, rigid) strut is also the gear axle
frame the observer reports in. JSBSim evaluates the gear forces of a step from the state at its
start, so each force sample is stamped with the time of the state it came from.
"""

from __future__ import annotations

import dataclasses
import json
import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import h5py
import numpy as np

from models.flight_data import FlightData, write_hdf5
from models.flight_data import parameters as names
from models.gear import MAIN_GEAR_POSITIONS
from models.gear.definition import gear_definition_from_dict, load_gear_definition
from models.synth.sensors import SQUAT_SWITCH, SensorSuite, load_sensor_suite, radio_altimeter_zero_height, record

AIRCRAFT = "737"
FT = 0.3048  # m
IN = 0.0254  # m
LBF = 4.4482216152605  # N
LB = 0.45359237  # kg
SLUG_FT2 = 14.593902937 * FT * FT  # kg m^2
KT = 1852.0 / 3600.0  # m/s
#: JSBSim contact names of the gears, gearlife positions
GEAR_UNITS = {"MLG-L": "Left Main Gear", "MLG-R": "Right Main Gear", "NLG": "Nose Gear"}
#: JSBSim integration step, s (its default 1/120 s would alias the strut transient)
TIME_STEP = 1e-3
#: flown after the first main-gear contact, s
AFTER_CONTACT = 3.5
#: elevator (normalised command) per m/s of sink-speed error before contact: holds the trimmed sink into
#: ground effect, where the trimmed 737 would otherwise level off and float
SINK_HOLD_GAIN = 0.05
#: a touchdown without contact by then has floated, s
LONGEST_APPROACH = 20.0
#: planned time from the start to the first contact, s (the observer fuses the 2 s before contact)
BEFORE_CONTACT = 3.0
#: sensors of this installation, structural frame (in): IMU in the electronics bay below the flight
#: deck, radio-altimeter antenna on the belly ahead of the wing (assumed; JSBSim has no sensor data)
IMU_STRUCTURAL = (180.0, 0.0, -40.0)
ANTENNA_STRUCTURAL = (400.0, 0.0, -60.0)
RADIO_ALTIMETER_ZERO_PITCH_DEG = 5.0
#: wheel-speed channels are left out: JSBSim's wheel speed is the contact point's rolling speed
#: (no wheel inertia, no spin-up), not what a wheel-speed transducer would record
WHEEL_SPEED_PREFIX = "Wheel Speed"
KINDS = ("level", "one_gear", "crab", "hard")


def aircraft_root():
    """Root directory of the JSBSim data shipped with the package."""
    import jsbsim

    return Path(jsbsim.get_default_root_dir())


def _xml() -> ET.Element:
    return ET.parse(aircraft_root() / "aircraft" / AIRCRAFT / f"{AIRCRAFT}.xml").getroot()


def _value(element: ET.Element, tag: str) -> float:
    node = element.find(tag)
    if node is None or node.text is None:
        raise ValueError(f"{AIRCRAFT}.xml: <{tag}> missing")
    return float(node.text)


def _location(element: ET.Element) -> np.ndarray:
    node = element.find("location")
    if node is None or node.get("unit") != "IN":
        raise ValueError(f"{AIRCRAFT}.xml: location in inches expected")
    return np.array([_value(node, axis) for axis in ("x", "y", "z")])


@dataclass(frozen=True)
class Published:
    """The JSBSim 737's published values that the definition uses (XML units)."""

    chord_ft: float
    aero_reference_in: np.ndarray
    inertia_slug_ft2: np.ndarray  # ixx, iyy, izz
    empty_weight_lb: float
    gears: dict[str, dict]  # position -> contact values (location in, spring lbf/ft, damping SI, law, friction)


def published() -> Published:
    """Read the aircraft XML (metrics, mass balance, BOGEY contacts)."""
    root = _xml()
    metrics, mass = root.find("metrics"), root.find("mass_balance")
    assert metrics is not None and mass is not None
    aero = next(loc for loc in metrics.findall("location") if loc.get("name") == "AERORP")
    gears = {}
    for contact in root.iter("contact"):
        position = next((p for p, n in GEAR_UNITS.items() if n == contact.get("name")), None)
        if position is None:
            continue
        if contact.get("type") != "BOGEY":
            raise ValueError(f"{contact.get('name')}: BOGEY contact expected")
        laws = {
            tag: "square" if node.get("type") == "SQUARE" else "linear"
            for tag in ("damping_coeff", "damping_coeff_rebound")
            if (node := contact.find(tag)) is not None
        }
        if len(set(laws.values())) != 1:  # the X-15's skids: square compression, linear rebound
            raise ValueError(f"{contact.get('name')}: one damping law for compression and rebound expected")
        law = laws["damping_coeff"]
        # SI per XML unit: lbf s/ft (linear), lbf s^2/ft^2 (square)
        si = LBF / FT if law == "linear" else LBF / FT**2
        rebound = "damping_coeff_rebound" if "damping_coeff_rebound" in laws else "damping_coeff"
        gears[position] = {
            "location_in": _location(contact),
            "spring_lbf_ft": _value(contact, "spring_coeff"),
            "compression_damping_si": _value(contact, "damping_coeff") * si,
            "rebound_damping_si": _value(contact, rebound) * si,
            "damping_law": law,
            "static_friction": _value(contact, "static_friction"),
            "rolling_friction": _value(contact, "rolling_friction"),
        }
    return Published(
        chord_ft=_value(metrics, "chord"),
        aero_reference_in=np.array([_value(aero, a) for a in ("x", "y", "z")]),
        inertia_slug_ft2=np.array([_value(mass, k) for k in ("ixx", "iyy", "izz")]),
        empty_weight_lb=_value(mass, "emptywt"),
        gears=gears,
    )


@dataclass(frozen=True)
class Datum:
    """gearlife datum of the JSBSim airframe: LEMAC x, centreline, a fixed CG height (structural in)."""

    lemac_x_in: float
    z_in: float
    chord_m: float

    def position(self, structural_in) -> np.ndarray:
        """Structural-frame point(s) (in, x aft, y right, z up) in datum axes (m, x forward, y left, z up)."""
        p = np.asarray(structural_in, dtype=float)
        return np.stack([-(p[..., 0] - self.lemac_x_in), -p[..., 1], p[..., 2] - self.z_in], axis=-1) * IN

    def cg_mac(self, cg_x_in: float) -> float:
        """CG station as a fraction of MAC."""
        return (cg_x_in - self.lemac_x_in) * IN / self.chord_m


#: structural z of the CG the datum is placed at, in: the CG of the loadings flown here (operating empty
#: weight plus fuel in the wing and centre tanks) lies within 0.3 in of it (measured; the observer keeps
#: the CG height fixed)
CG_HEIGHT_IN = -35.1


def datum(values: Published) -> Datum:
    """LEMAC from the aerodynamic reference point taken at 25 % MAC (JSBSim's usual placement)."""
    chord_in = values.chord_ft * 12.0
    return Datum(float(values.aero_reference_in[0] - 0.25 * chord_in), CG_HEIGHT_IN, values.chord_ft * FT)


#: gearlife gear parameters JSBSim does not have, chosen so the gear behaves as its point contact:
#: one wheel on the strut axis, a small wheel and a near-rigid tyre (contact point ~ body-fixed),
#: unsprung mass kept in the wheel (below the axle, so outside the axle load) for the 0.5 ms step,
#: a 1 kg sliding mass, no bearing friction, no flexibility, spin inertia and slip stiffness small
#: (JSBSim has no spin-up), no relaxation lag, and a stroke no landing reaches (JSBSim has no stop)
POINT_CONTACT = {
    "wheel_radius": 0.20,
    "extended_length": 1.0,
    "stroke": 1.5,
    "sliding_mass": 1.0,
    "wheel_mass": 150.0,
    "spin_inertia": 0.02,
    "tyre_vertical_stiffness": 1.0e8,
    "tyre_vertical_damping": 3.0e4,
    "longitudinal_slip_stiffness": 2.0e4,
}


def _gear_object(values: dict, dat: Datum) -> dict:
    p = POINT_CONTACT
    contact = dat.position(values["location_in"])
    attachment = contact + np.array([0.0, 0.0, p["wheel_radius"] + p["extended_length"]])
    return {
        "attachment": [round(float(v), 6) for v in attachment],
        "extended_length": p["extended_length"],
        "rake_angle": 0.0,
        "sliding_mass": p["sliding_mass"],
        "wheel_offsets": [0.0],
        "shock_absorber": {
            "model": "tabulated",
            "stroke": p["stroke"],
            "spring_preload": 0.0,
            "spring_stiffness": values["spring_lbf_ft"] * LBF / FT,
            "damping_law": values["damping_law"],
            "damping_table_stroke": [0.0],
            "compression_damping": [values["compression_damping_si"]],
            "rebound_damping": [values["rebound_damping_si"]],
            "bearing_friction": 0.0,
            "bearing_separation_extended": 0.5,
            "sliding_length_extended": 0.5,
            "friction_velocity_scale": 0.01,
            "stop_stiffness": 5.0e7,
            "stop_damping": 5.0e4,
        },
        "tyre": {
            "unloaded_radius": p["wheel_radius"],
            "width": 0.2,
            "vertical_stiffness": p["tyre_vertical_stiffness"],
            "vertical_damping": p["tyre_vertical_damping"],
            "longitudinal_slip_stiffness": p["longitudinal_slip_stiffness"],
            "cornering_stiffness": 0.0,
            "cornering_stiffness_per_load": math.degrees(values["static_friction"] * MAGIC_STIFFNESS * MAGIC_SHAPE),
            "rolling_resistance": values["rolling_friction"],
            "friction_static": values["static_friction"],
            "friction_sliding": values["static_friction"],
        },
        "wheel": {"mass": p["wheel_mass"], "spin_inertia": p["spin_inertia"], "transverse_inertia": p["spin_inertia"]},
    }


#: JSBSim's default side-force coefficient (FGLGear: Pacejka B = 0.06 /deg, C = 2.8, D = static friction),
#: slope at zero slip D B C per degree
MAGIC_STIFFNESS, MAGIC_SHAPE = 0.06, 2.8


def aircraft_definition_document(values: Published | None = None) -> dict:
    """The JSBSim 737 as a gearlife aircraft definition (JSON object, gear definition embedded)."""
    values = values or published()
    dat = datum(values)
    gears = {p: _gear_object(g, dat) for p, g in values.gears.items()}
    base = load_gear_definition()  # airframe controllers only (the observer does not use them)
    inertia = values.inertia_slug_ft2 * SLUG_FT2
    # operating empty weight + 24,200 lb fuel as in the XML: radii of gyration of that loading
    mass = (values.empty_weight_lb + 24_200.0) * LB
    radii = [round(float(r), 3) for r in np.sqrt(inertia / mass)]
    gear_document = {
        "version": "jsbsim-737-v1",
        "description": "JSBSim 1.3 shipped 737 (aircraft/737/737.xml) as a point-contact gear: BOGEY spring-damper "
        "values converted to SI, everything else chosen so the multibody gear acts as that point contact.",
        "airframe": {
            "mean_aerodynamic_chord": round(dat.chord_m, 6),
            "radii_of_gyration": radii,
            "cg_height_from_datum": 0.0,
        },
        "main_gear_left": gears["MLG-L"],
        "main_gear_right": gears["MLG-R"],
        "nose_gear": gears["NLG"],
        "controller": dataclasses.asdict(base.controller),
        "sources": {
            "airframe.mean_aerodynamic_chord": f"[m] 737.xml metrics/chord {values.chord_ft} ft.",
            "airframe.radii_of_gyration": "[m] sqrt(I / m) of 737.xml ixx, iyy, izz at the XML's empty weight plus "
            "its 24,200 lb of fuel.",
            "airframe.cg_height_from_datum": f"[m] datum z at structural z {CG_HEIGHT_IN} in (the CG of the loadings "
            "flown); LEMAC = AERORP - 0.25 MAC (JSBSim's usual quarter-chord reference point).",
            "*.attachment": "[m] 737.xml contact location (in; x aft, y right, z up) in datum axes, raised by the "
            "wheel radius and extended length so the extended tyre touches where JSBSim's contact point is.",
            "*.shock_absorber": "737.xml spring_coeff (lbf/ft), damping_coeff and damping_coeff_rebound (lbf s/ft), "
            "linear; no preload (JSBSim's spring force is k x compression); no bearing friction; stroke beyond any "
            "landing (JSBSim has no end stop).",
            "*.tyre.cornering_stiffness_per_load": "[N/rad per N] JSBSim's side-force slope at zero slip, D B C = "
            "static_friction x 0.06 x 2.8 per degree (FGLGear's default Pacejka coefficients), times the load as in "
            "JSBSim; no constant part.",
            "*.tyre.friction_static": "737.xml static_friction (JSBSim's side-force peak); sliding = static "
            "(FGLGear uses dynamic_friction for STRUCTURE contacts only).",
            "*.tyre.rolling_resistance": "737.xml rolling_friction.",
            "point_contact": "wheel radius, tyre stiffness and damping, wheel and sliding masses, spin inertia, slip "
            f"stiffness chosen for a point contact at the 0.5 ms step: {json.dumps(POINT_CONTACT)}.",
            "controller": "models/gear narrowbody_v1 controllers (the observer never uses them).",
        },
    }
    return {
        "format": "gearlife-aircraft-definition",
        "format_version": 1,
        "name": "jsbsim-737",
        "version": "1.0",
        "description": "JSBSim's shipped 737 (independent truth for the loads observer, issue 9).",
        "gear_definition": {"embedded": gear_document},
        "mass_properties": {"model": "gross_weight", "default_cg_mac": 0.2, "radii_of_gyration": "gear_definition"},
        "sensors": {
            "imu_position": [round(float(v), 6) for v in dat.position(IMU_STRUCTURAL)],
            "radio_altimeter": {
                "antenna_position": [round(float(v), 6) for v in dat.position(ANTENNA_STRUCTURAL)],
                "zero_pitch_deg": RADIO_ALTIMETER_ZERO_PITCH_DEG,
            },
            "squat_switch": {"threshold_stroke": 0.0, "delay": 0.0},
        },
        "channels": {"weight_on_wheels": {"MLG-L": names.GEAR_L_ON_GROUND, "MLG-R": names.GEAR_R_ON_GROUND}},
        "sources": {
            "sensors": f"IMU at structural {IMU_STRUCTURAL} in, antenna at {ANTENNA_STRUCTURAL} in (assumed); "
            "JSBSim reports weight on wheels as soon as the contact compresses (threshold 0, no delay).",
        },
    }


# ---------------------------------------------------------------- touchdowns


@dataclass(frozen=True)
class Touchdown:
    """Initial conditions of one JSBSim touchdown (SI, degrees where named)."""

    kind: str
    seed: int
    fuel_kg: float  # in the wing and centre tanks, sets gross weight and CG
    airspeed_kt: float  # calibrated
    sink_speed: float  # m/s at the start (trimmed flight path)
    roll_deg: float
    crab_deg: float  # track right of heading, by a steady crosswind (no sideslip, no aerodynamic side force)
    heading_deg: float

    @property
    def name(self) -> str:
        return f"jsbsim-737-{self.kind}-{self.seed}"


def draw_touchdowns(per_kind: int, seed: int, kinds: Sequence[str] = KINDS) -> list[Touchdown]:
    """``per_kind`` touchdowns of each kind: level (wings level, 0.8-1.8 m/s at the start), one-gear (roll 2-4 deg),
    crab (2-5 deg, a crosswind, wings level), hard (2.4-3.2 m/s, bounces)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(per_kind):
        side = 1.0 if i % 2 else -1.0  # left and right wing down / crab in turn
        for kind in kinds:
            sink = rng.uniform(2.4, 3.2) if kind == "hard" else rng.uniform(0.8, 1.8)
            roll = side * rng.uniform(2.0, 4.0) if kind == "one_gear" else 0.0
            crab = side * rng.uniform(2.0, 5.0) if kind == "crab" else 0.0
            out.append(
                Touchdown(
                    kind=kind,
                    seed=seed * 1000 + len(out),
                    fuel_kg=float(rng.uniform(3_000.0, 11_000.0)),
                    airspeed_kt=float(rng.uniform(125.0, 140.0)),
                    sink_speed=float(sink),
                    roll_deg=float(roll),
                    crab_deg=float(crab),
                    heading_deg=float(rng.uniform(0.0, 360.0)),
                )
            )
    return out


class FloatedError(RuntimeError):
    """The approach levelled off in ground effect and never touched down."""


@dataclass
class Flown:
    """JSBSim time histories of one touchdown at :data:`TIME_STEP` (SI, gearlife axes unless named)."""

    touchdown: Touchdown
    time: np.ndarray  # (n,) s
    euler: np.ndarray  # (n, 3) roll, pitch, heading rad (local NED)
    body_rates: np.ndarray  # (n, 3) p, q, r rad/s, aerospace body axes (x fwd, y right, z down)
    angular_acceleration: np.ndarray  # (n, 3) rad/s^2, aerospace body axes
    specific_force: np.ndarray  # (n, 3) at the CG, m/s^2, aerospace body axes
    velocity_ned: np.ndarray  # (n, 3) CG velocity, m/s, local north, east, down
    cg_height: np.ndarray  # (n,) CG height above the runway, m
    cg_structural: np.ndarray  # (n, 3) in
    mass: np.ndarray  # (n,) kg
    gear_force: dict[str, np.ndarray]  # position -> (n, 3) ground on airframe, N, body x fwd, y left, z up
    compression: dict[str, np.ndarray]  # position -> (n,) m
    wow: dict[str, np.ndarray]  # position -> (n,) 0/1

    @property
    def first_contact(self) -> dict[str, float]:
        """Time of each main gear's first contact, s (nan: never)."""
        out = {}
        for p in MAIN_GEAR_POSITIONS:
            on = np.flatnonzero(self.wow[p] > 0.5)
            out[p] = float(self.time[on[0]]) if on.size else math.nan
        return out


def fly(touchdown: Touchdown) -> Flown:
    """Fly one touchdown: trimmed approach with gear and flaps down, then the ground contact, controls fixed."""
    import jsbsim

    fdm = jsbsim.FGFDMExec(str(aircraft_root()))
    fdm.set_debug_level(0)
    fdm.load_model(AIRCRAFT)
    fdm.set_dt(TIME_STEP)
    gear_height_ft = 4.1  # CG above the main contacts, wings level, ~ (84 - 35) in
    per_tank = touchdown.fuel_kg / LB / 3.0
    for tank in range(3):
        fdm[f"propulsion/tank[{tank}]/contents-lbs"] = per_tank
    fdm["ic/h-agl-ft"] = gear_height_ft + touchdown.sink_speed * BEFORE_CONTACT / FT
    fdm["ic/vc-kts"] = touchdown.airspeed_kt
    fdm["ic/gamma-deg"] = -math.degrees(math.asin(touchdown.sink_speed / (touchdown.airspeed_kt * KT)))
    fdm["ic/psi-true-deg"] = touchdown.heading_deg
    fdm["ic/phi-deg"] = touchdown.roll_deg
    fdm["fcs/flap-cmd-norm"] = 1.0
    fdm["gear/gear-cmd-norm"] = 1.0
    for engine in range(2):
        fdm[f"propulsion/engine[{engine}]/set-running"] = 1
    fdm.run_ic()
    fdm["simulation/do_simple_trim"] = 0  # longitudinal trim: throttle, pitch, elevator
    if touchdown.crab_deg:
        # the trimmed state again, moving sideways over the ground with a crosswind carrying the air the same
        # way: no sideslip, the track right of the heading by crab_deg
        cross = fdm["velocities/u-fps"] * math.tan(math.radians(touchdown.crab_deg))
        trimmed = {k: fdm[f"velocities/{k}-fps"] for k in ("u", "w")}
        theta, h_agl = fdm["attitude/theta-rad"], fdm["position/h-agl-ft"]
        for k, v in (*trimmed.items(), ("v", cross)):
            fdm[f"ic/{k}-fps"] = v
        fdm["ic/theta-rad"], fdm["ic/h-agl-ft"] = theta, h_agl
        fdm.run_ic()
        heading = math.radians(touchdown.heading_deg)
        fdm["atmosphere/wind-north-fps"] = -cross * math.sin(heading)
        fdm["atmosphere/wind-east-fps"] = cross * math.cos(heading)
    reactions = fdm.get_ground_reactions()
    units = {"NLG": 0, "MLG-L": 1, "MLG-R": 2}
    for p, i in units.items():
        if reactions.get_gear_unit(i) is None:
            raise RuntimeError(f"JSBSim gear unit {i} ({p}) missing")
    rows: list[list[float]] = []
    contact_time = math.inf
    trim_elevator = fdm["fcs/elevator-cmd-norm"]
    while True:
        if contact_time == math.inf:  # the pilot holds the sink speed into ground effect until contact
            sink_error = touchdown.sink_speed - fdm["velocities/v-down-fps"] * FT
            fdm["fcs/elevator-cmd-norm"] = trim_elevator + SINK_HOLD_GAIN * sink_error
        # state n (before the step) ...
        state = [
            fdm["simulation/sim-time-sec"],
            fdm["attitude/phi-rad"],
            fdm["attitude/theta-rad"],
            fdm["attitude/psi-rad"],
            fdm["velocities/p-rad_sec"],
            fdm["velocities/q-rad_sec"],
            fdm["velocities/r-rad_sec"],
            fdm["velocities/v-north-fps"] * FT,
            fdm["velocities/v-east-fps"] * FT,
            fdm["velocities/v-down-fps"] * FT,
            fdm["position/h-agl-ft"] * FT,
        ]
        fdm.run()
        # ... and the forces and accelerations JSBSim computed from it
        mass = fdm["inertia/mass-slugs"] * 14.593902937
        gear = [reactions.get_gear_unit(i) for i in units.values()]
        total = [
            (
                fdm[f"forces/fb{a}-aero-lbs"]
                + fdm[f"forces/fb{a}-prop-lbs"]
                + sum(getattr(g, f"get_body_{a}_force")() for g in gear)
            )
            * LBF
            / mass
            for a in "xyz"
        ]
        row = state + total
        row += [
            fdm["accelerations/pdot-rad_sec2"],
            fdm["accelerations/qdot-rad_sec2"],
            fdm["accelerations/rdot-rad_sec2"],
        ]
        row += [fdm["inertia/cg-x-in"], fdm["inertia/cg-y-in"], fdm["inertia/cg-z-in"], mass]
        for p, g in zip(units, gear, strict=True):
            i = units[p]
            row += [g.get_body_x_force() * LBF, -g.get_body_y_force() * LBF, -g.get_body_z_force() * LBF]
            row += [fdm[f"gear/unit[{i}]/compression-ft"] * FT, fdm[f"gear/unit[{i}]/WOW"]]
        rows.append(row)
        if contact_time == math.inf and (row[-6] > 0.5 or row[-1] > 0.5):
            contact_time = state[0]
            fdm["fcs/spoiler-cmd-norm"] = 1.0  # ground spoilers (lift dump) and idle at main-gear contact
            for engine in range(2):
                fdm[f"fcs/throttle-cmd-norm[{engine}]"] = 0.0
        if state[0] >= contact_time + AFTER_CONTACT or (contact_time == math.inf and state[0] > LONGEST_APPROACH):
            break
    a = np.array(rows)
    if contact_time == math.inf:
        lowest = a[:, 10].argmin()
        raise FloatedError(
            f"{touchdown.name}: no main-gear contact (CG {a[lowest, 10]:.2f} m high at {a[lowest, 0]:.1f} s)"
        )
    gear_columns = {p: 21 + 5 * k for k, p in enumerate(units)}
    return Flown(
        touchdown=touchdown,
        time=a[:, 0],
        euler=a[:, 1:4],
        body_rates=a[:, 4:7],
        velocity_ned=a[:, 7:10],
        cg_height=a[:, 10],
        specific_force=a[:, 11:14],
        angular_acceleration=a[:, 14:17],
        cg_structural=a[:, 17:20],
        mass=a[:, 20],
        gear_force={p: a[:, c : c + 3] for p, c in gear_columns.items()},
        compression={p: a[:, c + 3] for p, c in gear_columns.items()},
        wow={p: a[:, c + 4] for p, c in gear_columns.items()},
    )


# ---------------------------------------------------------------- recorder channels and files


def _rotation(euler: np.ndarray) -> np.ndarray:
    """(n, 3, 3) aerospace body (x fwd, y right, z down) to local NED, from roll, pitch, heading."""
    phi, theta, psi = euler[:, 0], euler[:, 1], euler[:, 2]
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    return np.stack(
        [
            np.stack([ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp], axis=-1),
            np.stack([ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp], axis=-1),
            np.stack([-st, sf * ct, cf * ct], axis=-1),
        ],
        axis=-2,
    )


def _frd_offset(structural_in, cg_structural_in: np.ndarray) -> np.ndarray:
    """Offset (n, 3) m of a structural-frame point from the CG, aerospace body axes."""
    d = (np.asarray(structural_in, dtype=float) - cg_structural_in) * IN
    return np.stack([-d[:, 0], d[:, 1], -d[:, 2]], axis=-1)


def sensor_suite(definition_document: dict) -> SensorSuite:
    """The standard suite's channels (rates, offsets, noise) at this installation, without wheel speeds,
    weight on wheels straight from JSBSim's contacts."""
    gear = gear_definition_from_dict(definition_document["gear_definition"]["embedded"])
    base = load_sensor_suite(None, gear)
    sensors = definition_document["sensors"]
    antenna = np.asarray(sensors["radio_altimeter"]["antenna_position"])
    return dataclasses.replace(
        base,
        name="jsbsim-737-qar",
        imu_position=np.asarray(sensors["imu_position"]),
        radio_altimeter_position=antenna,
        radio_altimeter_zero_height=radio_altimeter_zero_height(
            gear, antenna, math.radians(sensors["radio_altimeter"]["zero_pitch_deg"])
        ),
        squat_switch_threshold=0.0,
        squat_switch_delay=0.0,
        channels=tuple(c for c in base.channels if not c.name.startswith(WHEEL_SPEED_PREFIX)),
    )


def _interpolated(time: np.ndarray, values: np.ndarray, instants: np.ndarray) -> np.ndarray:
    return np.interp(instants, time, values)


def _held(time: np.ndarray, values: np.ndarray, instants: np.ndarray) -> np.ndarray:
    return (np.interp(instants, time, values) > 0.5).astype(float)


def true_signals(flown: Flown, suite: SensorSuite, dat: Datum) -> dict:
    """The quantity behind each recorder parameter, SI, as ``models.synth.sensors.true_signals`` gives them."""
    t = flown.time
    rotation = _rotation(flown.euler)
    imu_structural = np.array([dat.lemac_x_in, 0.0, dat.z_in]) + suite.imu_position * np.array([-1, -1, 1]) / IN
    antenna_structural = (
        np.array([dat.lemac_x_in, 0.0, dat.z_in]) + suite.radio_altimeter_position * np.array([-1, -1, 1]) / IN
    )
    r = _frd_offset(imu_structural, flown.cg_structural)
    w, alpha = flown.body_rates, flown.angular_acceleration
    force = flown.specific_force + np.cross(alpha, r) + np.cross(w, np.cross(w, r))
    imu_velocity = flown.velocity_ned + np.einsum("nij,nj->ni", rotation, np.cross(w, r))
    antenna = np.einsum("nij,nj->ni", rotation, _frd_offset(antenna_structural, flown.cg_structural))
    cg_mac = np.array([dat.cg_mac(x) for x in flown.cg_structural[:, 0]])
    series = {
        names.ACCELERATION_LONGITUDINAL: force[:, 0],
        names.ACCELERATION_LATERAL: force[:, 1],
        names.ACCELERATION_NORMAL: -force[:, 2],
        names.ROLL_RATE: w[:, 0],
        names.PITCH_RATE: w[:, 1],
        names.YAW_RATE: w[:, 2],
        names.ROLL: flown.euler[:, 0],
        names.PITCH: flown.euler[:, 1],
        names.HEADING: np.unwrap(flown.euler[:, 2]),
        names.GROUNDSPEED: np.hypot(imu_velocity[:, 0], imu_velocity[:, 1]),
        names.VERTICAL_SPEED: -imu_velocity[:, 2],
        names.ALTITUDE_RADIO: flown.cg_height - antenna[:, 2] - suite.radio_altimeter_zero_height,
        names.GROSS_WEIGHT: flown.mass,
        names.CENTER_OF_GRAVITY: cg_mac,
    }
    signals = {name: partial(_interpolated, t, values) for name, values in series.items()}
    heading = signals[names.HEADING]
    signals[names.HEADING] = lambda instants: np.mod(heading(instants), 2.0 * np.pi)
    for position in MAIN_GEAR_POSITIONS:
        signals[SQUAT_SWITCH[position]] = partial(_held, t, flown.wow[position])
    return signals


def qar_record(
    flown: Flown, definition_document: dict, *, rate: float, noise: bool = False, values: Published | None = None
) -> FlightData:
    """The recorder's view of a flown touchdown at primary ``rate`` Hz (white noise of the suite if ``noise``)."""
    suite = sensor_suite(definition_document)
    dat = datum(values or published())
    length = math.floor(flown.time[-1] - flown.time[0])
    rng = np.random.default_rng(flown.touchdown.seed) if noise else None
    flight = record(true_signals(flown, suite, dat), suite, primary_rate=rate, record_length=length, rng=rng)
    flight.attributes.update(
        tailmark="JSB-737",
        flight_id=flown.touchdown.name,
        start_datetime="2026-06-01T12:00:00+00:00",
        source="jsbsim",
        model_version=f"JSBSim {_jsbsim_version()} {AIRCRAFT}",
    )
    return flight


def _jsbsim_version() -> str:
    import jsbsim

    return str(jsbsim.__version__)


def write_truth(path: Path, flown: Flown) -> None:
    """Per-gear truth: time (s), ground force on the airframe (N, body x fwd, y left, z up), compression (m)."""
    with h5py.File(path, "w") as f:
        f.attrs["touchdown"] = json.dumps(dataclasses.asdict(flown.touchdown))
        f.attrs["axes"] = "body x forward, y left, z up; force of the ground on the airframe at the gear, N"
        f["time"] = flown.time
        for p in (*MAIN_GEAR_POSITIONS, "NLG"):
            group = f.create_group(p)
            group["force"] = flown.gear_force[p]
            group["compression"] = flown.compression[p]
            group["weight_on_wheels"] = flown.wow[p]


def read_truth(path: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(time, position -> force (n, 3)) from :func:`write_truth`."""
    with h5py.File(path, "r") as f:
        return f["time"][()], {p: f[p]["force"][()] for p in MAIN_GEAR_POSITIONS}


def write_touchdowns(out: Path, touchdowns: Sequence[Touchdown], *, rate: float, noise: bool = False) -> dict:
    """Fly ``touchdowns``, write their QAR files, truth files, the aircraft definition and a manifest."""
    out.mkdir(parents=True, exist_ok=True)
    values = published()
    document = aircraft_definition_document(values)
    (out / "aircraft.json").write_text(json.dumps(document, indent=1) + "\n")
    entries = []
    for touchdown in touchdowns:
        try:
            flown = fly(touchdown)
        except FloatedError as exc:
            entries.append({**dataclasses.asdict(touchdown), "error": str(exc)})
            continue
        write_hdf5(qar_record(flown, document, rate=rate, noise=noise, values=values), out / f"{touchdown.name}.qar.h5")
        write_truth(out / f"{touchdown.name}.truth.h5", flown)
        entries.append({**dataclasses.asdict(touchdown), "first_contact": flown.first_contact})
    manifest = {"jsbsim": _jsbsim_version(), "aircraft": AIRCRAFT, "rate": rate, "noise": noise, "touchdowns": entries}
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n")
    return manifest
