"""First-order states in the kernel, and the semi-active damper (components/semi_active.py)
against its envelope, the closed-form skyhook quarter car and a passive vehicle's run."""
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ridsim_sym.components.forces import Table
from ridsim_sym.components.semi_active import SemiActive
from ridsim_sym.components.unit_law import UnitLaw
from ridsim_sym.core import Frame, Model, assemble
from ridsim_sym.solvers import build, natural_modes, simulate, static_equilibrium
from ridsim_sym.solvers.integrators import INTEGRATORS
from ridsim_sym.solvers.linear import linearize

QUARTER = dict(m_s=400.0, m_u=40.0, k_s=2.0e4, k_t=2.0e5, c=800.0)


def lagged_actuator(c_sky=3000.0, tau=0.02, bias=50.0):
    """A quarter car with an actuator force f between the masses that follows -c_sky ys' + bias
    with a first-order lag: f' = (-c_sky ys' + bias - f) / tau."""
    d = QUARTER
    m = Model("lagged_actuator")
    ys, yu = m.coordinate("y_s"), m.coordinate("y_u")
    f = m.state("f_act", "N", "actuator", "actuator force")
    m.body("sprung", d["m_s"], 0.0, Frame(ca.vertcat(0, 1.0 + ys.q), 0))
    m.body("unsprung", d["m_u"], 0.0, Frame(ca.vertcat(0, 0.3 + yu.q), 0))
    m.element("spring", yu.q - ys.q, d["k_s"] * (yu.q - ys.q), d["c"] * (yu.qd - ys.qd))
    m.element("tyre", -yu.q, d["k_t"] * (-yu.q))
    m.force_between("actuator", ca.vertcat(0, 0.3 + yu.q), ca.vertcat(0, 1.0 + ys.q),
                    ca.vertcat(0, f.q))
    m.rate(f, (-c_sky * ys.qd + bias - f.q) / tau)
    return m


def lagged_actuator_A(c_sky=3000.0, tau=0.02):
    """Its state matrix by hand, x = [y_s, y_u, f, y_s', y_u']."""
    d = QUARTER
    ms, mu, ks, kt, c = d["m_s"], d["m_u"], d["k_s"], d["k_t"], d["c"]
    A = np.zeros((5, 5))
    A[0, 3] = A[1, 4] = 1.0
    A[2] = [0, 0, -1 / tau, -c_sky / tau, 0]
    A[3] = [-ks / ms, ks / ms, 1 / ms, -c / ms, c / ms]
    A[4] = [ks / mu, -(ks + kt) / mu, -1 / mu, c / mu, -c / mu]
    return A


@pytest.fixture(scope="module")
def lagged():
    return build(lagged_actuator())


def test_a_first_order_state_is_linearised_exactly(lagged):
    p = lagged.p()
    settled = static_equilibrium(lagged, p)
    # at rest the state is where its rate vanishes: f = bias; the springs carry the rest
    np.testing.assert_allclose(settled.q[2], 50.0, rtol=1e-12)
    np.testing.assert_allclose(settled.q[0], -(400.0 * 9.81 - 50.0) / 2.0e4 - 440.0 * 9.81 / 2.0e5,
                               rtol=1e-10)
    space = linearize(lagged, p, settled.q)
    assert space.states == ["y_s", "y_u", "f_act", "y_s_d", "y_u_d"]
    order = [space.states.index(n) for n in ["y_s", "y_u", "f_act", "y_s_d", "y_u_d"]]
    np.testing.assert_allclose(space.A[np.ix_(order, order)], lagged_actuator_A(), atol=1e-10)
    modes = natural_modes(lagged, p, settled.q)
    assert modes.coordinate_names == ["y_s", "y_u"]             # the mechanical modes
    damped = np.sort_complex(np.linalg.eigvals(lagged_actuator_A()))
    damped = damped[damped.imag > 0]
    np.testing.assert_allclose(np.sort(modes.damped_f_hz), np.sort(damped.imag) / (2 * np.pi),
                               rtol=1e-9)


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_a_first_order_state_integrates_as_its_equation(lagged, integrator):
    """Released from a displaced sprung mass, the run equals the hand-written linear system's
    (the model is linear), on every integrator; the state's velocity slot holds its rate."""
    p = lagged.p()
    q_eq = static_equilibrium(lagged, p).q
    q0 = q_eq + np.array([0.01, 0.0, 0.0])
    result = simulate(lagged, p, q0, 1.0, integrator=integrator, rtol=1e-8, atol=1e-10)
    exact = solve_ivp(lambda t, x: lagged_actuator_A() @ x, (0, 1), [0.01, 0, 0, 0, 0],
                      t_eval=result.t, rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(result.q[:, 0] - q_eq[0], exact.y[0], atol=2e-7)
    np.testing.assert_allclose(result.q[:, 2] - q_eq[2], exact.y[2], atol=0.05)   # N of ~200
    rate = (lagged_actuator_A() @ exact.y)[2]
    np.testing.assert_allclose(result.qd[:, 2], rate, atol=0.5 + 1e-3 * np.abs(rate).max())


def test_a_first_order_state_may_not_enter_a_position_or_go_without_a_rate():
    m = Model("bad")
    y = m.coordinate("y")
    s = m.state("s")
    with pytest.raises(ValueError, match="time derivative of an expression of a first-order"):
        m.body("mass", 1.0, 0.0, Frame(ca.vertcat(0, y.q + s.q), 0))
    m.body("mass", 1.0, 0.0, Frame(ca.vertcat(0, y.q), 0))
    m.element("spring", y.q, 100.0 * y.q)
    with pytest.raises(ValueError, match="has no rate"):
        assemble(m)
    m.rate(s, -s.q)
    m.element("bad", s.q, 10.0 * s.q)           # a deflection of the state: a position
    with pytest.raises(ValueError, match="enters a position"):
        assemble(m)


# -- the semi-active damper ----------------------------------------------------------------

def semi_active_quarter(semi_active=None, c=1000.0, road=None, omega=None):
    """A quarter car on a vertical unit (linear spring, damper c, optionally semi-active) over
    the road z_r(t) = road sin(omega t) under a linear tyre."""
    d = QUARTER
    m = Model("semi_active_quarter")
    ys, yu = m.coordinate("y_s"), m.coordinate("y_u")
    hull = ca.vertcat(0, 1.0 + ys.q)
    wheel = ca.vertcat(0, 0.3 + yu.q)
    m.body("sprung", d["m_s"], 0.0, Frame(hull, 0))
    m.body("unsprung", d["m_u"], 0.0, Frame(wheel, 0))
    law = UnitLaw(k=d["k_s"], c=c, semi_active=semi_active)
    law.declare(m, "susp", yu.q - ys.q, "m", "suspension", ends=(hull, wheel))
    z_r = 0.0 if road is None else road * ca.sin(omega * m.time)
    m.element("tyre", z_r - yu.q, d["k_t"] * (z_r - yu.q))
    m.output("sprung_acc", m.acceleration(ys.q), "m/s^2")
    return m


def test_the_semi_active_force_never_leaves_the_passive_envelope():
    """At prescribed compression rates, sensed velocities and valve openings (inside and
    outside [0, 1], as an integrator's error could put them), the force lies between F_min and
    F_max, which are min_scale and max_scale times the passive damper there; the openings 0
    and 1 give the bounds themselves."""
    fig_3_17 = Table("shock", [-2.0, -0.4064, 0.0, 0.4064, 2.0], [-9000.0, -5000.0, 0.0,
                                                                   6000.0, 11000.0])
    law = SemiActive("skyhook", c_sky=20000.0, min_scale=0.3, max_scale=1.8)
    model = build(_table_quarter(law, fig_3_17), compile_c=False)
    outputs = model.functions["outputs"]
    names = model.output_names
    p = model.p()
    rng = np.random.default_rng(3)
    valve = model.coordinate_names.index("susp_valve")
    checked = 0
    for v_rel in np.linspace(-3.0, 3.0, 25):
        for _ in range(8):
            q = np.zeros(model.n)
            qd = np.zeros(model.n)
            qd[0] = rng.normal(0, 1.0)                  # the hull's velocity (the sensor)
            qd[1] = qd[0] + v_rel                       # compression rate = y_u' - y_s'
            q[valve] = rng.uniform(-0.2, 1.2)
            y = dict(zip(names, np.array(outputs(0.0, q, qd, np.zeros(model.n), p)).ravel()))
            passive = float(fig_3_17(v_rel))
            low, high = sorted((0.3 * passive, 1.8 * passive))
            assert low - 1e-9 <= y["susp_actuator_force"] <= high + 1e-9
            np.testing.assert_allclose([y["susp_actuator_envelope_min"],
                                        y["susp_actuator_envelope_max"]],
                                       [0.3 * passive, 1.8 * passive], rtol=1e-12, atol=1e-9)
            if q[valve] <= 0 or q[valve] >= 1:
                bound = 0.3 * passive if q[valve] <= 0 else 1.8 * passive
                np.testing.assert_allclose(y["susp_actuator_force"], bound, atol=1e-9)
            checked += 1
    assert checked == 200


def _table_quarter(law, damper):
    """semi_active_quarter with the passive damper a force table (Fig 3.17's shape)."""
    d = QUARTER
    m = Model("semi_active_table_quarter")
    ys, yu = m.coordinate("y_s"), m.coordinate("y_u")
    hull, wheel = ca.vertcat(0, 1.0 + ys.q), ca.vertcat(0, 0.3 + yu.q)
    m.body("sprung", d["m_s"], 0.0, Frame(hull, 0))
    m.body("unsprung", d["m_u"], 0.0, Frame(wheel, 0))
    UnitLaw(k=d["k_s"], damper=damper, semi_active=law).declare(
        m, "susp", yu.q - ys.q, "m", "suspension", ends=(hull, wheel))
    m.element("tyre", -yu.q, d["k_t"] * (-yu.q))
    return m


def quarter_car_response(omega, c_passive, c_sky):
    """|sprung acceleration| per metre of road at omega: the linear quarter car with a passive
    damper c_passive between the masses and an ideal skyhook force -c_sky y_s' on the sprung
    mass (no reaction on the wheel): the closed form."""
    d = QUARTER
    ms, mu, ks, kt = d["m_s"], d["m_u"], d["k_s"], d["k_t"]
    s = 1j * omega
    K = np.array([[ms * s ** 2 + c_passive * s + ks + c_sky * s, -(c_passive * s + ks)],
                  [-(c_passive * s + ks), mu * s ** 2 + c_passive * s + ks + kt]])
    ys = np.linalg.solve(K, np.array([0.0, kt]))[0]
    return abs(s ** 2 * ys)


def steady_amplitude(model, omega, t_end=16.0):
    p = model.p()
    q_eq = static_equilibrium(model, p).q
    result = simulate(model, p, q_eq, t_end, rtol=1e-8, atol=1e-10)
    late = result.t > t_end - 4 * 2 * np.pi / omega
    return np.max(np.abs(result.outputs["sprung_acc"][late]))


def test_skyhook_lowers_the_sprung_acceleration_at_the_sprung_resonance():
    """A 5 mm road sine at the sprung resonance: the simulated passive quarter car matches its
    closed form (the harness); continuous skyhook within [0.1, 4] x the passive damper lowers
    the sprung acceleration well below the passive's, and no lower than the ideal skyhook's
    closed form (a semi-active damper cannot push: it gets there only where the ideal force
    is dissipative)."""
    c, c_sky, road = 1000.0, 4000.0, 0.005
    d = QUARTER
    omega = np.sqrt(d["k_s"] * d["k_t"] / (d["k_s"] + d["k_t"]) / d["m_s"])
    passive = steady_amplitude(build(semi_active_quarter(None, c, road, omega),
                                     compile_c=False), omega)
    np.testing.assert_allclose(passive, road * quarter_car_response(omega, c, 0.0), rtol=0.01)
    law = SemiActive("skyhook", c_sky=c_sky, min_scale=0.1, max_scale=4.0, lag_s=0.005)
    skyhook = steady_amplitude(build(semi_active_quarter(law, c, road, omega),
                                     compile_c=False), omega)
    ideal = road * quarter_car_response(omega, 0.0, c_sky)
    assert skyhook < 0.45 * passive
    assert skyhook > 0.95 * ideal
    assert skyhook < 2.5 * ideal


def test_a_passive_vehicle_declares_no_state_and_no_actuator():
    model = build(semi_active_quarter(None), compile_c=False)
    assert model.equations.first_order == []
    assert not [name for name in model.output_names if "actuator" in name]


# -- in a vehicle file ---------------------------------------------------------------------

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def semi_active_file(tmp_path, semi_active, law="k = 40000.0, c = 2000.0"):
    """The two-axle example with `semi_active` (TOML inline table text) on both units."""
    text = (EXAMPLES / "two-axle-semiactive.toml").read_text()
    text = text.replace('extends = "two-axle.toml"', f'extends = "{EXAMPLES / "two-axle.toml"}"')
    start = text.index("semi_active = {")
    end = text.index("} }", start) + 1
    old = text[start:end]
    text = text.replace(old, f"semi_active = {semi_active}")
    text = text.replace("k = 40000.0, c = 2000.0", law)
    path = tmp_path / "vehicle.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("semi_active, law, fragment", [
    ('{ control = "skyhok", c_sky = 1.0 }', None, "'skyhok' is not one of"),
    ('{ control = "skyhook" }', None, "c_sky: missing (control 'skyhook' needs it)"),
    ('{ control = "hybrid", c_sky = 1.0 }', None, "c_ground: missing"),
    ('{ control = "skyhook", c_sky = 1.0, min_scale = 3.0, max_scale = 2.0 }', None,
     "min_scale: must not exceed max_scale"),
    ('{ control = "skyhook", c_sky = 1.0, min = { x = [-1.0, 1.0], y = [-1.0, 1.0] } }', None,
     "give both min and max force tables"),
    ('{ control = "skyhook", c_sky = -5.0 }', None, "c_sky: must not be negative"),
    ('{ control = "skyhook", c_sky = 1.0, lag_s = 20.0 }', None, "lag_s: 20.0 is outside"),
    ('{ control = "fixed", command = 0.5, mode = "on-off" }', None, "a fixed opening has no mode"),
    ('{ control = "skyhook", c_sky = 1.0, valve = 2 }', None, "unknown key"),
    ('{ control = "skyhook", c_sky = 1.0 }', "k = 40000.0", "needs a rectilinear unit (m) with a "
     "passive damper"),
])
def test_a_mistake_in_a_semi_active_table_gives_one_line(tmp_path, capsys, semi_active, law,
                                                         fragment):
    from ridsim_sym.cli import main
    path = semi_active_file(tmp_path, semi_active, *([law] if law else []))
    assert main(["modes", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert fragment in err and len(err.splitlines()) == 1, err


def test_the_semi_active_example_rides_better_than_the_passive_one(tmp_path, capsys):
    """Over LETE48 at 20 km/h, skyhook within 0.2-2.5 x the passive damper roughly halves the
    absorbed power of the passive example, and reports its actuators; holding the valves open
    (c_sky = 0: F_min) is worse than either."""
    import json
    from ridsim_sym.cli import main
    runs = {}
    for name, vehicle, extra in (
            ("passive", "two-axle.toml", []),
            ("skyhook", "two-axle-semiactive.toml", []),
            ("open", "two-axle-semiactive.toml", ["--set", "susp1_sa_c_sky=0",
                                                  "--set", "susp2_sa_c_sky=0"])):
        assert main(["simulate", str(EXAMPLES / vehicle), "--course", "lete48", "--speed", "20",
                     "--t-end", "12", "--out", str(tmp_path / f"{name}.h5"), "--json",
                     *extra]) == 0
        runs[name] = json.loads(capsys.readouterr().out)["metrics"]
    assert runs["skyhook"]["absorbed_power_w"] < 0.7 * runs["passive"]["absorbed_power_w"]
    assert runs["open"]["absorbed_power_w"] > runs["passive"]["absorbed_power_w"]
    assert "actuator_rms_force_n" not in runs["passive"]
    for key in ("actuator_rms_force_n", "actuator_mean_power_w", "actuator_energy_j",
                "actuator_saturated_s"):
        assert runs["skyhook"][key] > 0
    # a semi-active damper only dissipates, and the energy is the mean power over the record
    np.testing.assert_allclose(runs["skyhook"]["actuator_energy_j"],
                               runs["skyhook"]["actuator_mean_power_w"] * 12.0, rtol=0.01)


def test_every_job_takes_a_controlled_vehicle_as_it_is(tmp_path, capsys):
    """limits, nrmm, a study sweep and optimize run the semi-active example with no special
    casing: the law's gain is a parameter like any other (the sweep and the design vary
    susp?_sa_c_sky), and the actuator metrics come with every run."""
    import json
    from ridsim_sym.cli import main
    vehicle = str(EXAMPLES / "two-axle-semiactive.toml")
    assert main(["limits", vehicle, "--kind", "ride", "--course", "lete48",
                 "--seeds", "1", "--out", str(tmp_path / "limits.h5"), "--json"]) == 0
    ride = json.loads(capsys.readouterr().out)
    assert ride["speed_kmh"] is not None and 3 < ride["speed_kmh"] < 90
    assert main(["nrmm", vehicle, "--rms", "2", "--heights", "10", "--seeds", "1",
                 "--workers", "1", "--out", str(tmp_path / "nrmm.h5"), "--json"]) == 0
    curves = json.loads(capsys.readouterr().out)
    assert curves["ride"][0]["speed_kmh"] is not None
    assert curves["shock"][0]["outcome"] in ("found", "below range")     # 10 in: a light car
    study = tmp_path / "study.toml"
    study.write_text(f'name = "skyhook-gain"\ndescription = "c_sky"\nvehicle = "{vehicle}"\n'
                     'metrics = ["absorbed_power_w", "actuator_rms_force_n"]\n'
                     '[[runs]]\ncourse = "lete48"\nspeed_kmh = 20.0\nt_end = 6.0\n'
                     '[vary]\nmethod = "grid"\n[vary.parameters]\n'
                     '"susp?_sa_c_sky" = [0.0, 6300.0]\n')
    assert main(["sweep", str(study), "--workers", "1", "--out", str(tmp_path / "s.h5"),
                 "--json"]) == 0
    capsys.readouterr()
    assert main(["report", str(tmp_path / "s.h5"), "--json"]) == 0
    by_gain = {row["point"]["susp?_sa_c_sky"]: row["metrics"]
               for row in json.loads(capsys.readouterr().out)["rows"]}
    open_valve, skyhook = by_gain[0.0], by_gain[6300.0]
    assert skyhook["absorbed_power_w"] < 0.7 * open_valve["absorbed_power_w"]
    assert skyhook["actuator_rms_force_n"] > open_valve["actuator_rms_force_n"] > 0
    problem = tmp_path / "problem.toml"
    problem.write_text(f'name = "skyhook"\ndescription = "the skyhook gain"\n'
                       f'vehicle = "{vehicle}"\n'
                       '[[variables]]\nname = "c_sky"\nparameters = "susp?_sa_c_sky"\n'
                       'range = [2000.0, 12000.0]\n'
                       '[[objectives]]\nmetric = "absorbed_power_w"\ncourse = "lete48"\n'
                       'speed_kmh = 20.0\nt_end = 6.0\n'
                       '[[constraints]]\nmetric = "actuator_rms_force_n"\ncourse = "lete48"\n'
                       'speed_kmh = 20.0\nt_end = 6.0\nmax = 5000.0\n'
                       '[method]\nmax_evaluations = 8\n')
    assert main(["optimize", str(problem), "--workers", "1", "--out", str(tmp_path / "o.h5"),
                 "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert 2000.0 <= report["optimum"]["x"]["c_sky"] <= 12000.0
    power, force = "absorbed_power_w[lete48@20kmh]", "actuator_rms_force_n[lete48@20kmh]"
    assert report["optimum"]["values"][power] <= report["baseline"]["values"][power] * 1.000001
    assert report["optimum"]["values"][force] <= 5000.0 * 1.01
