"""Pinocchio multibody model of the airframe and its landing gears (paper Fig. 4).

Per gear: main fitting fixed to the parent body at the trunnion; prismatic joint along the raked
strut axis (``q`` = stroke, closure > 0); for flexible gears five flexibility joints at the
wheel-axle midpoint (PX, PY, RX, RY, RZ, coordinates ``u`` of ``models.gear.flexibility``); the
sliding tube and (flexible gears) the condensed strut mass as rigid bodies at the axle midpoint,
on the RY joint (they follow the bending deflection and the stroke; their torsional inertia, ~3 of
~135 kg m^2, is left out of the torsion mode so that the wrench into the RZ subtree is the load of
the wheels alone); two wheels on revolute joints about the axle y axis. The frame of
the last flexibility joint is the gear axle frame (x forward, y left, z up along the strut).

Bases: ``build_aircraft_model`` (free-flyer airframe, origin and body frame at the CG) and
``build_drop_rig_model`` (one gear under a carriage on a vertical prismatic joint, CS 25.723).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from models.flight_data.parameters import G0
from models.gear.definition import FlexibilityParameters, GearDefinition, GearParameters
from models.gear.flexibility import cantilever_tip_mass


@dataclass(frozen=True)
class GearIndex:
    """Joint ids and velocity indices of one gear in a Pinocchio model."""

    name: str
    strut_joint: int
    strut_q: int
    strut_v: int
    axle_joint: int  # joint whose frame is the axle-midpoint frame
    flex_q: int | None  # first of 5 flexibility coordinates (contiguous), None if rigid
    flex_v: int | None
    wheel_joints: tuple[int, int]
    wheel_v: tuple[int, int]


@dataclass
class LandingGearModel:
    """A built Pinocchio model with its gear indices; build once, reuse ``data``."""

    model: pin.Model
    data: pin.Data
    gears: dict[str, GearIndex]
    gear_parameters: dict[str, GearParameters]
    base_joint: int

    @property
    def wheels(self) -> list[tuple[str, int, int]]:
        """(gear name, wheel number 1/2, joint id) of every wheel, gear order."""
        return [(name, k + 1, j) for name, g in self.gears.items() for k, j in enumerate(g.wheel_joints)]


def strut_rotation(rake_angle: float) -> np.ndarray:
    """Rotation parent<-gear: gear z along the strut (up), axle forward of trunnion for rake > 0."""
    return pin.utils.rotate("y", -rake_angle)


def _add_gear(model: pin.Model, parent: int, trunnion: np.ndarray, gear: GearParameters) -> GearIndex:
    """Append the joints and bodies of ``gear`` below ``parent`` (trunnion in the parent frame)."""
    rotation = strut_rotation(gear.rake_angle)
    axle_extended = trunnion + gear.trunnion_to_axle
    strut = model.addJoint(parent, pin.JointModelPZ(), pin.SE3(rotation, axle_extended), f"{gear.name}/strut")

    axle, flex_q, flex_v, tube = strut, None, None, strut
    if gear.flexibility is not None:
        joints = (pin.JointModelPX(), pin.JointModelPY(), pin.JointModelRX(), pin.JointModelRY(), pin.JointModelRZ())
        for joint, label in zip(joints, ("ux", "uy", "rx", "ry", "rz")):
            tube = axle
            axle = model.addJoint(axle, joint, pin.SE3.Identity(), f"{gear.name}/flex_{label}")
            if flex_q is None:
                flex_q, flex_v = model.joints[axle].idx_q, model.joints[axle].idx_v
        model.appendBodyToJoint(tube, condensed_strut_inertia(gear, gear.flexibility), pin.SE3.Identity())
    # the sliding tube carries the axle: it strokes and deflects with it (on the joint before the torsion
    # joint, so the wrench into the last joint's subtree stays the load of the wheels alone)
    model.appendBodyToJoint(tube, pin.Inertia.FromSphere(gear.sliding_mass, 0.15), pin.SE3.Identity())

    w = gear.wheel
    wheel_inertia = pin.Inertia(
        w.mass, np.zeros(3), np.diag([w.transverse_inertia, w.spin_inertia, w.transverse_inertia])
    )
    wheels = []
    for k, offset in enumerate(gear.wheel_positions):
        placement = pin.SE3(np.eye(3), np.array([0.0, offset, 0.0]))
        wheel = model.addJoint(axle, pin.JointModelRY(), placement, f"{gear.name}/wheel{k + 1}")
        model.appendBodyToJoint(wheel, wheel_inertia, pin.SE3.Identity())
        wheels.append(wheel)
    model.addFrame(pin.Frame(f"{gear.name}/axle", axle, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))

    j = model.joints
    return GearIndex(
        name=gear.name,
        strut_joint=strut,
        strut_q=j[strut].idx_q,
        strut_v=j[strut].idx_v,
        axle_joint=axle,
        flex_q=flex_q,
        flex_v=flex_v,
        wheel_joints=tuple(wheels),
        wheel_v=tuple(j[w_].idx_v for w_ in wheels),
    )


def condensed_strut_inertia(gear: GearParameters, p: FlexibilityParameters) -> pin.Inertia:
    """Guyan-condensed strut mass at the axle midpoint, axle axes: the diagonal of
    :func:`models.gear.flexibility.cantilever_tip_mass` at the extended length, or of the first station of
    an FE mass table (translational mass the mean of M_ux and M_uy). Not kept: the stroke dependence of the
    rotational terms and the off-diagonal (coupling) terms. ``p``: the gear's flexibility."""
    if p.mass_table:
        diagonal = np.diag(np.asarray(p.mass_table[0], dtype=float))
        mass = np.array([0.5 * (diagonal[0] + diagonal[1]), 0.0, *diagonal[2:]])
    elif p.model == "tables":
        mass = np.zeros(5)  # no FE mass given: the bodies carry all the inertia
    else:
        mass = cantilever_tip_mass(p, gear.extended_length)[0]
    return pin.Inertia(mass[0], np.zeros(3), np.diag([mass[2], mass[3], mass[4]]))


def gear_mass(gear: GearParameters) -> float:
    """Mass of the moving gear parts modelled as bodies (sliding tube, condensed strut mass of a
    flexible gear, 1-4 wheels), kg: what hangs below the strut joint."""
    condensed = condensed_strut_inertia(gear, gear.flexibility).mass if gear.flexibility is not None else 0.0
    return gear.sliding_mass + condensed + len(gear.wheel_positions) * gear.wheel.mass


def _new_model() -> pin.Model:
    model = pin.Model()
    model.gravity = pin.Motion(np.array([0.0, 0.0, -G0]), np.zeros(3))
    return model


def build_aircraft_model(definition: GearDefinition, mass: float, cg_mac: float) -> LandingGearModel:
    """Free-flyer airframe with all gears; total mass ``mass`` kg, total CG at the free-flyer origin.

    The airframe body carries ``mass`` minus the gear bodies, inertia ``m k^2`` from the radii of
    gyration, and its centre of mass offset so that the whole aircraft's CG (gears extended)
    lies at ``cg_mac``; trunnions are placed relative to that CG.
    """
    model = _new_model()
    base = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "airframe")
    gears = definition.gears
    cg = definition.cg_from_datum(cg_mac)
    index = {name: _add_gear(model, base, g.attachment - cg, g) for name, g in gears.items()}
    data = model.createData()
    gear_bodies_mass = sum(gear_mass(g) for g in gears.values())
    pin.centerOfMass(model, data, pin.neutral(model))  # gears only: the airframe body is still massless
    airframe_mass = mass - gear_bodies_mass
    airframe_com = -gear_bodies_mass * data.com[0] / airframe_mass
    inertia = np.diag(airframe_mass * definition.radii_of_gyration**2)
    model.appendBodyToJoint(base, pin.Inertia(airframe_mass, airframe_com, inertia), pin.SE3.Identity())
    return LandingGearModel(model, model.createData(), index, dict(gears), base)


def build_drop_rig_model(gear: GearParameters, carriage_mass: float) -> LandingGearModel:
    """One gear (vertical strut) under a carriage on a vertical prismatic joint (drop test).

    ``carriage_mass`` kg is the effective mass the gear stops; the carriage origin is the trunnion.
    """
    model = _new_model()
    base = model.addJoint(0, pin.JointModelPZ(), pin.SE3.Identity(), "carriage")
    model.appendBodyToJoint(base, pin.Inertia.FromSphere(carriage_mass, 0.5), pin.SE3.Identity())
    index = {gear.name: _add_gear(model, base, np.zeros(3), gear)}
    return LandingGearModel(model, model.createData(), index, {gear.name: gear}, base)
