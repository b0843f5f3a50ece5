"""The compiled kinematic tree (models.gear.tree) against Pinocchio, its builder and oracle, on random states."""

import numpy as np
import pinocchio as pin
import pytest

from models.gear import build_aircraft_model, load_gear_definition
from models.gear.kernels import se3_array, spatial_array
from models.gear.multibody import LandingGearModel, build_drop_rig_model
from models.gear.tree import COMPOSITE_COLUMNS, crba, forward_kinematics, kinematic_tree, rnea

RNG = np.random.default_rng(17)


def _aircraft() -> LandingGearModel:
    return build_aircraft_model(load_gear_definition(), 61_000.0, 0.27)


def _drop_rig() -> LandingGearModel:
    gear = next(iter(load_gear_definition().main_gears.values()))
    return build_drop_rig_model(gear, 18_000.0)


def _random_state(model: pin.Model) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(q, v, a, fext (joints, 6)): joint coordinates up to 0.3 m / rad off neutral, a unit quaternion, velocities
    of a few m/s, accelerations of tens of m/s^2, wrenches of tens of kN."""
    q = pin.neutral(model) + RNG.uniform(-0.3, 0.3, model.nq)
    if model.joints[1].shortname() == "JointModelFreeFlyer":
        q[:3] = RNG.uniform(-50.0, 50.0, 3)
        q[3:7] = RNG.normal(size=4)
        q[3:7] /= np.linalg.norm(q[3:7])
    v = RNG.normal(0.0, 3.0, model.nv)
    a = RNG.normal(0.0, 30.0, model.nv)
    fext = RNG.normal(0.0, 2e4, (model.njoints, 6))
    fext[0] = 0.0
    return q, v, a, fext


def _relative(actual: np.ndarray, expected: np.ndarray) -> float:
    return float(np.abs(actual - expected).max() / np.abs(expected).max())


@pytest.mark.parametrize("build", [_aircraft, _drop_rig], ids=["aircraft", "drop_rig"])
def test_kernels_equal_pinocchio_on_random_states(build):
    """forwardKinematics (liMi, oMi, v), rnea with external wrenches (tau, the joint wrenches data.f) and crba (upper
    triangle), both with an armature, to 1e-12 of the largest entry, at ten random states."""
    gm = build()
    model, data = gm.model, gm.data
    tree = kinematic_tree(model)
    nj, nv = model.njoints, model.nv
    limi, omi, velocity = np.zeros((nj, 12)), np.zeros((nj, 12)), np.zeros((nj, 6))
    acceleration, f, tau = np.zeros((nj, 6)), np.zeros((nj, 6)), np.zeros(nv)
    composite, mass = np.zeros((nj, COMPOSITE_COLUMNS)), np.zeros((nv, nv))
    for _ in range(10):
        q, v, a, wrenches = _random_state(model)
        model.armature[:] = RNG.uniform(0.0, 50.0, nv)
        fext = pin.StdVec_Force()
        for w in wrenches:
            fext.append(pin.Force(w))
        pin.forwardKinematics(model, data, q, v)
        forward_kinematics(tree, q, v, limi, omi, velocity)
        for kernel_array, pinocchio_array in (
            (limi, se3_array(data.liMi, nj)),
            (omi, se3_array(data.oMi, nj)),
            (velocity, spatial_array(data.v, nj)),
        ):
            assert _relative(kernel_array[1:], pinocchio_array[1:]) < 1e-12
        expected_tau = pin.rnea(model, data, q, v, a, fext).copy()
        rnea(tree, limi, velocity, v, a, wrenches, model.armature, acceleration, f, tau)
        assert _relative(f[1:], spatial_array(data.f, nj)[1:]) < 1e-12
        assert _relative(tau, expected_tau) < 1e-12
        mass[:] = 0.0
        crba(tree, limi, model.armature, composite, mass)
        expected_mass = np.triu(pin.crba(model, data, q))
        assert _relative(np.triu(mass), expected_mass) < 1e-12
    assert np.abs(f[1:]).max() > 1e4 and np.abs(velocity[2:, 3:]).max() > 1.0  # a real test: loaded, moving
    model.armature[:] = 0.0


def test_pinocchio_adds_the_armature_in_crba():
    """The implicit strut damping (GearForces.implicit_strut_damping) relies on it, the kernel copies it."""
    gm = _drop_rig()
    q = pin.neutral(gm.model)
    plain = pin.crba(gm.model, gm.data, q).copy()
    gm.model.armature[1] = 7.0
    np.testing.assert_allclose(pin.crba(gm.model, gm.data, q) - plain, np.diag(gm.model.armature), atol=1e-9)


def test_unsupported_joint_is_a_clear_error():
    model = pin.Model()
    model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(ValueError, match="'ball' is a JointModelSpherical"):
        kinematic_tree(model)
