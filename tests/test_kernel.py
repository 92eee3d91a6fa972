"""The equation kernel against closed forms, an independent derivation and conservation."""
import numpy as np
import pytest

from ridsim_sym.core import assemble, compile_count
from ridsim_sym.solvers import Modes, build, natural_modes, simulate, static_equilibrium
from ridsim_sym.solvers.integrators import INTEGRATORS
from models import ARM, oscillator, quarter_car, trailing_arm

G = 9.81


def quarter_car_frequencies(m_s, m_u, k_s, k_t):
    """Roots of m_s m_u w^4 - (m_s (k_s + k_t) + m_u k_s) w^2 + k_s k_t = 0, in Hz."""
    w2 = np.roots([m_s * m_u, -(m_s * (k_s + k_t) + m_u * k_s), k_s * k_t])
    return np.sort(np.sqrt(w2.real)) / (2 * np.pi)


@pytest.fixture(scope="module")
def quarter():
    return build(quarter_car())


@pytest.mark.parametrize("stiffness", ["tangent", "secant"])
def test_quarter_car_frequencies_match_closed_form(quarter, stiffness):
    p = quarter.p()
    settled = static_equilibrium(quarter, p)
    modes = natural_modes(quarter, p, settled.q, stiffness=stiffness)
    expected = quarter_car_frequencies(400.0, 40.0, 2.0e4, 2.0e5)
    np.testing.assert_allclose(modes.f_hz, expected, rtol=1e-9)
    assert modes.dominant == ["y_s", "y_u"]
    M = np.array(quarter.functions["linear"](0, settled.q, np.zeros(2), p)[0])
    np.testing.assert_allclose(modes.shapes.T @ M @ modes.shapes, np.eye(2), atol=1e-12)


def uncoupled_modes(mass, stiffness):
    """Modes of two uncoupled oscillators a and b, built by hand: mass-normalised unit shapes,
    ascending."""
    w2 = np.array(stiffness) / mass
    order = np.argsort(w2)
    shapes = np.eye(2)[:, order] / np.sqrt(mass[order])
    return Modes(["a", "b"], "tangent", np.sqrt(w2[order]) / (2 * np.pi), shapes,
                 [["a", "b"][i] for i in order], np.array([]), np.array([]), np.diag(mass))


def test_modes_pair_by_shape_where_the_two_stiffnesses_order_them_differently():
    """Coordinate a is the slower under one stiffness and the faster under the other: the
    pairing follows the shapes (MAC 1 on the pairs), not the rank."""
    mass = np.array([1.0, 4.0])
    soft_a = uncoupled_modes(mass, [1.0, 16.0])        # a at 1.0 rad/s, b at 2.0
    stiff_a = uncoupled_modes(mass, [9.0, 4.0])        # b at 1.0 rad/s, a at 3.0
    pairs, mac = soft_a.paired_with(stiff_a)
    assert list(pairs) == [1, 0]
    assert [stiff_a.dominant[j] for j in pairs] == soft_a.dominant == ["a", "b"]
    np.testing.assert_allclose(mac, 1.0, rtol=1e-12)
    # MAC by its definition, with plain dot products, on the pairs
    a, b = soft_a.shapes, stiff_a.shapes[:, pairs]
    np.testing.assert_allclose((a * b).sum(0) ** 2 / ((a * a).sum(0) * (b * b).sum(0)), 1.0)


def test_static_equilibrium_equals_hand_computation(quarter):
    p = quarter.p()
    settled = static_equilibrium(quarter, p)
    y_u = -(400.0 + 40.0) * G / 2.0e5          # tyre carries both masses
    y_s = y_u - 400.0 * G / 2.0e4              # spring carries the sprung mass
    assert settled.residual < 1e-9
    np.testing.assert_allclose(settled.q, [y_s, y_u], rtol=1e-12)


def test_new_parameter_value_scales_frequency_without_recompiling():
    model = build(oscillator(mass=10.0, k=1000.0))
    builds = compile_count()
    f = []
    for k in (1000.0, 4000.0, 9000.0):
        p = model.p({"k": k})
        f.append(natural_modes(model, p, static_equilibrium(model, p).q).f_hz[0])
    np.testing.assert_allclose(f, np.sqrt([1000.0, 4000.0, 9000.0] / np.array(10.0)) / (2 * np.pi),
                               rtol=1e-12)
    np.testing.assert_allclose(f[1] / f[0], 2.0, rtol=1e-12)      # f ∝ sqrt(k)
    build(oscillator(mass=10.0, k=1000.0))                         # same graph: cache hit
    assert compile_count() == builds


def sympy_trailing_arm():
    """M and F of the trailing-arm model derived independently with sympy.physics.mechanics."""
    sp = pytest.importorskip("sympy")
    me = pytest.importorskip("sympy.physics.mechanics")
    t = me.dynamicsymbols._t
    yh, th, ph = me.dynamicsymbols("y_h theta_h phi")
    s = {k: sp.Symbol(k) for k in ARM}
    g = sp.Symbol("g")
    N = me.ReferenceFrame("N")
    H = N.orientnew("H", "Axis", [th, N.z])
    A = H.orientnew("A", "Axis", [ph, H.z])
    O = me.Point("O")
    O.set_vel(N, 0)
    Gp = O.locatenew("G", (s["X0"] + s["V"] * t) * N.x + (s["Y0"] + yh) * N.y)
    P = Gp.locatenew("P", s["a_t"] * H.x + s["b_t"] * H.y)
    Ac = P.locatenew("Ac", s["l_c"] * A.x)
    W = P.locatenew("W", s["R_a"] * A.x)
    for point in (Gp, P, Ac, W):
        point.set_vel(N, point.pos_from(O).dt(N))
    hull = me.RigidBody("hull", Gp, H, s["m_h"], (me.inertia(H, 0, 0, s["I_h"]), Gp))
    arm = me.RigidBody("arm", Ac, A, s["m_a"], (me.inertia(A, 0, 0, s["I_a"]), Ac))
    wheel = me.Particle("wheel", W, s["m_w"])
    for body, point in ((hull, Gp), (arm, Ac), (wheel, W)):
        body.potential_energy = body.mass * g * point.pos_from(O).dot(N.y)
    L = me.Lagrangian(N, hull, arm, wheel) - s["K_T"] * (ph - s["phi0"]) ** 2 / 2
    w_y, w_yd = W.pos_from(O).dot(N.y), W.vel(N).dot(N.y)
    f_y = -s["k_y"] * (w_y - sp.Rational(1, 5)) - s["c_y"] * w_yd
    forces = [(W, sp.Rational(3, 10) * f_y * N.x + f_y * N.y),
              (A, -s["c_T"] * ph.diff(t) * N.z), (H, s["c_T"] * ph.diff(t) * N.z)]
    lagrange = me.LagrangesMethod(L, [yh, th, ph], forcelist=forces, frame=N)
    lagrange.form_lagranges_equations()
    q, qd = [yh, th, ph], [v.diff(t) for v in (yh, th, ph)]
    args = [t, *q, *qd, g, *s.values()]
    return (sp.lambdify(args, lagrange.mass_matrix, "numpy"),
            sp.lambdify(args, lagrange.forcing, "numpy"), list(s))


def test_trailing_arm_equations_agree_with_sympy_mechanics():
    model, _ = trailing_arm()
    eq = assemble(model)
    import casadi as ca
    kernel = ca.Function("mf", [eq.t, eq.q, eq.qd, eq.p], [eq.M, eq.F])
    M_ref, F_ref, names = sympy_trailing_arm()
    p = model.parameters.values()
    values = model.parameters.as_dict(p)
    rng = np.random.default_rng(1993)
    for _ in range(20):
        t = rng.uniform(0, 3)
        q = rng.uniform([-0.2, -0.3, -3.5], [0.2, 0.3, -1.5])
        qd = rng.uniform(-2, 2, 3)
        M, F = (np.array(a) for a in kernel(t, q, qd, p))
        args = [t, *q, *qd, values["g"], *[values[k] for k in names]]
        M_s, F_s = np.array(M_ref(*args), dtype=float), np.array(F_ref(*args), dtype=float)
        np.testing.assert_allclose(M, M_s, rtol=1e-9, atol=1e-9 * np.abs(M_s).max())
        np.testing.assert_allclose(F, F_s, rtol=1e-9, atol=1e-9 * np.abs(F_s).max())


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_undamped_multibody_conserves_energy(integrator):
    model = build(trailing_arm(damped=False, speed=0.0)[0])
    p = model.p()
    settled = static_equilibrium(model, p, q0=[0.0, 0.0, -2.7])
    energy = model.functions["energy"]
    q0 = settled.q + np.array([0.03, 0.02, 0.15])
    result = simulate(model, p, q0, 10.0, rtol=1e-10, atol=1e-12, segment_s=10.0,
                      integrator=integrator)
    E = np.array([float(energy(t, q, qd, p)) for t, q, qd in zip(result.t, result.q, result.qd)])
    E_rest = float(energy(0, settled.q, np.zeros(3), p))
    # Relative to the energy above equilibrium (E itself carries an arbitrary gravity datum).
    drift = np.max(np.abs(E - E[0])) / (E[0] - E_rest)
    assert drift < 2e-6
    assert np.ptp(result["phi"]) > 0.2          # it really moved for 10 s


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_failed_solve_names_time_and_keeps_what_was_computed(integrator):
    import casadi as ca
    from ridsim_sym.core import Frame, Model
    from ridsim_sym.errors import SolveError
    m = Model("runaway")
    x = m.coordinate("x")
    m.body("mass", 1.0, 0.0, Frame(ca.vertcat(0, x.q), 0))
    m.point_force("push", ca.vertcat(0, x.q), ca.vertcat(0, x.q ** 3))   # x'' = x^3: blows up
    model = build(m)
    with pytest.raises(SolveError) as failure:
        simulate(model, model.p({"g": 0.0}), [1.0], 5.0, segment_s=0.25, integrator=integrator)
    message, partial = str(failure.value), failure.value.partial
    tried = {"cvode": "cvode then cvodes"}.get(integrator, integrator)      # simulate.FALLBACK
    assert f"{tried} failed between t =" in message and "x=" in message
    # x'' = x^3 from x = 1 at rest escapes at t* = integral_1^inf dx / sqrt((x^4 - 1) / 2) ~ 1.854 s
    assert 1.0 < partial.t[-1] < 1.86
    assert partial.status == "failed" and partial.q.shape[0] == partial.t.size


def test_secant_stiffness_is_force_over_deflection_for_a_hardening_spring():
    """Thesis eq 2.81/2.82: k = spring force at the static deflection / that deflection."""
    import casadi as ca
    from ridsim_sym.core import Frame, Model
    m = Model("hardening")
    x = m.coordinate("x")
    m.body("mass", 50.0, 0.0, Frame(ca.vertcat(0, x.q), 0))
    m.element("spring", -x.q, 1.0e4 * (-x.q) + 1.0e7 * (-x.q) ** 3)
    model = build(m)
    p = model.p()
    settled = static_equilibrium(model, p)
    delta = -settled.q[0]
    assert 1.0e4 * delta + 1.0e7 * delta ** 3 == pytest.approx(50.0 * G, rel=1e-12)
    secant = natural_modes(model, p, settled.q, stiffness="secant").f_hz[0]
    tangent = natural_modes(model, p, settled.q, stiffness="tangent").f_hz[0]
    assert secant == pytest.approx(np.sqrt((1.0e4 + 1.0e7 * delta ** 2) / 50.0) / (2 * np.pi),
                                   rel=1e-12)
    assert tangent == pytest.approx(np.sqrt((1.0e4 + 3.0e7 * delta ** 2) / 50.0) / (2 * np.pi),
                                    rel=1e-12)


def test_virtual_machine_fallback_gives_the_compiled_answers(monkeypatch, quarter):
    monkeypatch.setenv("RIDSIM_COMPILE", "0")
    vm = build(quarter_car())
    assert vm.build_info["backend"] == "vm" and quarter.build_info["backend"] == "c"
    p = vm.p()
    q0 = static_equilibrium(vm, p).q + [0.01, 0.0]
    a, b = simulate(vm, p, q0, 0.5), simulate(quarter, p, q0, 0.5)
    np.testing.assert_allclose(a.q, b.q, rtol=1e-9, atol=1e-12)


def test_force_between_points_and_torque_between_bodies_do_virtual_work():
    """A force on b with its reaction on a, and a torque on a relative angle, give equal and
    opposite generalised forces (Q = (dr/dq)^T f) — checked against the same spring declared
    as an element along the distance, and against tau on phi_2 - phi_1."""
    import casadi as ca
    from ridsim_sym.core import Model
    m = Model("pair")
    x1, x2 = m.coordinate("x1"), m.coordinate("x2")
    phi1, phi2 = m.coordinate("phi1", "rad"), m.coordinate("phi2", "rad")
    a, b = ca.vertcat(x1.q, 0), ca.vertcat(x2.q, 0.5)
    tension = 100.0 * (ca.norm_2(b - a) - 1.0)
    m.force_between("spring", a, b, -tension * (b - a) / ca.norm_2(b - a))
    m.torque("coupling", phi2.q - phi1.q, 7.0)
    eq = assemble(m)
    Q = np.array(ca.Function("Q", [eq.q, eq.p], [eq.Q])([0.1, 1.7, 0.2, 0.5],
                                                         m.parameters.values())).ravel()
    stretch = np.hypot(1.6, 0.5) - 1.0
    along = 1.6 / np.hypot(1.6, 0.5)
    np.testing.assert_allclose(Q, [100.0 * stretch * along, -100.0 * stretch * along,
                                   -7.0, 7.0], rtol=1e-12)


def test_an_unstable_equilibrium_is_refused_not_reported_as_a_0_hz_mode():
    """A spring that pushes away from its rest point (negative stiffness): x = 0 is an
    equilibrium, but K < 0; natural_modes used to clip omega^2 to 0 and report 0 Hz."""
    from ridsim_sym.core import Frame, Model
    from ridsim_sym.errors import InputError
    import casadi as ca
    m = Model("inverted")
    x = m.coordinate("x")
    m.body("mass", 10.0, 0.0, Frame(ca.vertcat(0, x.q), 0))
    m.element("repelling spring", x.q, -1000.0 * x.q)
    model = build(m, compile_c=False)
    p = model.p()
    assert static_equilibrium(model, p, q0=[0.0]).residual < 1e-12
    with pytest.raises(InputError, match=r"unstable equilibrium: mode 1 \(x\) has negative"):
        natural_modes(model, p, [0.0])


def test_each_modes_damping_ratio_is_the_closed_form_and_the_mode_figure_says_it():
    """Issue 16: mode shapes with their damping. Two uncoupled damped oscillators: each mode's
    damping ratio is c / (2 sqrt(k m)) and equals the damped eigenvalue's; the figure's panels
    carry it, axes in metres and the exaggeration."""
    import casadi as ca
    from ridsim_sym.core import Frame, Model
    from ridsim_sym.solvers import build, natural_modes, static_equilibrium
    m = Model("two_oscillators")
    rows = [(10.0, 1000.0, 20.0), (2.0, 5000.0, 30.0)]                 # mass, k, c
    for i, (mass, k, c) in enumerate(rows):
        x = m.coordinate(f"x{i}")
        m.body(f"mass{i}", mass, 0.0, Frame(ca.vertcat(0, x.q), 0))
        m.element(f"spring{i}", x.q, k * x.q, c * x.qd)
    model = build(m, compile_c=False)
    p = model.p()
    modes = natural_modes(model, p, static_equilibrium(model, p).q)
    expected = sorted(rows, key=lambda r: r[1] / r[0])
    np.testing.assert_allclose(modes.modal_damping_ratio,
                               [c / (2 * np.sqrt(k * mass)) for mass, k, c in expected],
                               rtol=1e-9)
    np.testing.assert_allclose(np.sort(modes.damping_ratio), np.sort(modes.modal_damping_ratio),
                               rtol=1e-9)
    # the figure, on a vehicle: each panel's frequency and damping ratio, metres, the front
    from pathlib import Path
    from ridsim_sym import pipeline
    from ridsim_sym.plot import mode_shapes
    case = pipeline.prepare(str(Path(__file__).resolve().parents[1] / "examples" /
                                "two-axle.toml"), "flat", compile_c=False)
    settled, found = pipeline.modes(case)
    figure = mode_shapes(case.vehicle, case.p, settled.q, found, count=2)
    for k, ax in enumerate(figure.axes):
        assert ax.get_title(loc="left").startswith(
            f"mode {k + 1}: {found.f_hz[k]:.3f} Hz, damping ratio "
            f"{found.modal_damping_ratio[k]:.3f}")
        assert ax.get_ylabel() == "y (m)" and "front" in [t.get_text() for t in ax.texts]
    assert "x along the course (m)" in figure.axes[-1].get_xlabel()
    assert "largest displacement 0.15 m" in figure.texts[0].get_text()
