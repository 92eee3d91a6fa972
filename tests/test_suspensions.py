"""Every suspension type against an independent derivation and against the thesis's equations.

Independent derivation: for each type the positions are written again by hand in sympy and
sympy.physics.mechanics' LagrangesMethod forms M and F; forces enter as force pairs on points
(virtual work done by sympy). Agreement at 20 random states to 1e-9 relative.

Thesis equations: RIDSIM's Newtonian station models (eqs 2.1-2.4, II.16-II.18) are small-angle
forms: with the hull level (theta_h = 0, any rates) they are exact, and there they are checked
to 1e-9; eq 5.37 (MODEL III mass matrix, a Lagrangian result) holds at every state.
"""
import casadi as ca
import numpy as np
import pytest

from ridsim_sym.components import (BogieStation, Hull, InclinedUnit, OutboardShock,
                                   PerpendicularStation, SuspendedSeat, TrailingArmStation,
                                   UnitLaw, UnsprungStation, VerticalStation, WalkingBeamStation)
from ridsim_sym.core import Model, assemble

sp = pytest.importorskip("sympy")
me = pytest.importorskip("sympy.physics.mechanics")

# One set of numbers for all types (M113A1 magnitudes).
HULL = dict(m_h=3660.0, I_h=6600.0, Y0=1.0, X0=-2.3, V=4.0)
K, C = 9.0e4, 3.0e3                     # rectilinear units
K_T, C_T = 9884.0, 150.0                # torsion bar / beam pivot
K_G, C_G, MU_X = 6.0e5, 5.0e3, 0.2      # ground force on each wheel centre
G = 9.81


# --------------------------------------------------------------------------- kernel side
def kernel_model(kind):
    m = Model(kind)
    hull = Hull(m, HULL["m_h"], HULL["I_h"], y_cg0=HULL["Y0"], x_cg0=HULL["X0"], speed=HULL["V"])
    unit, torsion = UnitLaw(k=K, c=C), UnitLaw(k=K_T, c=C_T)
    if kind == "unsprung":
        station = UnsprungStation(hull, 1, 1.2, -0.65, 110.0)
    elif kind == "vertical":
        station = VerticalStation(hull, 1, 1.2, -0.3, 0.3, 110.0, unit)
    elif kind == "perpendicular":
        station = PerpendicularStation(hull, 1, 1.2, -0.7, 110.0, unit)
    elif kind == "trailing_arm":
        station = TrailingArmStation(hull, 1, 1.6, -0.51, 0.317, 0.62, 113.5, 5.0, torsion,
                                     InclinedUnit(1.09, -0.41, 0.284, np.radians(39.0),
                                                  UnitLaw(k=2.0e4, c=C)))
    elif kind == "walking_beam":
        station = WalkingBeamStation(hull, 1, 0.5, -0.7, 220.0, 40.0, 0.6, -0.6, unit, torsion,
                                     [OutboardShock(1.1, -0.3, 0.6, UnitLaw(c=C)),
                                      OutboardShock(-0.1, -0.3, -0.6, UnitLaw(c=C))])
    elif kind == "bogie":
        station = BogieStation(hull, 1, -1.0, -0.5, 60.0, 0.686, -0.686, -0.2, (150.0, 150.0),
                               (unit, UnitLaw(k=1.2 * K, c=C)), torsion,
                               [OutboardShock(-0.3, -0.2, 0.0, UnitLaw(c=C)),
                                OutboardShock(-1.7, -0.2, 0.0, UnitLaw(c=C))])
    elif kind == "seat":
        station = UnsprungStation(hull, 1, 1.2, -0.65, 110.0)
        SuspendedSeat(hull, 1.0, 0.2, 0.15, 90.0, UnitLaw(k=2.0e4, c=800.0))
    for wheel in station.wheels:
        velocity = m.velocity(wheel.center)
        f_y = K_G * (0.3 - wheel.center[1]) - C_G * velocity[1]
        m.point_force(f"ground{wheel.number}", wheel.center, ca.vertcat(MU_X * f_y, f_y))
    return m, station


def kernel_MF(kind):
    model, _ = kernel_model(kind)
    eq = assemble(model)
    f = ca.Function("mf", [eq.t, eq.q, eq.qd, eq.p], [eq.M, eq.F])
    p = model.parameters.values()
    return (lambda t, q, qd: [np.array(a) for a in f(t, q, qd, p)]), model.coordinate_names


# --------------------------------------------------------------------------- sympy side
class Mechanics:
    """Hand-written positions for sympy.physics.mechanics."""

    def __init__(self, extra):
        self.t = me.dynamicsymbols._t
        self.q = list(me.dynamicsymbols("y_h theta_h " + extra))
        self.N = me.ReferenceFrame("N")
        self.O = me.Point("O")
        self.O.set_vel(self.N, 0)
        yh, th = self.q[:2]
        self.H = self.N.orientnew("H", "Axis", [th, self.N.z])
        self.Gp = self.point((HULL["X0"] + HULL["V"] * self.t) * self.N.x + (HULL["Y0"] + yh) * self.N.y)
        self.T = (HULL["m_h"] * (self.Gp.vel(self.N).dot(self.Gp.vel(self.N))) / 2
                  + HULL["I_h"] * th.diff(self.t) ** 2 / 2)
        self.U = HULL["m_h"] * G * self.y(self.Gp)
        self.forces = []

    def point(self, position):
        p = self.O.locatenew("p", position)
        p.set_vel(self.N, position.dt(self.N))
        return p

    def fixed_point(self, frame, origin, position_in_frame):
        """A point fixed in `frame` coinciding now with origin + position: its velocity is the
        body's (v_origin + w x r) even if the position expression varies."""
        p = origin.locatenew("f", position_in_frame)
        p.v2pt_theory(origin, self.N, frame)
        return p

    def y(self, p):
        return p.pos_from(self.O).dot(self.N.y)

    def mass(self, m, p, vertical_only=False):
        v = p.vel(self.N)
        self.T += m * ((v.dot(self.N.y)) ** 2 if vertical_only else v.dot(v)) / 2
        self.U += m * G * self.y(p)

    def unit(self, a, b, direction, magnitude):
        """Force pair: +magnitude*direction on a, the reaction on b."""
        self.forces += [(a, magnitude * direction), (b, -magnitude * direction)]

    def ground(self, w):
        f_y = K_G * (sp.Rational(3, 10) - self.y(w)) - C_G * w.vel(self.N).dot(self.N.y)
        self.forces.append((w, MU_X * f_y * self.N.x + f_y * self.N.y))

    def hull_point(self, a, b):
        return self.fixed_point(self.H, self.Gp, a * self.H.x + b * self.H.y)

    def slider(self, frame, origin, a, height):
        """Point on frame's perpendicular at abscissa a at global height; returns (point, s)."""
        th = sp.atan2(frame.x.dot(self.N.y), frame.x.dot(self.N.x))
        s = (height - self.y(origin) - a * sp.sin(th)) / sp.cos(th)
        return self.point(origin.pos_from(self.O) + a * frame.x + s * frame.y), s

    def equations(self):
        d = me.dynamicsymbols._t
        lagrange = me.LagrangesMethod(self.T - self.U, self.q, forcelist=self.forces, frame=self.N)
        lagrange.form_lagranges_equations()
        qd = [v.diff(d) for v in self.q]
        args = [d, *self.q, *qd]
        M = sp.lambdify(args, lagrange.mass_matrix, "numpy")
        F = sp.lambdify(args, lagrange.forcing, "numpy")
        n = len(self.q)
        return lambda t, q, qd: (np.array(M(t, *q, *qd), dtype=float),
                                 np.array(F(t, *q, *qd), dtype=float).reshape(n, 1))


def damped(s, s0, mech):
    return K * (s - s0) + C * s.diff(mech.t)


def sympy_MF(kind):
    t = me.dynamicsymbols._t
    if kind == "unsprung":
        mech = Mechanics("")
        w = mech.hull_point(1.2, -0.65)
        mech.mass(110.0, w)
        mech.ground(w)
    elif kind == "vertical":
        mech = Mechanics("y_w1")
        yh, th, yw = mech.q
        attach = mech.hull_point(1.2, -0.3)
        Yw = 0.3 + yw
        b_w = Yw - mech.y(mech.Gp)
        w = mech.point(mech.Gp.pos_from(mech.O).dot(mech.N.x) * mech.N.x
                       + (1.2 * sp.cos(th) - b_w * sp.sin(th)) * mech.N.x + Yw * mech.N.y)
        mech.mass(110.0, w, vertical_only=True)
        r = yw - (mech.y(attach) - (HULL["Y0"] - 0.3))
        # compression r: the unit pushes the wheel down and the hull up
        mech.unit(attach, w, mech.N.y, damped(r, 0, mech))
        mech.ground(w)
    elif kind == "perpendicular":
        mech = Mechanics("y_w1")
        yh, th, yw = mech.q
        w, s = mech.slider(mech.H, mech.Gp, 1.2, HULL["Y0"] - 0.7 + yw)
        on_hull = mech.hull_point(1.2, s)
        mech.mass(110.0, w, vertical_only=True)
        mech.unit(on_hull, w, mech.H.y, damped(s, -0.7, mech))
        mech.ground(w)
    elif kind == "trailing_arm":
        mech = Mechanics("theta_w1")
        yh, th, qw = mech.q
        angle = th + 0.62 + qw
        A = mech.H.orientnew("A", "Axis", [0.62 + qw, mech.H.z])
        pivot = mech.hull_point(1.6, -0.51)
        w = mech.point(pivot.pos_from(mech.O) - 0.317 * (sp.cos(angle) * mech.N.x
                                                         + sp.sin(angle) * mech.N.y))
        mech.mass(113.5, w)
        mech.T += 5.0 * angle.diff(t) ** 2 / 2
        jounce = -qw
        torque = K_T * jounce + C_T * jounce.diff(t)          # acts to reduce the jounce
        mech.forces += [(A, torque * mech.N.z), (mech.H, -torque * mech.N.z)]
        xi = np.radians(39.0)
        B = mech.hull_point(1.09, -0.41)
        D = mech.point(pivot.pos_from(mech.O) - 0.284 * (sp.cos(angle + xi) * mech.N.x
                                                          + sp.sin(angle + xi) * mech.N.y))
        BD = B.pos_from(D)
        length = sp.sqrt(BD.dot(BD))
        rest = length.subs({yh: 0, th: 0, qw: 0}).subs(t, 0)
        x = rest - length
        mech.unit(B, D, BD / length, 2.0e4 * x + C * x.diff(t))
        mech.ground(w)
    elif kind == "walking_beam":
        mech = Mechanics("y_c1 theta_b1")
        yh, th, yc, phi = mech.q
        Bf = mech.N.orientnew("B", "Axis", [phi, mech.N.z])
        c, s = mech.slider(mech.H, mech.Gp, 0.5, HULL["Y0"] - 0.7 + yc)
        mech.T += 220.0 * (c.vel(mech.N).dot(mech.N.y)) ** 2 / 2 + 40.0 * phi.diff(t) ** 2 / 2
        mech.U += 220.0 * G * mech.y(c)
        mech.unit(mech.hull_point(0.5, s), c, mech.H.y, damped(s, -0.7, mech))
        rel = phi - th
        torque = K_T * rel + C_T * rel.diff(t)
        mech.forces += [(Bf, -torque * mech.N.z), (mech.H, torque * mech.N.z)]
        for a, b, l in ((1.1, -0.3, 0.6), (-0.1, -0.3, -0.6)):
            A, D = mech.hull_point(a, b), mech.point(c.pos_from(mech.O) + l * Bf.x)
            AD = A.pos_from(D)
            length = sp.sqrt(AD.dot(AD))
            x = length.subs({yh: 0, th: 0, yc: 0, phi: 0}).subs(t, 0) - length
            mech.unit(A, D, AD / length, C * x.diff(t))
        for l in (0.6, -0.6):
            mech.ground(mech.point(c.pos_from(mech.O) + l * Bf.x))
    elif kind == "bogie":
        mech = Mechanics("theta_b1 y_w1 y_w2")
        yh, th, phi, y1, y2 = mech.q
        Bf = mech.N.orientnew("B", "Axis", [phi, mech.N.z])
        pivot = mech.hull_point(-1.0, -0.5)
        mech.T += 60.0 * phi.diff(t) ** 2 / 2
        rel = phi - th
        torque = K_T * rel + C_T * rel.diff(t)
        mech.forces += [(Bf, -torque * mech.N.z), (mech.H, torque * mech.N.z)]
        wheels = []
        for y, l, k in ((y1, 0.686, K), (y2, -0.686, 1.2 * K)):
            w, s = mech.slider(Bf, pivot, l, HULL["Y0"] - 0.5 - 0.2 + y)
            mech.mass(150.0, w, vertical_only=True)
            on_beam = mech.fixed_point(Bf, pivot, l * Bf.x + s * Bf.y)
            mech.unit(on_beam, w, Bf.y, k * (s + 0.2) + C * s.diff(t))
            mech.ground(w)
            wheels.append(w)
        for (a, b), w in zip(((-0.3, -0.2), (-1.7, -0.2)), wheels):
            A = mech.hull_point(a, b)
            AW = A.pos_from(w)
            length = sp.sqrt(AW.dot(AW))
            x = length.subs({yh: 0, th: 0, phi: 0, y1: 0, y2: 0}).subs(t, 0) - length
            mech.unit(A, w, AW / length, C * x.diff(t))
    elif kind == "seat":
        mech = Mechanics("y_0")
        yh, th, y0 = mech.q
        w = mech.hull_point(1.2, -0.65)
        mech.mass(110.0, w)
        mech.ground(w)
        seat, s = mech.slider(mech.H, mech.Gp, 1.0, HULL["Y0"] + 0.35 + y0)
        mech.mass(90.0, seat, vertical_only=True)
        r = 0.35 - s
        mech.unit(seat, mech.hull_point(1.0, s), mech.H.y, 2.0e4 * r + 800.0 * r.diff(t))
    return mech.equations()


KINDS = ["unsprung", "vertical", "perpendicular", "trailing_arm", "walking_beam", "bogie", "seat"]
RANGES = {"y_h": 0.15, "theta_h": 0.25, "y_w1": 0.1, "y_w2": 0.1, "y_c1": 0.1, "theta_w1": 0.3,
          "theta_b1": 0.3, "y_0": 0.05}


def random_states(names, count=20, level=False, seed=5):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        q = np.array([rng.uniform(-RANGES[n], RANGES[n]) for n in names])
        if level:
            q[names.index("theta_h")] = 0.0
        yield rng.uniform(0, 2.0), q, rng.uniform(-1.5, 1.5, len(names))


def assert_close(a, b):
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * max(np.abs(b).max(), 1.0))


@pytest.mark.parametrize("kind", KINDS)
def test_equations_agree_with_an_independent_sympy_derivation(kind):
    ours, names = kernel_MF(kind)
    reference = sympy_MF(kind)
    for t, q, qd in random_states(names):
        M, F = ours(t, q, qd)
        M_ref, F_ref = reference(t, q, qd)
        assert_close(M, M_ref)
        assert_close(F, F_ref)


def wheel_forces(model, station, t, q, qd):
    """F_wx, F_wy on each wheel and the unit force, evaluated by the kernel's outputs."""
    eq = assemble(model)
    exprs = {}
    for wheel in station.wheels:
        velocity = model.velocity(wheel.center)
        f_y = K_G * (0.3 - wheel.center[1]) - C_G * velocity[1]
        exprs[wheel.number] = (MU_X * f_y, f_y, wheel.center)
    f = ca.Function("w", [eq.t, eq.q, eq.qd, eq.p],
                    [ca.vertcat(*[ca.vertcat(fx, fy, c) for fx, fy, c in exprs.values()])])
    return np.array(f(t, q, qd, model.parameters.values())).ravel()


def accelerations(kind, t, q, qd):
    ours, _ = kernel_MF(kind)
    M, F = ours(t, q, qd)
    return np.linalg.solve(M, F).ravel()


@pytest.mark.parametrize("kind", ["vertical", "perpendicular"])
def test_independent_station_matches_thesis_equations_with_the_hull_level(kind):
    """MODEL I eqs 2.1-2.3 and MODEL II eqs II.16-II.18 (4.28-4.30) with theta_h = 0:
    m_h y_h'' = (F_s + F_d) - W_h, I_h th'' = (F_s + F_d) a - b_w F_wx,
    m_w y_w'' = F_wy - (F_s + F_d) - W_w, with b_w = Y_w - Y_cg."""
    model, station = kernel_model(kind)
    names = model.coordinate_names
    a = 1.2
    for t, q, qd in random_states(names, level=True):
        y_h, _, y_w = q
        yd_h, thd_h, yd_w = qd
        fx, fy, X_w, Y_w = wheel_forces(model, station, t, q, qd)
        if kind == "vertical":
            r, r_dot = y_w - y_h, yd_w - yd_h - a * thd_h                    # eqs 2.7-2.8
        else:
            r, r_dot = y_w - y_h, yd_w - yd_h - a * thd_h                    # eq 4.34, th = 0
        F_s = K * r + C * r_dot
        b_w = Y_w - (HULL["Y0"] + y_h)
        expected = [F_s / HULL["m_h"] - G,
                    (F_s * a - b_w * fx) / HULL["I_h"],
                    (fy - F_s) / 110.0 - G]
        np.testing.assert_allclose(accelerations(kind, t, q, qd), expected, rtol=1e-9,
                                   atol=1e-9)


def test_trailing_arm_mass_matrix_is_eq_5_37_at_every_state():
    """M11 = m_h + m_w, M12 = m_w (a C - b S + d_x), M13 = m_w d_x,
    M22 = I_h + I_w + m_w (a^2 + b^2 + R (R - 2c)), M23 = I_w + m_w R (R - c), M33 = I_w + m_w R^2,
    with d_x = -R cos(th + th_w), c = a cos(th_w) + b sin(th_w) (a, b: torsion bar centre)."""
    ours, names = kernel_MF("trailing_arm")
    a, b, R, m_w, I_w = 1.6, -0.51, 0.317, 113.5, 5.0
    for t, q, qd in random_states(names):
        th, th_w = q[1], 0.62 + q[2]
        d_x = -R * np.cos(th + th_w)
        c = a * np.cos(th_w) + b * np.sin(th_w)
        M12 = m_w * (a * np.cos(th) - b * np.sin(th) + d_x)
        expected = np.array([
            [HULL["m_h"] + m_w, M12, m_w * d_x],
            [M12, HULL["I_h"] + I_w + m_w * (a * a + b * b + R * (R - 2 * c)),
             I_w + m_w * R * (R - c)],
            [m_w * d_x, I_w + m_w * R * (R - c), I_w + m_w * R * R]])
        assert_close(ours(t, q, qd)[0], expected)


# --------------------------------------------------------------------------- a type from outside
def test_a_suspension_type_is_one_class_registered_from_anywhere(tmp_path, capsys):
    """Adding a type is one class with `@register`: the vehicle-file schema checks its keys, the
    reference lists it and the layout builds it, none of them naming it. The toy type is a MODEL I
    unit declared by its rate alone; it must give the modes a `vertical` station with the same
    linear law gives."""
    import json

    from test_vehicle_files import SMALL

    from ridsim_sym.cli import main
    from ridsim_sym.components import SUSPENSIONS
    from ridsim_sym.components.suspensions import register
    from ridsim_sym.schema import LENGTH, NUM, POS, Schema
    from ridsim_sym.vehicles.files import schema_markdown

    class ToyRateStation(VerticalStation):
        kind = "toy-rate"
        schema = Schema({"a": (NUM, "any", True, "station, m"), "b": (NUM, "any", True, "m"),
                         "rate": (NUM, POS, True, "spring rate, N/m")},
                        ranges={"a": LENGTH, "b": LENGTH, "rate": (1e3, 1e7)})

        @classmethod
        def from_spec(cls, hull, spec, build):
            build.guess[f"y_w{build.index}"] = -build.contact_sink(spec)
            return cls(hull, build.index, spec["a"], spec["b"], build.radius,
                       spec["wheel_mass"], UnitLaw(k=spec["rate"], c=2000.0), build.first_wheel)

        @classmethod
        def linear_spring(cls, spec):
            return spec["rate"], "N/m"

        @classmethod
        def static_deflection(cls, spec, load):
            return load / spec["rate"]

    linear = SMALL.replace(', spring = { x = [-0.1, 0.0, 0.1], y = [-4000.0, 0.0, 4000.0], '
                           'source = "test" }', "")
    toy = linear.replace('type = "vertical"', 'type = "toy-rate"').replace(
        "law = { k = 40000.0, c = 2000.0 }", "rate = 40000.0")
    (tmp_path / "linear.toml").write_text(linear)
    (tmp_path / "toy.toml").write_text(toy)

    def modes(name):
        assert main(["modes", str(tmp_path / name), "--json"]) == 0
        return sorted(m["f_hz"] for m in json.loads(capsys.readouterr().out)["modes"])

    assert main(["modes", str(tmp_path / "toy.toml")]) == 2          # not a type yet
    assert "'toy-rate' is not one of" in capsys.readouterr().err
    register(ToyRateStation)
    try:
        assert 'type = "toy-rate"' in schema_markdown()
        np.testing.assert_allclose(modes("toy.toml"), modes("linear.toml"), rtol=1e-10)
        (tmp_path / "bad.toml").write_text(toy.replace("rate = 40000.0", "rate = 4.0e9"))
        assert main(["modes", str(tmp_path / "bad.toml")]) == 2     # its own range, checked
        assert "rate: 4000000000.0 is outside the physical range" in capsys.readouterr().err
    finally:
        del SUSPENSIONS["toy-rate"]
