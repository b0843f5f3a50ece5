"""Physics checks of the base model (issue 4): statics, drop test, design landing, convergence,
an independent scipy oracle, and the axle-wrench extraction."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from models.flight_data.parameters import G0
from models.gear import (
    MAXIMUM_LANDING_WEIGHT,
    LandingScenario,
    Runway,
    limit_landing,
    load_gear_definition,
    simulate_drop_test,
    simulate_touchdown,
)
from models.gear.dynamics import DEFAULT_TIME_STEP, GearDynamics, integrate
from models.gear.equilibrium import static_equilibrium
from models.gear.gear_forces import GearForces
from models.gear.multibody import build_drop_rig_model, gear_mass
from models.gear.shock_absorber import stroke_at_spring_force
from models.gear.simulation import build_touchdown, extended_stroke

DEFINITION = load_gear_definition()
MAIN = DEFINITION.main_gears["MLG-L"]
DESIGN_LANDING_MASS = MAXIMUM_LANDING_WEIGHT


def design_landing(**changes) -> LandingScenario:
    """CS 25.473 limit landing (lift = weight throughout), half a second: the impact."""
    return limit_landing(**{"duration": 0.5, **changes})


@pytest.fixture(scope="module")
def design_run():
    return simulate_touchdown(design_landing())


def peaks(run) -> np.ndarray:
    """Peak vertical, drag (spin-up), forward (spring-back) and side axle loads of both main gears."""
    return np.array(
        [
            [load[:, 2].max(), -load[:, 0].min(), load[:, 0].max(), np.abs(load[:, 1]).max()]
            for load in run.axle_load.values()
        ]
    )


def test_static_equilibrium_weight_and_gas_law():
    mass, cg = 60000.0, 0.25
    gear_model, forces, q = static_equilibrium(DEFINITION, mass, cg)
    assert forces.normal_force.sum() == pytest.approx(mass * G0, rel=1e-6)
    # rigid-body statics on the solved contact points: lever rule about the CG
    contact_x = {n: forces.contact_point[0, forces.gear_wheels[n]].mean() for n in gear_model.gears}
    cg_x = pin.centerOfMass(gear_model.model, gear_model.data, q)[0]
    nose_share = (cg_x - contact_x["MLG-L"]) / (contact_x["NLG"] - contact_x["MLG-L"])
    nose = forces.normal_force[forces.gear_wheels["NLG"]].sum()
    assert nose == pytest.approx(nose_share * mass * G0, rel=1e-4)
    for name, index in gear_model.gears.items():
        gear = DEFINITION.gears[name]
        tyre_load = forces.normal_force[forces.gear_wheels[name]].sum()
        strut_axis_vertical = gear_model.data.oMi[index.strut_joint].rotation[2, 2]  # cos(strut to vertical)
        strut_load = (tyre_load - gear_mass(gear) * G0) * strut_axis_vertical
        expected = stroke_at_spring_force(gear.shock_absorber, strut_load, 288.15)
        assert q[index.strut_q] == pytest.approx(expected, rel=5e-3)
        assert 0.5 * gear.shock_absorber.stroke < q[index.strut_q] < 0.8 * gear.shock_absorber.stroke


@pytest.mark.parametrize("cg", [0.22, 0.25, 0.28])
def test_static_load_shares_against_equilibrium(cg):
    """Level lever rule on the extended axles vs the solved equilibrium at 60 t: the nose share differs only
    by the neglected static pitch (+-0.3 deg) and stroke along the rake, -3.2 % .. +1.1 % measured (the
    trunnion x positions give +3.8 .. +9.8 %)."""
    mass = 60000.0
    _, forces, _ = static_equilibrium(DEFINITION, mass, cg)
    nose = forces.normal_force[forces.gear_wheels["NLG"]].sum() / (mass * G0)
    assert -0.035 < DEFINITION.static_load_shares(cg)["NLG"] / nose - 1.0 < 0.015


def test_gentle_touchdown_with_the_default_lift_dump_stays_below_the_design_landing(design_run):
    """0.5 m/s level touchdown, LandingScenario lift-dump defaults: the settling onto the struts after
    the dump stays near the static load and below the 3.05 m/s limit landing (v1 defaults: 1.6 x static)."""
    mass, cg = 60000.0, 0.25
    gentle = simulate_touchdown(
        LandingScenario(
            kind="level",
            mass=mass,
            cg_mac=cg,
            pitch=np.radians(6.0),
            roll=0.0,
            yaw=0.0,
            groundspeed=60.0,
            sink_speed=0.5,
            duration=3.0,
        )
    )
    shares = DEFINITION.static_load_shares(cg)
    static_main = (shares["MLG-L"] + shares["MLG-R"]) * mass * G0
    gentle_peak = sum(load[:, 2] for load in gentle.axle_load.values()).max()
    design_peak = sum(load[:, 2] for load in design_run.axle_load.values()).max()
    assert gentle_peak < design_peak
    assert gentle_peak < 1.2 * static_main


def test_drop_test_energy_and_efficiency():
    mass = DEFINITION.static_load_shares(0.25)["MLG-L"] * DESIGN_LANDING_MASS
    drop = simulate_drop_test(MAIN, mass, 3.05, duration=0.4)
    assert 0.7 <= drop.shock_absorber_efficiency <= 0.9  # Currey ch. 5: oleo-pneumatic struts 0.75-0.9
    assert drop.stroke.max() < MAIN.shock_absorber.stroke  # no bottoming at the limit sink speed
    # energy: at the carriage's lowest point the kinetic energy went into strut and tyres
    lowest = int(np.argmin(drop.carriage_height))
    k = slice(0, lowest + 1)
    absorbed = np.trapezoid(drop.strut_force[k], drop.stroke[k]) + np.trapezoid(
        drop.vertical_ground_load[k], drop.tyre_deflection[k]
    )
    assert absorbed == pytest.approx(0.5 * mass * 3.05**2, rel=0.03)


def test_drop_test_conserves_momentum():
    """Vertical momentum of the whole rig changes by the impulse of ground load, lift and weight (the strut
    force, its implicit damping term included, is internal)."""
    mass, sink, lift_ratio = 30000.0, 3.05, 0.9
    gear_model = build_drop_rig_model(MAIN, mass - gear_mass(MAIN))
    forces = GearForces(gear_model, Runway.even(), 288.15)
    model, data = gear_model.model, gear_model.data
    lift = lift_ratio * mass * G0

    def base(tau, q, v, t):
        tau[0] = lift

    index = gear_model.gears[MAIN.name]
    q0 = pin.neutral(model)
    q0[index.strut_q] = extended_stroke(forces, MAIN.name)
    pin.forwardKinematics(model, data, q0)
    q0[0] = 1e-3 - (data.oMi[index.wheel_joints[0]].translation[2] - MAIN.tyre.unloaded_radius)
    v0 = np.zeros(model.nv)
    v0[0] = -sink
    h = 2e-4
    momentum, net_force = [], []

    def record(i, t, q, v, a):
        momentum.append(pin.computeCentroidalMomentum(model, data, q, v).linear[2])
        net_force.append(forces.normal_force.sum() + lift - mass * G0)

    integrate(GearDynamics(forces, base), q0, v0, 0.3, h, record)
    assert not model.armature.any()  # the implicit strut damping's armature is the integrator's, gone after it
    momentum, net_force = np.array(momentum), np.array(net_force)
    assert momentum[0] == pytest.approx(-mass * sink, rel=1e-9)
    # velocity Verlet: p(t_n) = p(0) + h * sum of the mean forces of the steps (trapezoidal impulse)
    impulse = np.concatenate([[0.0], np.cumsum(0.5 * (net_force[:-1] + net_force[1:])) * h])
    np.testing.assert_allclose(momentum - momentum[0], impulse, atol=1e-6 * mass * sink)
    assert momentum[-1] > 0.0  # the strut has stopped the drop and pushes the rig back up


def test_landing_matches_the_drop_test_at_the_effective_mass():
    """Rational method (CS 25.723, Currey ch. 4): in a two-point landing with lift = weight a main gear
    stops the reduced mass ``m/2 k^2 / (k^2 + d^2)`` (pitch radius of gyration k, CG to contact d). With
    frictionless tyres (no spin-up drag and bearing friction) and the airframe controllers released at
    contact, the aircraft's peak main-gear ground load equals the drop test's at that mass."""
    base = DEFINITION
    frictionless = {
        n: dataclasses.replace(g, tyre=dataclasses.replace(g.tyre, friction_static=0.0, friction_sliding=0.0))
        for n, g in base.gears.items()
    }
    free = dataclasses.replace(
        base,
        main_gears={n: frictionless[n] for n in base.main_gears},
        nose_gear=frictionless["NLG"],
        controller=dataclasses.replace(
            base.controller,
            release_duration=1e-3,
            derotation_damping_fraction=0.0,
            roll_damping_fraction=0.0,
            lift_curve_slope_ratio=0.0,
        ),
    )
    pitch = np.radians(3.0)
    run = simulate_touchdown(design_landing(pitch=pitch), free)
    peak = (run.tyre_vertical_force[("MLG-L", 1)] + run.tyre_vertical_force[("MLG-L", 2)]).max()
    gear = free.main_gears["MLG-L"]
    cg_to_axle = base.cg_from_datum(0.25)[0] - (gear.attachment[0] + gear.trunnion_to_axle[0])
    contact_below_cg = -(gear.attachment[2] + gear.trunnion_to_axle[2] - gear.tyre.unloaded_radius)
    d = cg_to_axle * np.cos(pitch) + contact_below_cg * np.sin(pitch)
    k = base.radii_of_gyration[1]
    drop = simulate_drop_test(gear, DESIGN_LANDING_MASS / 2 * k**2 / (k**2 + d**2), 3.05, duration=0.4)
    assert peak == pytest.approx(drop.vertical_ground_load.max(), rel=0.02)


def test_design_landing_spin_up_and_spring_back(design_run):
    run = design_run
    for load in run.axle_load.values():
        i = int(np.argmin(load[:, 0]))  # peak spin-up drag
        assert -load[i, 0] > 0.2 * load[i, 2]  # a real spin-up load ...
        assert -load[i, 0] <= 0.8 * load[i, 2]  # ... within the CS 25.479 friction bound
        # CS 23 Appendix D (c) (NACA TN 863): the dynamic spring-back is the spin-up load reversed
        assert load[:, 0].max() / -load[i, 0] == pytest.approx(1.0, abs=0.15)
    # wheels spun up: rim speed at the effective rolling radius R0 - deflection/3 matches groundspeed
    last = run.time > run.time[-1] - 0.1
    tyre = MAIN.tyre
    radius = tyre.unloaded_radius - run.tyre_vertical_force[("MLG-L", 1)][last] / (3 * tyre.vertical_stiffness)
    rim_speed = run.wheel_speed[("MLG-L", 1)][last] * radius
    assert rim_speed.mean() == pytest.approx(60.0, rel=0.01)


class SpunUp(Exception):
    pass


def test_wheel_spin_up_follows_the_friction_impulse():
    """Sliding at constant friction mu (no relaxation, no rolling resistance, stiff slip), a wheel's spin
    obeys J d(omega)/dt = mu Fz r: spin-up is over when mu/J * integral(Fz r dt) reaches V / R_e."""
    mu = 0.6
    sliding = {
        n: dataclasses.replace(
            g,
            tyre=dataclasses.replace(
                g.tyre,
                friction_static=mu,
                friction_sliding=mu,
                rolling_resistance=0.0,
                longitudinal_slip_stiffness=1e9,
                longitudinal_relaxation_length=0.0,
            ),
        )
        for n, g in DEFINITION.gears.items()
    }
    definition = dataclasses.replace(
        DEFINITION, main_gears={n: sliding[n] for n in DEFINITION.main_gears}, nose_gear=sliding["NLG"]
    )
    scenario = design_landing(sink_speed=2.0, duration=0.2)
    gear_model, forces, base_forces, q0, v0 = build_touchdown(scenario, definition)
    data = gear_model.data
    wheel = gear_model.gears["MLG-L"].wheel_joints[0]
    w = forces.wheel_joints.index(wheel)
    spin_inertia = MAIN.wheel.spin_inertia
    h = 5e-5
    moment_impulse, spin, rim, speed = [0.0], [], [], []

    def record(i, t, q, v, a):
        spin.append(data.v[wheel].angular[1])
        lever = np.linalg.norm(forces.contact_point[:, w] - data.oMi[wheel].translation)
        moment_impulse.append(moment_impulse[-1] + mu * forces.normal_force[w] * lever * h)
        rim.append(MAIN.tyre.unloaded_radius - max(forces.deflection[w], 0.0) / 3.0)
        speed.append((data.oMi[wheel].rotation @ data.v[wheel].linear)[0])  # wheel centre, forward
        if spin[-1] * rim[-1] >= speed[-1] and forces.normal_force[w] > 0:
            raise SpunUp

    with pytest.raises(SpunUp):
        integrate(GearDynamics(forces, base_forces), q0, v0, scenario.duration, h, record)
    spin, predicted = np.array(spin), np.array(moment_impulse[:-1]) / spin_inertia
    assert spin[-1] * rim[-1] == pytest.approx(speed[-1], rel=1e-3)
    assert 0.03 < len(spin) * h < 0.2  # a real spin-up, tens of ms
    np.testing.assert_allclose(spin - spin[0], predicted, rtol=0, atol=5e-3 * spin[-1])


def test_tyre_forces_stay_within_friction_in_every_step_of_spin_up_and_side_load():
    """|F_h| <= mu_static Fz at each wheel in every step of a 5 deg crab + drift touchdown (issue 8: 1.05 Fz)."""
    scenario = design_landing(yaw=np.radians(5.0), lateral_speed=1.5, roll=np.radians(2.0), duration=0.4)
    gear_model, forces, base_forces, q0, v0 = build_touchdown(scenario, DEFINITION)
    mu = forces.tyres.friction_static
    utilisation = []

    def check(i, t, q, v, a):
        horizontal = np.hypot(forces.contact_force[0], forces.contact_force[1])
        assert np.all(horizontal <= mu * forces.normal_force * (1 + 1e-9) + 1e-6)
        loaded = forces.normal_force > 1e4
        utilisation.append((horizontal[loaded] / (mu[loaded] * forces.normal_force[loaded])).max(initial=0.0))

    integrate(GearDynamics(forces, base_forces), q0, v0, scenario.duration, DEFAULT_TIME_STEP, check)
    assert max(utilisation) > 0.85  # the friction limit was reached (spin-up sliding in the crab)


@pytest.mark.parametrize(
    "changes", [{}, dict(yaw=np.radians(5.0), roll=np.radians(3.0), sink_speed=2.0)], ids=["design", "crab-roll"]
)
def test_time_step_convergence(changes):
    """Peaks of the default run (default step and output rate) against a run at 1/32 of the step recorded
    every step (issue 8): vertical, spin-up drag, spring-back and side peaks of both gears within 0.5 %
    (v1.2's semi-implicit Euler at 0.4 ms: spring-back 0.95 % off in the crab-roll landing)."""
    scenario = design_landing(duration=0.35, **changes)
    default = simulate_touchdown(scenario)
    assert default.info["integrator"] == "velocity_verlet"
    reference = simulate_touchdown(scenario, time_step=default.info["time_step"] / 32, output_rate=None)
    p, r = peaks(default), peaks(reference)
    significant = r > 0.05 * r.max()  # |Fy| of a level landing is round-off
    assert significant.sum() >= 6
    error = np.abs(p / r - 1.0)
    assert np.all((error <= 0.005) | ~significant), error


def test_result_contract(design_run):
    run = design_run
    n = run.time.size
    assert run.model_version == DEFINITION.version
    assert run.cg_position.shape == (n, 3) and run.attitude.shape == (n, 4)
    np.testing.assert_allclose(np.linalg.norm(run.attitude, axis=1), 1.0)
    for array in (run.velocity, run.angular_velocity, run.acceleration, run.angular_acceleration):
        assert array.shape == (n, 3) and np.all(np.isfinite(array))
    assert set(run.strut_stroke) == {"MLG-L", "MLG-R"} and set(run.axle_load) == {"MLG-L", "MLG-R"}
    assert set(run.wheel_speed) == set(run.tyre_vertical_force) == {(p, k) for p in ("MLG-L", "MLG-R") for k in (1, 2)}
    loaded = np.flatnonzero(run.tyre_vertical_force[("MLG-L", 1)] > 0)
    assert run.first_contact_time == pytest.approx(run.time[loaded[0]], abs=2 * run.info["output_interval"])
    # classical acceleration is the derivative of the world velocity, rotated to the body
    rotation = np.array([pin.Quaternion(q).toRotationMatrix() for q in run.attitude])
    world_velocity = np.einsum("nij,nj->ni", rotation, run.velocity)
    derivative = np.gradient(world_velocity, run.time, axis=0)
    body = np.einsum("nji,nj->ni", rotation, derivative)
    np.testing.assert_allclose(body[5:-5], run.acceleration[5:-5], atol=0.05 * np.abs(run.acceleration).max())


def test_rigid_gear_drop_against_scipy_ode():
    """Nose gear (rigid) in the drop rig, linear tyre, no slip, no friction: a 2-DOF ODE written here from
    eq. 9 and the gas and orifice laws (polytropic gas, Bernoulli orifice), integrated by LSODA."""
    gear = DEFINITION.nose_gear
    sa, tyre = gear.shock_absorber, gear.tyre
    mass, sink, lift_ratio = 4000.0, 2.0, 0.8
    drop = simulate_drop_test(gear, mass, sink, lift_ratio=lift_ratio, duration=0.5, time_step=2.5e-4)

    unsprung = gear.sliding_mass + 2 * gear.wheel.mass
    carriage = mass - unsprung
    rho, area = sa.oil_density, sa.hydraulic_area

    def strut_force(s, rate):
        closed = min(max(s, 0.0), sa.stroke)
        gas_pressure = (
            sa.gas_pressure_extended
            * (sa.gas_volume_extended / (sa.gas_volume_extended - sa.piston_area * closed)) ** sa.polytropic_exponent
        )
        orifice = sa.compression_orifice_area[0] if rate > 0 else sa.recoil_orifice_area[0]
        jet = area * rate / (sa.discharge_coefficient * orifice)  # continuity through the orifice
        oil = 0.5 * rho * jet * abs(jet) * area  # Bernoulli pressure drop on the hydraulic area
        stop = min(0.0, sa.stop_stiffness * s + sa.stop_damping * rate) if s < 0 else 0.0
        return (gas_pressure - sa.atmospheric_pressure) * sa.piston_area + oil + stop

    def rhs(t, y):
        z_c, s, vz_c, rate = y
        axle_height = z_c - gear.extended_length + s
        deflection = tyre.unloaded_radius - axle_height
        tyre_force = (
            2 * max(0.0, tyre.vertical_stiffness * deflection - tyre.vertical_damping * (vz_c + rate))
            if deflection > 0
            else 0.0
        )
        f_sa = strut_force(s, rate)
        acc_c = (-carriage * G0 + lift_ratio * mass * G0 + f_sa) / carriage
        acc_axle = (-unsprung * G0 - f_sa + tyre_force) / unsprung
        return [vz_c, rate, acc_c, acc_axle - acc_c]

    hanging = -(strut_force(0.0, 0.0) + unsprung * G0) / sa.stop_stiffness  # on the extension stop
    assert drop.stroke[0] == pytest.approx(hanging, rel=1e-9)
    y0 = [drop.carriage_height[0], drop.stroke[0], -sink, 0.0]
    oracle = solve_ivp(rhs, (0.0, 0.5), y0, method="LSODA", rtol=1e-10, atol=1e-12, max_step=1e-4, dense_output=True)
    stroke = oracle.sol(drop.time)[1]
    assert np.abs(drop.stroke - stroke).max() < 0.005 * stroke.max()
    assert drop.carriage_height == pytest.approx(oracle.sol(drop.time)[0], abs=1e-3)


def test_axle_load_equals_tyre_forces_minus_wheel_inertia():
    """The axle load from rnea joint wrenches against a hand Newton-Euler sum over the wheels."""
    scenario = design_landing(yaw=np.radians(4.0), roll=np.radians(2.0), lateral_speed=1.0, duration=0.3)
    gear_model, forces, base_forces, q0, v0 = build_touchdown(scenario, DEFINITION)
    dynamics = GearDynamics(forces, base_forces)
    model, data = gear_model.model, gear_model.data
    checked = set()

    def check(i, t, q, v, a):
        for name in {"MLG-L", "MLG-R"} - checked:
            index = gear_model.gears[name]
            axle_load = -dynamics.joint_wrenches(q, v, a, [index.axle_joint])[0]
            pin.forwardKinematics(model, data, q, v, a)  # the wheel kinematics of that state for the hand sum
            axle = data.oMi[index.axle_joint]
            force, moment = np.zeros(3), np.zeros(3)
            for k, joint in enumerate(index.wheel_joints):
                w = forces.gear_wheels[name][k]
                inertia = model.inertias[joint]
                rotation = data.oMi[joint].rotation
                centre = data.oMi[joint].translation
                acc = pin.getClassicalAcceleration(model, data, joint, pin.LOCAL_WORLD_ALIGNED)
                omega = pin.getVelocity(model, data, joint, pin.LOCAL_WORLD_ALIGNED).angular
                inertia_world = rotation @ inertia.inertia @ rotation.T
                body_force = inertia.mass * (np.array([0.0, 0.0, -G0]) - acc.linear)
                body_moment = -(inertia_world @ acc.angular + np.cross(omega, inertia_world @ omega))
                tyre_force = forces.contact_force[:, w]
                force += tyre_force + body_force
                moment += (
                    np.cross(forces.contact_point[:, w] - axle.translation, tyre_force)
                    + forces.contact_moment[:, w]
                    + np.cross(centre - axle.translation, body_force)
                    + body_moment
                )
            expected = np.concatenate([axle.rotation.T @ force, axle.rotation.T @ moment])
            if expected[2] < 5e4 or abs(forces.slip_ratio[forces.gear_wheels[name]]).max() < 0.1:
                continue  # check while loaded and spinning up
            np.testing.assert_allclose(axle_load, expected, rtol=1e-6, atol=1e-6 * np.abs(expected).max())
            assert np.all(np.abs(expected[[0, 1, 2, 3, 5]]) > 1.0)  # My ~ 0: free wheels, no brake
            checked.add(name)

    integrate(dynamics, q0, v0, scenario.duration, 5e-4, check)
    assert checked == {"MLG-L", "MLG-R"}


def test_temperature_changes_the_static_stroke():
    cold = static_equilibrium(DEFINITION, 55000.0, 0.25, ambient_temperature=263.15)
    hot = static_equilibrium(DEFINITION, 55000.0, 0.25, ambient_temperature=313.15)
    index = cold[0].gears["MLG-L"]
    assert cold[2][index.strut_q] > hot[2][index.strut_q] + 0.01


def test_first_contact_is_detected_in_the_step_it_happens():
    """Controllers switch to the ground laws at the first evaluation with a loaded main tyre (v1.1: a step later)."""
    run = simulate_touchdown(design_landing(duration=0.06), output_rate=None)
    loaded = sum(run.tyre_vertical_force.values()) > 0.0
    assert run.first_contact_time == run.time[np.flatnonzero(loaded)[0]]
