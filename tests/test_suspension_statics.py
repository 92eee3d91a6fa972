"""Statics and small-amplitude dynamics of the suspension components."""
import casadi as ca
import numpy as np
import pytest

from ridsim_sym.components import (BogieStation, Hull, HydrogasLaw, InclinedUnit, OutboardShock,
                                   PerpendicularStation, PointContactWheel, SuspendedSeat,
                                   TrailingArmStation, UnitLaw, UnsprungStation, VerticalStation,
                                   WalkingBeamStation, course)
from ridsim_sym.core import Model
from ridsim_sym.solvers import build, natural_modes, simulate, static_equilibrium

G = 9.81
R_W = 0.3
K_WHEEL = 6.0e5
JOUNCE_CLEARANCE = np.radians(26.0)    # Table 5.2: upper bump stop 26° from the zero-force angle


def mixed_vehicle():
    """One of every station type on one hull, front to back, with point-contact wheels."""
    m = Model("mixed")
    hull = Hull(m, 3000.0, 6000.0, y_cg0=1.0, x_cg0=-3.0, speed=3.0)
    flat = course("flat")
    unit = UnitLaw(k=1.0e5, c=4.0e3)
    torsion = UnitLaw(k=9884.0, c=150.0, upper_limit=np.radians(26), lower_limit=0.0,
                      upper_rate=133520.0, lower_rate=133520.0)
    stations = [
        TrailingArmStation(hull, 1, 2.3, -0.5, 0.317, np.radians(40), 110.0, 5.0, torsion,
                           InclinedUnit(1.8, -0.4, 0.284, np.radians(39), UnitLaw(c=3e3))),
        VerticalStation(hull, 2, 1.5, -0.3, R_W, 100.0, unit),
        PerpendicularStation(hull, 3, 0.8, R_W - 1.0, 100.0, unit),
        WalkingBeamStation(hull, 4, 0.0, R_W - 1.0, 200.0, 30.0, 0.35, -0.35, unit,
                           UnitLaw(k=0.0, c=200.0, upper_limit=np.radians(20),
                                   lower_limit=-np.radians(20), upper_rate=4e5, lower_rate=4e5),
                           [OutboardShock(0.5, -0.4, 0.35, UnitLaw(c=2e3))], wheel_numbers=(4, 5)),
        BogieStation(hull, 6, -1.2, -0.5, 40.0, 0.4, -0.4, R_W - 0.5, (100.0, 100.0),
                     (unit, unit), UnitLaw(k=0.0, c=200.0, upper_limit=np.radians(20),
                                           lower_limit=-np.radians(20), upper_rate=4e5,
                                           lower_rate=4e5), wheel_numbers=(6, 7)),
        UnsprungStation(hull, 8, -2.1, R_W - 1.0, 100.0),
    ]
    SuspendedSeat(hull, 1.2, 0.3, 0.1, 90.0, UnitLaw(k=3.0e4, c=1.0e3))
    for station in stations:
        for wheel in station.wheels:
            PointContactWheel(m, f"w{wheel.number}", wheel.center, R_W, K_WHEEL, 3e3, flat)
    masses = 3000.0 + 110.0 + 100.0 + 100.0 + 200.0 + 200.0 + 100.0 + 90.0
    return m, masses


@pytest.fixture(scope="module")
def mixed():
    model, mass = mixed_vehicle()
    return build(model, compile_c=False), mass        # 0.5 s at rest: a compile would cost more


def test_mixed_vehicle_settles_and_its_wheel_loads_carry_the_weight(mixed):
    model, mass = mixed
    p = model.p()
    settled = static_equilibrium(model, p)
    assert settled.residual < 1e-9
    from ridsim_sym.solvers.simulate import evaluate_outputs
    n = model.n
    out = evaluate_outputs(model, np.zeros(1), settled.q[:, None], np.zeros((n, 1)),
                           np.zeros((n, 1)), p)
    loads = [out[f"w{k}_force"][0] for k in range(1, 9)]
    assert sum(loads) == pytest.approx(mass * G, rel=1e-9)
    assert min(loads) > 0.0                                  # every wheel on the ground
    modes = natural_modes(model, p, settled.q)
    assert np.all(modes.f_hz > 0.3) and len(modes.f_hz) == n
    result = simulate(model, p, settled.q, 0.5, max_step=0.02)
    np.testing.assert_allclose(result.q[-1], settled.q, atol=1e-6)   # flat ground: stays put


def held_hull(m):
    """A hull of 1e9 kg held by 1e14 N/m springs: the component under test moves it by < 1e-9."""
    hull = Hull(m, 1e9, 1e9, y_cg0=1.0, x_cg0=0.0)
    for coordinate in (hull.bounce, hull.pitch):
        m.element(f"hold_{coordinate.name}", coordinate.q, 1e14 * coordinate.q)
    return hull


def torsion_only(upper=JOUNCE_CLEARANCE, lower=0.0, rate=133520.0):
    """A held hull with one trailing arm: the torsion law alone."""
    m = Model("arm")
    hull = held_hull(m)
    law = UnitLaw(k=9884.0, upper_limit=upper, lower_limit=lower, upper_rate=rate,
                  lower_rate=rate)
    station = TrailingArmStation(hull, 1, 0.0, 0.0, 0.317, np.radians(36.0), 113.5, 5.0, law)
    return m, station


def test_bump_stops_engage_at_the_documented_rotations():
    """Clearances from the zero-force arm angle: rebound stop at 0°, jounce stop after 26°."""
    m, _ = torsion_only()
    p_free = dict(zip(m.parameters.names, m.parameters.values()))
    params = [m.parameters[name].symbol for name in m.parameters.names]
    torque = ca.Function("M", [m.q, m.qd, ca.vertcat(*params)],
                         [m.outputs["torsion1_force"].expr])
    p = m.parameters.values()
    at = lambda jounce_deg: float(torque([0.0, 0.0, -np.radians(jounce_deg)], [0.0] * 3, p))
    assert at(10.0) == pytest.approx(9884.0 * np.radians(10.0), rel=1e-12)   # between the stops
    assert at(25.9) == pytest.approx(9884.0 * np.radians(25.9), rel=1e-12)
    assert at(27.0) == pytest.approx(9884.0 * np.radians(27.0) + 133520.0 * np.radians(1.0),
                                     rel=1e-12)
    assert at(-1.0) == pytest.approx(-9884.0 * np.radians(1.0) - 133520.0 * np.radians(1.0),
                                     rel=1e-12)
    assert p_free["torsion1_upper_limit"] == pytest.approx(np.radians(26.0))


def test_m113a1_travel_between_stops_and_the_softer_upper_stop():
    """M113A1 road arm on a held hull. Zero-force arm angle from the static angle (eqs
    5.41-5.44): static 23.5° (wheel centre 0.1265 m below the bar) plus the preload rotation
    (7181 N on a 0.29 m lever over K_T). The model's wheel rises R_a (sin th0 - sin(th0 - 26°))
    ~ 0.13 m between the stops, short of the 0.216 m quoted for the MODEL I spring (unreachable
    with 26°: at most 2 R_a sin 13° = 0.143 m); seen at the wheel, a stop's torsional rate
    becomes K / (dY/dtheta)^2, so the upper (jounce) stop, engaged nearer the horizontal, is
    the softer one, as the Fig 3.15 text says."""
    R_a, K_T = 0.317, 9884.0
    static = np.arcsin(0.1265 / R_a)
    zero_force = static + 3660.0 * G / 5 * R_a * np.cos(static) / K_T
    m = Model("m113 arm")
    hull = held_hull(m)
    law = UnitLaw(k=K_T, upper_limit=np.radians(26.0), lower_limit=0.0, upper_rate=133520.0,
                  lower_rate=133520.0)
    station = TrailingArmStation(hull, 1, 1.619, -0.514, R_a, zero_force, 113.5, 5.0, law)
    Y = station.wheels[0].center[1]
    f = ca.Function("Y", [m.q, m.parameters.symbols], [Y, ca.jacobian(Y, m.q)[2]])
    p = m.parameters.values()
    at_rebound_stop, lever_lower = (float(v) for v in f([0.0, 0.0, 0.0], p))
    at_jounce_stop, lever_upper = (float(v) for v in f([0.0, 0.0, -np.radians(26.0)], p))
    travel = at_jounce_stop - at_rebound_stop
    assert travel == pytest.approx(R_a * (np.sin(zero_force) - np.sin(zero_force - np.radians(26))),
                                   rel=1e-12)
    assert 0.12 < travel < 0.14 < 2 * R_a * np.sin(np.radians(13.0)) < 0.216
    assert 133520.0 / lever_upper ** 2 < 133520.0 / lever_lower ** 2


def test_single_trailing_arm_frequency_matches_closed_form():
    """Hull held (1e9 kg), no gravity: f = sqrt(K_T / (I_w + m_w R_a^2)) / 2 pi."""
    m, _ = torsion_only(upper=np.radians(80.0), lower=-np.radians(80.0))
    model = build(m)
    p = model.p({"g": 0.0})
    settled = static_equilibrium(model, p)
    expected = np.sqrt(9884.0 / (5.0 + 113.5 * 0.317 ** 2)) / (2 * np.pi)
    assert arm_frequency(model, p, settled.q) == pytest.approx(expected, rel=1e-6)
    # with gravity the wheel's weight adds -dU^2/dth^2 = m g R_a sin(angle) at the equilibrium
    p = model.p()
    settled = static_equilibrium(model, p)
    angle = np.radians(36.0) + settled.q[2]
    K_eff = 9884.0 + 113.5 * G * 0.317 * np.sin(angle)
    assert arm_frequency(model, p, settled.q) == pytest.approx(
        np.sqrt(K_eff / (5.0 + 113.5 * 0.317 ** 2)) / (2 * np.pi), rel=1e-6)


def arm_frequency(model, p, q):
    modes = natural_modes(model, p, q)
    return modes.f_hz[modes.dominant.index("theta_w1")]


def hydrogas_arm(static_angle, wheel_load):
    """Held hull, trailing arm carried by a hydrogas unit only (no torsion bar), the wheel pushed
    up by a ground force. The unit is sized by hand by eqs 5.52-5.53 for `static_angle`."""
    a_t, b_t, R_a, S_a, xi = 1.619, -0.514, 0.317, 0.284, np.radians(39.0)
    a_s, b_s = 1.087, -0.414
    zero_force = static_angle + np.radians(12.0)
    # eq 5.34: lever of the unit about the bar centre at the static angle, by hand
    D = np.array([a_t, b_t]) - S_a * np.array([np.cos(static_angle + xi), np.sin(static_angle + xi)])
    B = np.array([a_s, b_s])
    e = (B - D) / np.linalg.norm(B - D)
    arm = D - np.array([a_t, b_t])
    d_l = abs(arm[0] * e[1] - arm[1] * e[0])
    d_x = R_a * np.cos(static_angle)
    F_HS = wheel_load * d_x / d_l                                       # eq 5.52 (no track)
    D0 = np.array([a_t, b_t]) - S_a * np.array([np.cos(zero_force + xi), np.sin(zero_force + xi)])
    x_s = np.linalg.norm(B - D0) - np.linalg.norm(B - D)                # static compression
    law = HydrogasLaw(static_force=F_HS, static_compression=x_s, equivalent_rate=2.0e5,
                      rate_ratio=0.5, n=1.0)
    m = Model("hydrogas")
    hull = held_hull(m)
    station = TrailingArmStation(hull, 1, a_t, b_t, R_a, zero_force, 0.0, 0.0, None,
                                 InclinedUnit(a_s, b_s, S_a, xi, law, kind="hydrogas"))
    m.point_force("ground", station.wheels[0].center, ca.vertcat(0, wheel_load))   # pushes up
    return m, F_HS, zero_force, law


def test_hydrogas_static_force_is_eq_5_52_and_the_arm_settles_at_the_static_angle():
    static_angle = np.radians(23.5)
    m, F_HS, zero_force, _ = hydrogas_arm(static_angle, 7181.0)
    model = build(m)
    p = model.p({"g": 0.0})
    settled = static_equilibrium(model, p)
    assert settled.residual < 1e-6
    assert zero_force + settled.q[2] == pytest.approx(static_angle, abs=1e-9)
    from ridsim_sym.solvers.simulate import evaluate_outputs
    out = evaluate_outputs(model, np.zeros(1), settled.q[:, None], np.zeros((3, 1)),
                           np.zeros((3, 1)), p)
    assert out["hydrogas1_force"][0] == pytest.approx(F_HS, rel=1e-9)


def test_hydrogas_spring_is_isothermal_through_the_static_point_and_stiffens():
    """F = F_s h / (h - (x - x_s)), h = F_s / k_s: p V constant, the static rate k_s, and
    5x the static force where 80 % of the gas column is used."""
    _, F_HS, _, law = hydrogas_arm(np.radians(23.5), 7181.0)
    k_s = law.rate_ratio * law.equivalent_rate
    height = law.n * F_HS / k_s
    force = lambda x: float(law.gas_force(x, F_HS, law.static_compression, k_s, law.n))
    x = law.static_compression + np.linspace(-0.05, 0.9 * height, 60)
    F = np.array([force(xi) for xi in x])
    gas = height - (x - law.static_compression)
    assert np.allclose(F * gas, F_HS * height, rtol=1e-12)               # isothermal: p V = const
    slope = np.diff(F) / np.diff(x)
    assert np.all(slope > 0) and np.all(np.diff(slope) > 0)            # convex: stiffening
    dx = 1e-6
    assert (force(law.static_compression + dx) - force(law.static_compression - dx)) / (2 * dx) \
        == pytest.approx(k_s, rel=1e-6)
    assert force(law.static_compression + 0.8 * height) == pytest.approx(5 * F_HS, rel=1e-9)


def test_unit_law_tables_friction_and_scales_give_the_stated_force():
    """Spring table (linear between points, extrapolated with the end slope), damper table
    clamped at its ends, smoothed Coulomb friction F0 tanh(v / v_s), and the table scales."""
    from ridsim_sym.components import Table
    m = Model("law")
    x = m.coordinate("x")
    spring = Table("spring", [-0.1, 0.0, 0.05, 0.1], [-1000.0, 0.0, 2000.0, 6000.0])
    damper = Table("damper", [-1.0, 0.0, 1.0], [-300.0, 0.0, 500.0], beyond="clamp")
    UnitLaw(spring=spring, damper=damper, friction=40.0, friction_vs=0.02).declare(
        m, "unit", x.q, "m", "test unit")
    symbols = ca.vertcat(*[m.parameters[n].symbol for n in m.parameters.names])
    force = ca.Function("f", [m.q, m.qd, symbols], [m.outputs["unit_force"].expr])
    p = m.parameters.values()
    at = lambda q, v, params=p: float(force([q], [v], params))
    assert at(0.025, 0.0) == pytest.approx(1000.0, rel=1e-12)              # interpolated
    assert at(0.15, 0.0) == pytest.approx(6000.0 + 80000.0 * 0.05, rel=1e-12)  # end slope
    assert at(0.0, 3.0) == pytest.approx(500.0 + 40.0 * np.tanh(150.0), rel=1e-12)  # clamped
    assert at(0.0, -0.01) == pytest.approx(-3.0 - 40.0 * np.tanh(0.5), rel=1e-12)
    scaled = m.parameters.values({"unit_spring_scale": 2.0, "unit_damper_scale": 0.5})
    assert at(0.025, 0.5, scaled) == pytest.approx(2 * 1000.0 + 0.5 * 250.0
                                                   + 40.0 * np.tanh(25.0), rel=1e-12)
