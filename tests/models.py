"""Small models built from kernel primitives, shared by the tests."""
import casadi as ca

from ridsim_sym.core import Frame, Model

# Hull + trailing arm + wheel: the numbers are arbitrary but of M113A1 magnitude.
ARM = dict(m_h=3660.0, I_h=6600.0, m_a=60.0, I_a=2.0, m_w=80.0, a_t=0.946, b_t=-0.514,
           l_c=0.15, R_a=0.317, K_T=9884.0, phi0=-2.7, c_T=150.0, k_y=6.0e5, c_y=5.0e3,
           Y0=1.0, X0=-2.3, V=4.0)


def quarter_car(m_s=400.0, m_u=40.0, k_s=2.0e4, k_t=2.0e5):
    m = Model("quarter_car")
    ms, mu = m.parameter("m_s", m_s, "kg"), m.parameter("m_u", m_u, "kg")
    ks, kt = m.parameter("k_s", k_s, "N/m"), m.parameter("k_t", k_t, "N/m")
    ys, yu = m.coordinate("y_s"), m.coordinate("y_u")
    m.body("sprung", ms, 0.0, Frame(ca.vertcat(0, 1.0 + ys.q), 0))
    m.body("unsprung", mu, 0.0, Frame(ca.vertcat(0, 0.3 + yu.q), 0))
    m.element("spring", yu.q - ys.q, ks * (yu.q - ys.q), energy=0.5 * ks * (yu.q - ys.q) ** 2)
    m.element("tyre", -yu.q, kt * (-yu.q), energy=0.5 * kt * yu.q ** 2)
    return m


def oscillator(mass=10.0, k=1000.0):
    m = Model("oscillator")
    k_sym = m.parameter("k", k, "N/m", 0.0, 1e9)
    x = m.coordinate("x")
    m.body("mass", mass, 0.0, Frame(ca.vertcat(0, x.q), 0))
    m.element("spring", x.q, k_sym * x.q)
    return m


def trailing_arm(damped=True, speed=None, **values):
    """Hull (bounce, pitch) moving forward at V, arm pivoted on it (relative angle phi), wheel
    point mass at the arm end, torsion bar, torsional damper between arm and hull, and a
    state-dependent force on the wheel centre. Returns (model, dict of parameter symbols)."""
    d = dict(ARM, **values)
    if speed is not None:
        d["V"] = speed
    m = Model("trailing_arm")
    s = {k: m.parameter(k, v) for k, v in d.items()}
    yh, th, ph = m.coordinate("y_h"), m.coordinate("theta_h", "rad"), m.coordinate("phi", "rad")
    hull = Frame(ca.vertcat(s["X0"] + s["V"] * m.time, s["Y0"] + yh.q), th.q)
    pivot = hull.point(s["a_t"], s["b_t"])
    arm_axis = hull.direction(ph.q)
    m.body("hull", s["m_h"], s["I_h"], hull)
    m.body("arm", s["m_a"], s["I_a"], Frame(pivot + s["l_c"] * arm_axis, th.q + ph.q))
    wheel = pivot + s["R_a"] * arm_axis
    m.body("wheel", s["m_w"], 0.0, Frame(wheel, 0))
    twist = ph.q - s["phi0"]
    m.element("torsion_bar", twist, s["K_T"] * twist, energy=0.5 * s["K_T"] * twist ** 2)
    if damped:
        m.element("damper", ph.q, 0, s["c_T"] * ph.qd)
        wheel_velocity = m.velocity(wheel)
        f_y = -s["k_y"] * (wheel[1] - 0.2) - s["c_y"] * wheel_velocity[1]
        m.point_force("ground", wheel, ca.vertcat(0.3 * f_y, f_y))
    else:
        # Conservative variant: tyre spring under the wheel and a front support spring under the
        # hull, so that the hull's pitch is statically supported.
        front = hull.point(1.5, -0.5)
        for name, deflection in (("tyre", 0.2 - wheel[1]), ("front", 0.45 - front[1])):
            m.element(name, deflection, s["k_y"] * deflection,
                      energy=0.5 * s["k_y"] * deflection ** 2)
    return m, s


def example_files(kind):
    """The files of examples/ of one kind, "vehicle", "problem" (a design problem has
    [[objectives]]) or "gain" (a control gain, `ridsim control design`'s: K)."""
    import tomllib
    from pathlib import Path
    folder = Path(__file__).resolve().parents[1] / "examples"

    def kind_of(path):
        data = tomllib.loads(path.read_text())
        return "problem" if "objectives" in data else "gain" if "K" in data else "vehicle"
    return [p for p in sorted(folder.glob("*.toml")) if kind_of(p) == kind]
