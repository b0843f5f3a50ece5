"""Component laws against closed forms and textbook results (no multibody)."""

import dataclasses
import json

import numpy as np
import pytest
from scipy.signal import welch

from models.gear import Runway, kernels, load_gear_definition, shipped_runways
from models.gear.definition import DEFAULT_DEFINITION
from models.gear.flexibility import Flexibility, cantilever_tip_stiffness, natural_frequencies
from models.gear.gear_forces import tip_mass_matrix
from models.gear.kinematics import euler_from_quaternion, euler_from_rotation, rotation_from_euler
from models.gear.multibody import build_aircraft_model, gear_mass, strut_rotation
from models.gear.runway import synthetic_rough_profile
from models.gear.shock_absorber import ShockAbsorber, polytropic_spring_force, stroke_at_spring_force
from models.gear.tyre import TyreArrays, fiala_forces, vertical_force

DEFINITION = load_gear_definition()
MAIN = DEFINITION.main_gears["MLG-L"]


def _numeric_leaves(node, prefix=""):
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _numeric_leaves(value, f"{prefix}{key}.")
    elif isinstance(node, (int, float, list)):
        yield prefix[:-1]


def test_every_parameter_has_a_source():
    data = json.loads(DEFAULT_DEFINITION.read_text())
    sections = {k: v for k, v in data.items() if k in ("airframe", "main_gear", "nose_gear", "controller")}
    leaves = set(_numeric_leaves(sections))
    assert leaves - set(data["sources"]) == set()
    assert set(data["sources"]) - leaves == set()
    assert DEFINITION.version == data["version"]


def test_datum_geometry_and_static_shares():
    mac = DEFINITION.mean_aerodynamic_chord
    np.testing.assert_allclose(DEFINITION.cg_from_datum(0.25) - DEFINITION.cg_from_datum(0.22), [-0.03 * mac, 0, 0])
    left, right = DEFINITION.main_gear_attachment("MLG-L"), DEFINITION.main_gear_attachment("MLG-R")
    assert left[1] == -right[1] and abs(left[1] - right[1] - 7.59) < 1e-9  # A320 track
    assert abs(DEFINITION.nose_gear_attachment[0] - left[0] - 12.64) < 1e-9  # A320 wheelbase
    for cg in (0.22, 0.28):  # A320 ACAP: nose gear carries 5-10 % of the weight
        assert 0.05 < DEFINITION.static_load_shares(cg)["NLG"] < 0.10
    for gear in DEFINITION.gears.values():  # the axle the lever rule uses is the multibody model's
        axis = strut_rotation(gear.rake_angle)[:, 2]
        np.testing.assert_allclose(gear.trunnion_to_axle, -gear.extended_length * axis, atol=1e-12)
    radius = DEFINITION.rolling_radius(60000.0, 0.25)["MLG-L"]
    assert MAIN.tyre.unloaded_radius - 0.04 < radius < MAIN.tyre.unloaded_radius


def test_gas_spring_table_is_a_polytropic_process_charged_at_constant_volume():
    """Invariants of the gas, not the model's formula: ``p V^n`` constant along the stroke (polytropic
    compression), the extended pressure proportional to absolute temperature (fixed charge)."""
    p = MAIN.shock_absorber
    pressures = {}
    for temperature in (248.15, 288.15, 303.15):
        sa = ShockAbsorber(p, temperature)
        stroke = np.linspace(0.0, p.stroke, 37)
        pressure = np.array([sa.spring_force(s) for s in stroke]) / p.piston_area + p.atmospheric_pressure
        invariant = pressure * (p.gas_volume_extended - p.piston_area * stroke) ** p.polytropic_exponent
        np.testing.assert_allclose(invariant, invariant[0], rtol=2e-3)  # table interpolation only
        pressures[temperature] = pressure[0]
    assert pressures[303.15] / pressures[248.15] == pytest.approx(303.15 / 248.15, rel=1e-9)
    assert pressures[288.15] == pytest.approx(p.gas_pressure_extended, rel=1e-9)  # charged at the reference
    force = 250e3
    assert polytropic_spring_force(p, stroke_at_spring_force(p, force, 300.0), 300.0) == pytest.approx(force)


@pytest.mark.parametrize("temperature", [203.15, 353.15])
def test_gas_spring_outside_the_temperature_table_is_extrapolated_with_a_warning(temperature):
    """-70 degC and +80 degC lie outside the -50..+70 degC table: warned and extrapolated, never clamped
    (the fixed charge makes the force linear in T, so extrapolation is exact)."""
    p = MAIN.shock_absorber
    with pytest.warns(RuntimeWarning, match="outside the table"):
        sa = ShockAbsorber(p, temperature)
    extended_pressure = sa.spring_force(0.0) / p.piston_area + p.atmospheric_pressure
    assert extended_pressure == pytest.approx(p.gas_pressure_extended * temperature / p.reference_temperature)


def test_orifice_force_is_the_bernoulli_pressure_drop_of_the_displaced_oil():
    """Continuity ``Q = A_h v`` through ``C_d A_o``: ``dp = rho/2 (Q / (C_d A_o))^2``, force ``dp A_h``."""
    p = MAIN.shock_absorber
    sa = ShockAbsorber(p, 288.15)

    def bernoulli_force(orifice_area, rate):
        jet_velocity = p.hydraulic_area * abs(rate) / (p.discharge_coefficient * orifice_area)
        return np.sign(rate) * 0.5 * p.oil_density * jet_velocity**2 * p.hydraulic_area

    assert sa.damping_force(0.1, 2.0) == pytest.approx(bernoulli_force(7.0e-4, 2.0))  # before the metering pin
    assert sa.damping_force(0.33, 1.0) == pytest.approx(bernoulli_force(3.5e-4, 1.0), rel=1e-2)  # metered
    assert sa.damping_force(0.1, -0.2) == pytest.approx(bernoulli_force(1.0e-4, -0.2))  # recoil orifice


def bearing_statics(p, stroke, fx, fy, mx, my):
    """Sliding-tube free body as a linear system: bearing reactions (upper, lower) from force and moment
    equilibrium in the x-z and y-z planes, N."""
    lever = p.sliding_length_extended - stroke  # lower bearing above the axle
    separation = p.bearing_separation_extended + stroke  # upper bearing above the lower one
    upper, lower = np.zeros(2), np.zeros(2)
    for k, (force, moment) in enumerate(((fx, my), (fy, mx))):
        # position vectors from the lower bearing: upper (0, 0, d), axle (0, 0, -l); moment (r x F) about the
        # lower bearing of a force f along the plane's axis at height z: +z f about y (x-z), -z f about x (y-z)
        arm = 1.0 if k == 0 else -1.0
        a = np.array([[1.0, 1.0], [arm * separation, 0.0]])
        b = np.array([-force, -(moment + arm * (-lever) * force)])
        upper[k], lower[k] = np.linalg.solve(a, b)
    return np.hypot(*upper), np.hypot(*lower)


@pytest.mark.parametrize(
    "wrench", [(1e5, 0, 0, 0), (0, 8e4, 0, 0), (6e4, -3e4, 2e4, -4e4), (0, 5e4, 0.55 * 5e4, 0)], ids=str
)
def test_bearing_friction_from_the_full_axle_wrench(wrench):
    p = MAIN.shock_absorber
    sa = ShockAbsorber(p, 288.15)
    stroke = 0.2
    upper, lower = bearing_statics(p, stroke, *wrench)
    expected = p.bearing_friction * (upper + lower) * np.tanh(0.5 / p.friction_velocity_scale)
    assert sa.friction_force(stroke, 0.5, *wrench) == pytest.approx(expected, rel=1e-12)
    assert sa.friction_force(stroke, 0.0, *wrench) == 0.0
    if wrench[1:] == (0, 0, 0):  # a pure force: Currey's (2 l + d) / d
        lever, separation = p.sliding_length_extended - stroke, p.bearing_separation_extended + stroke
        assert upper + lower == pytest.approx(wrench[0] * (2 * lever + separation) / separation)


def test_a_side_load_at_the_tyre_contact_loads_the_bearings_more_than_at_the_axle():
    """A side force at the contact a radius R below the axle arrives with the moment Mx = R Fy (issue 8)."""
    sa = ShockAbsorber(MAIN.shock_absorber, 288.15)
    side = 5e4
    at_axle = sa.friction_force(0.2, 1.0, 0.0, side)
    at_contact = sa.friction_force(0.2, 1.0, 0.0, side, 0.55 * side, 0.0)
    assert at_contact > 1.3 * at_axle


def test_end_stops_act_only_beyond_the_travel():
    p = MAIN.shock_absorber
    sa = ShockAbsorber(p, 288.15)
    for stroke in (0.0, 0.1, p.stroke):  # on the boundaries and inside: no stop force at any rate
        for rate in (-2.0, 0.0, 2.0):
            assert sa.limit_force(stroke, rate) == 0.0
    assert sa.limit_force(-0.001, 0.0) == pytest.approx(-p.stop_stiffness * 0.001)
    assert sa.limit_force(p.stroke + 0.001, 0.0) == pytest.approx(p.stop_stiffness * 0.001)
    # a stop pushes, never pulls: leaving it faster than k/c times the penetration (balanced) gives no force
    leaving = 2.0 * p.stop_stiffness * 0.001 / p.stop_damping
    assert sa.limit_force(-0.001, leaving) == 0.0
    assert sa.limit_force(p.stroke + 0.001, -leaving) == 0.0
    assert sa.limit_force(-0.001, 0.5) == pytest.approx(-p.stop_stiffness * 0.001 + p.stop_damping * 0.5)
    assert sa.limit_force(p.stroke + 0.001, 0.5) == pytest.approx(p.stop_stiffness * 0.001 + p.stop_damping * 0.5)


def tabulated(**laws) -> ShockAbsorber:
    """The main strut's travel, friction and stops with a tabulated spring and damping law."""
    base = {f: None for f in ("piston_area", "gas_pressure_extended", "gas_volume_extended")}
    p = dataclasses.replace(MAIN.shock_absorber, model="tabulated", **base, **laws)
    return ShockAbsorber(p, 288.15)


def test_tabulated_spring_table_is_linear_between_points_and_extrapolated_beyond():
    """Two points (0.1 m, 50 kN), (0.3 m, 150 kN): the straight line through them, 500 kN/m, on the whole travel
    (below 0.1 m down to 0 N at zero stroke, beyond 0.3 m up to 235 kN at 0.47 m); no temperature effect."""
    sa = tabulated(spring_table_stroke=(0.1, 0.3), spring_table_force=(5e4, 1.5e5), damping_law="linear",
                   damping_table_stroke=(0.0,), compression_damping=(1e4,), rebound_damping=(1e5,))  # fmt: skip
    for stroke in (0.0, 0.05, 0.1, 0.2, 0.3, 0.4, MAIN.shock_absorber.stroke):
        assert sa.spring_force(stroke) == pytest.approx(5e4 + 5e5 * (stroke - 0.1), abs=1e-6)


@pytest.mark.parametrize("law", ["linear", "square"])
def test_tabulated_damping_laws_with_separate_compression_and_rebound(law):
    """Constant coefficients (one station): F = c v (linear) or c v |v| (square), c by the sense of the rate;
    a linear spring F = F0 + k s."""
    sa = tabulated(spring_preload=2e4, spring_stiffness=4e5, damping_law=law, damping_table_stroke=(0.0,),
                   compression_damping=(1e4,), rebound_damping=(8e4,))  # fmt: skip
    assert sa.spring_force(0.25) == pytest.approx(2e4 + 4e5 * 0.25)
    for rate, coefficient in ((1.5, 1e4), (-0.5, 8e4)):
        speed_term = abs(rate) if law == "square" else 1.0
        assert sa.damping_force(0.2, rate) == pytest.approx(coefficient * rate * speed_term)
        assert sa.stroke_rate_derivative(0.2, rate, 0.0) == pytest.approx(
            coefficient * speed_term * (1 + (law == "square"))
        )


def test_tabulated_damping_table_against_stroke():
    """Coefficients at stations 0.1 and 0.3 m: linear between them, held beyond (checked more than one
    lookup-grid cell, 5 mm, from the stations, where the resampled table is exact)."""
    sa = tabulated(spring_preload=0.0, spring_stiffness=1e5, damping_law="linear", damping_table_stroke=(0.1, 0.3),
                   compression_damping=(1e4, 3e4), rebound_damping=(5e4, 5e4))  # fmt: skip
    for stroke, expected in ((0.0, 1e4), (0.05, 1e4), (0.15, 1.5e4), (0.2, 2e4), (0.25, 2.5e4), (0.4, 3e4)):
        assert sa.damping_force(stroke, 1.0) == pytest.approx(expected, rel=1e-9)


def test_a_strut_without_a_spring_law_is_refused():
    with pytest.raises(ValueError, match="spring"):
        tabulated(damping_law="linear", damping_table_stroke=(0.0,), compression_damping=(1e4,), rebound_damping=(1e4,))
    with pytest.raises(ValueError, match="unknown shock-absorber model"):
        ShockAbsorber(dataclasses.replace(MAIN.shock_absorber, model="magnetorheological"), 288.15)


@pytest.mark.parametrize(
    "stroke, rate", [(0.2, 1.5), (0.3, -0.4), (0.2, 0.004), (-0.002, -0.3), (MAIN.shock_absorber.stroke + 0.002, 0.5)]
)
def test_stroke_rate_derivative_is_the_slope_of_the_strut_force(stroke, rate):
    """dF_SA/dv (the integrator's implicit strut damping) against a central difference of F_SA: orifice,
    bearing friction near zero rate (tanh), and each end stop while engaged."""
    sa = ShockAbsorber(MAIN.shock_absorber, 288.15)
    wrench = (4e4, -2e4, 1e4, -3e4)
    dv = 1e-7
    slope = (sa.force(stroke, rate + dv, *wrench) - sa.force(stroke, rate - dv, *wrench)) / (2 * dv)
    assert sa.stroke_rate_derivative(stroke, rate, *wrench) == pytest.approx(slope, rel=1e-5)


def test_flexibility_is_the_textbook_cantilever_with_modal_damping():
    p = MAIN.flexibility
    length = 1.7
    k = cantilever_tip_stiffness(p, length)[0]
    force = 1e4
    u = np.linalg.solve(k, [force, 0, 0, 0, 0])  # tip force along x, no moment
    assert u[0] == pytest.approx(force * length**3 / (3 * p.bending_stiffness_fore_aft))
    assert u[3] == pytest.approx(-force * length**2 / (2 * p.bending_stiffness_fore_aft))
    u = np.linalg.solve(k, [0, force, 0, 0, 0])
    assert u[1] == pytest.approx(force * length**3 / (3 * p.bending_stiffness_lateral))
    assert u[2] == pytest.approx(force * length**2 / (2 * p.bending_stiffness_lateral))
    assert np.linalg.solve(k, [0, 0, 0, 0, 1e3])[4] == pytest.approx(1e3 * length / p.torsional_stiffness)
    gear_model = build_aircraft_model(DEFINITION, 60000.0, 0.25)
    tip = tip_mass_matrix(gear_model, "MLG-L")
    table = Flexibility(p, MAIN.extended_length, MAIN.shock_absorber.stroke, tip)
    k_mid, c_mid = table.matrices(MAIN.extended_length - length)
    np.testing.assert_allclose(k_mid, k, rtol=5e-3)
    # every mode of the clamped gear decays at the damping ratio: poles of the first-order system
    n = 5
    system = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(tip, k_mid), -np.linalg.solve(tip, c_mid)]])
    poles = np.linalg.eigvals(system)
    np.testing.assert_allclose(-poles.real / np.abs(poles), p.damping_ratio, rtol=1e-3)  # C(s) interpolated
    # the fore-aft tip mass is the bodies': wheels (free to spin), sliding tube, condensed strut mass
    assert tip[0, 0] == pytest.approx(gear_mass(MAIN))
    # gear walk (lowest mode, fully extended) in the 10-20 Hz band of transport main gears (JSON source)
    extended = cantilever_tip_stiffness(p, MAIN.extended_length)[0]
    assert 10.0 < natural_frequencies(tip, extended)[0] / (2 * np.pi) < 20.0


def test_runway_kinds():
    bump = Runway.from_spec("1-cosine:position=420,length=10,height=0.03")
    assert bump.elevation(425.0) == pytest.approx(0.03)
    assert bump.elevation(419.0) == 0.0 and bump.elevation(431.0) == 0.0
    _, slope_x = bump.surface(np.array([422.5]))
    assert slope_x[0] == pytest.approx(0.03 / 2 * 2 * np.pi / 10, rel=2e-3)  # max slope of the bump
    assert Runway.from_spec("even").elevation(np.array([1.0, 2.0]), np.array([0.0, 3.0])).tolist() == [0.0, 0.0]
    assert shipped_runways() == ["synthetic_rough_iso_a", "synthetic_rough_iso_b"]
    rough = Runway.from_spec("synthetic_rough_iso_b")
    assert 0.005 < np.std(rough.elevation_profile) < 0.015


def test_synthetic_roughness_has_the_model_psd():
    g0, spacing = 64e-6, 0.2
    _, h = synthetic_rough_profile(4000.0, spacing, g0, seed=3, spatial_frequency_range=(0.01, 1.0))
    n, psd = welch(h, fs=1 / spacing, nperseg=4096)
    band = (n > 0.03) & (n < 0.6)
    slope, intercept = np.polyfit(np.log(n[band]), np.log(psd[band]), 1)
    assert slope == pytest.approx(-2.0, abs=0.15)
    assert np.exp(intercept + slope * np.log(0.1)) == pytest.approx(g0, rel=0.25)


def test_euler_convention():
    rotation = rotation_from_euler(0.05, 0.1, -0.03)
    np.testing.assert_allclose(euler_from_rotation(rotation), [0.05, 0.1, -0.03])
    assert rotation_from_euler(0.0, 0.1, 0.0)[2, 0] > 0  # nose up: body x points up
    assert rotation_from_euler(0.1, 0.0, 0.0)[2, 1] > 0  # right wing down: left wing (y) up
    assert rotation_from_euler(0.0, 0.0, 0.1)[1, 0] < 0  # nose right: body x toward -y
    import pinocchio as pin

    quaternion = pin.Quaternion(rotation).coeffs()
    np.testing.assert_allclose(euler_from_quaternion(quaternion), [0.05, 0.1, -0.03])


TYRES = TyreArrays.stack([MAIN.tyre])
TYRE_ROW = np.array([getattr(TYRES, c)[0] for c in kernels.TYRE_COLUMNS])
T = MAIN.tyre


def numpy_fiala(fz, kappa, alpha):
    fx, fy, mz = fiala_forces(TYRES, np.array([fz]), np.array([kappa]), np.array([alpha]))
    return fx[0], fy[0], mz[0]


def compiled_fiala(fz, kappa, alpha):
    return kernels.fiala(TYRE_ROW, fz, kappa, alpha)


FIALA = pytest.mark.parametrize("fiala", [numpy_fiala, compiled_fiala], ids=["numpy", "numba"])


def friction_at(fz, kappa, tan_alpha=0.0):
    """U Fz of the Fiala model (method.md sec. 2), N."""
    slip = min(1.0, np.hypot(kappa, tan_alpha))
    return (T.friction_static - (T.friction_static - T.friction_sliding) * slip) * fz


@FIALA
@pytest.mark.parametrize("kappa", [-1e-3, 2e-3])
def test_fiala_longitudinal_linear_region(fiala, kappa):
    fx, fy, _ = fiala(150e3, kappa, 0.0)
    assert fx == pytest.approx(T.longitudinal_slip_stiffness * kappa)  # definition of the slip stiffness
    assert fy == 0.0


@FIALA
def test_fiala_longitudinal_curve_is_continuous_and_stays_below_sliding_friction(fiala):
    fz = 150e3
    critical = 0.05  # kappa* = U(kappa*) Fz / (2 C_s), fixed point
    for _ in range(60):
        critical = friction_at(fz, critical) / (2 * T.longitudinal_slip_stiffness)
    below, above = fiala(fz, -critical * (1 - 1e-9), 0.0)[0], fiala(fz, -critical * (1 + 1e-9), 0.0)[0]
    assert below == pytest.approx(above, rel=1e-6)  # the two branches meet at half the friction limit
    assert -below == pytest.approx(0.5 * friction_at(fz, critical), rel=1e-6)
    assert T.friction_sliding * fz * 0.9 < abs(fiala(fz, -1.0, 0.0)[0]) < T.friction_sliding * fz  # locked wheel


@FIALA
def test_fiala_lateral_and_aligning_moment(fiala):
    fz = 150e3
    ca, width = T.cornering_stiffness, T.width
    alpha = 1e-6
    _, fy, mz = fiala(fz, 0.0, alpha)
    assert fy == pytest.approx(-ca * alpha, rel=1e-4)  # cornering stiffness
    # small-slip aligning stiffness of the Fiala (brush) tyre: Mz = C_alpha w alpha / 3, pneumatic trail w / 3
    assert mz == pytest.approx(ca * width * alpha / 3.0, rel=1e-4)
    # largest aligning moment where H = 3/4 (d/dH (1 - H) H^3 = 0): 27/256 U Fz w
    alphas = np.linspace(1e-4, 0.2, 4001)
    moments = np.array([fiala(fz, 0.0, a)[2] for a in alphas])
    at_peak = alphas[np.argmax(moments)]
    assert moments.max() == pytest.approx(27.0 / 256.0 * friction_at(fz, 0.0, np.tan(at_peak)) * width, rel=2e-3)
    _, fy, mz = fiala(fz, 0.0, 0.5)  # full sliding: the whole friction limit, no aligning moment
    assert fy == pytest.approx(-friction_at(fz, 0.0, np.tan(0.5))) and mz == 0.0


@FIALA
def test_fiala_combined_slip_stays_on_the_friction_circle(fiala):
    """Locked wheel in a 0.5 rad yaw: the combined slip saturates (1), the resultant is sliding friction."""
    fz = 150e3
    fx, fy, _ = fiala(fz, -1.0, 0.5)
    assert np.hypot(fx, fy) == pytest.approx(T.friction_sliding * fz, rel=1e-9)
    fx, fy, _ = fiala(fz, -0.3, np.radians(5.0))  # spin-up in a 5 deg crab (issue 8: 1.05 Fz before)
    assert np.hypot(fx, fy) == pytest.approx(friction_at(fz, 0.3, np.tan(np.radians(5.0))), rel=1e-9)


def test_vertical_force_starts_at_contact():
    """No load at zero deflection whatever the rate (contact starts inside the tyre), none in the air, no adhesion."""
    assert vertical_force(TYRES, np.array([0.0]), np.array([5.0]))[0] == 0.0
    assert vertical_force(TYRES, np.array([-0.01]), np.array([5.0]))[0] == 0.0
    assert vertical_force(TYRES, np.array([0.01]), np.array([-100.0]))[0] == 0.0
    assert vertical_force(TYRES, np.array([0.01]), np.array([0.0]))[0] == pytest.approx(0.01 * T.vertical_stiffness)


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=200, deadline=None)
@given(
    fz=st.floats(0.0, 3e5),
    kappa=st.floats(-1.0, 1.0),
    alpha=st.floats(-0.5, 0.5),
)
def test_fiala_forces_are_bounded_and_oppose_slip(fz, kappa, alpha):
    for fiala in (numpy_fiala, compiled_fiala):
        fx, fy, mz = fiala(fz, kappa, alpha)
        assert np.hypot(fx, fy) <= friction_at(fz, kappa, np.tan(alpha)) * (1 + 1e-12) + 1e-9
        assert fx * kappa >= 0.0  # traction follows the slip ratio sign (drag while spinning up)
        assert fy * alpha <= 0.0  # side force opposes the sideways sliding
        assert mz * alpha >= 0.0
