"""Terrain, point contact and the integrator's terrain-scale step bound."""
import casadi as ca
import numpy as np
import pytest

from ridsim_sym.components import PointContactWheel, Profile, course
from ridsim_sym.core import Frame, Model, assemble
from ridsim_sym.errors import InputError
from ridsim_sym.solvers import build, simulate, static_equilibrium


def wheel_on(profile, x0=0.0, speed=0.0, K=6.0e5, C=0.0, mass=100.0, radius=0.3):
    """A wheel of fixed fore-aft motion x0 + V t with one vertical coordinate, on `profile`."""
    m = Model("wheel")
    y = m.coordinate("y")
    V = m.parameter("V", speed, "m/s")
    center = ca.vertcat(x0 + V * m.time, radius + y.q)
    m.body("wheel", mass, 0.0, Frame(center, 0))
    PointContactWheel(m, "w", center, radius, K, C, profile)
    return m


def generalised_force_and_fx(model, y, t=0.0, yd=0.0):
    eq = assemble(model)
    forces = ca.Function("f", [eq.t, eq.q, eq.qd, eq.p], eq.resolve(eq.Q))
    return float(forces(t, [y], [yd], model.parameters.values()))


def test_point_contact_force_on_flat_ground_is_K_delta_and_zero_in_the_air():
    model = wheel_on(course("flat"))
    assert generalised_force_and_fx(model, -0.0254) == pytest.approx(6.0e5 * 0.0254, rel=1e-12)
    assert generalised_force_and_fx(model, +0.01) == 0.0


def test_point_contact_force_is_normal_to_a_slope_and_sees_V_tan_gamma():
    slope = 0.25
    ramp = Profile("ramp", [-5.0, 5.0], [-5.0 * slope, 5.0 * slope], feature_length=10.0)
    m = Model("slider")
    x, y = m.coordinate("x"), m.coordinate("y")
    V = m.parameter("V", 2.0, "m/s")
    center = ca.vertcat(V * m.time + x.q, 0.3 + y.q)
    PointContactWheel(m, "w", center, 0.3, 1.0e5, 1.0e3, ramp)
    eq = assemble(m)
    Q = ca.Function("Q", [eq.t, eq.q, eq.qd, eq.p], eq.resolve(eq.Q))
    delta = 0.01
    force = np.array(Q(0.0, [0.0, -delta], [0.0, 0.0], m.parameters.values())).ravel()
    vertical = 1.0e5 * delta + 1.0e3 * (2.0 * slope)           # eqs I.1-I.3: delta' = V tan(g)
    np.testing.assert_allclose(force, [-vertical * slope, vertical], rtol=1e-12)


def test_static_wheel_settles_at_m_g_over_K():
    model = build(wheel_on(course("flat")))
    settled = static_equilibrium(model, model.p())
    assert settled.residual < 1e-9
    assert settled.q[0] == pytest.approx(-100.0 * 9.81 / 6.0e5, rel=1e-12)


@pytest.mark.parametrize("x, y, reason", [
    ([0.0], [0.0], "at least two"),
    ([0.0, 1.0, 1.0], [0.0, 0.1, 0.0], "increase strictly"),
    ([0.0, np.nan], [0.0, 0.0], "non-finite"),
])
def test_bad_profiles_are_refused_with_a_reason(x, y, reason):
    with pytest.raises(InputError, match=reason):
        Profile("bad", x, y, feature_length=1.0)


def test_half_round_course_has_the_published_radius():
    six = course("half-round-6in")
    assert six.y.max() == pytest.approx(0.1524, rel=1e-12)
    # the apex vertex is rounded by the fillet: h = y + turn * delta / 4 there (delta a quarter
    # of the 2-degree facet's length in x, below FILLET)
    apex = int(np.argmax(six.y))
    slopes = np.diff(six.y) / np.diff(six.x)
    turn = slopes[apex] - slopes[apex - 1]
    delta = 0.25 * min(np.diff(six.x)[apex - 1:apex + 1])
    assert delta < six.fillet
    assert float(six.height(six.x[apex])) == pytest.approx(0.1524 + turn * delta / 4, rel=1e-12)
    assert float(six.height(-50.0)) == 0.0 and float(six.height(500.0)) == 0.0   # flat extension


def test_step_bound_keeps_a_short_bump_from_being_stepped_over():
    """Started at rest on flat ground, IDAS grows its step; a 5 cm bump 2 m ahead at 10 m/s lasts
    5 ms. With the max step bounded by feature/speed the wheel must feel it (DESIGN.md pitfall)."""
    bump = Profile("bump", [2.0, 2.025, 2.05], [0.0, 0.01, 0.0], feature_length=0.05)
    model = build(wheel_on(bump, x0=0.0, speed=10.0, C=2.0e3))
    p = model.p()
    q0 = static_equilibrium(model, p).q
    bounded = simulate(model, p, q0, 0.4, dt_out=1e-3, max_step=0.05 / (4 * 10.0))
    unbounded = simulate(model, p, q0, 0.4, dt_out=1e-3)
    assert np.ptp(bounded["y"]) > 3e-3            # the 10 mm bump lifts the wheel by millimetres
    assert np.ptp(unbounded["y"]) < 1e-9          # control: the pitfall is real without the bound
