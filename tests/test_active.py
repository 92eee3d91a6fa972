"""Active actuators and the LQR designed on the exact linearisation (components/active.py,
ridsim_sym/control.py)."""
import json
import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from ridsim_sym import pipeline
from ridsim_sym.cli import main
from ridsim_sym.components.active import Active
from ridsim_sym.control import design_lqr
from ridsim_sym.core import Frame, Model
from ridsim_sym.solvers import build

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
EXAMPLE = EXAMPLES / "two-axle-active.toml"


def closed_loop_file(tmp_path, gain="gain.toml"):
    """The example with its gain file in tmp_path (MODEL I reads `gain` beside the file)."""
    text = EXAMPLE.read_text().replace('extends = "two-axle.toml"',
                                       f'extends = "{EXAMPLES / "two-axle.toml"}"')
    text = text.replace('gain = "two-axle-active-gain.toml"', f'gain = "{gain}"')
    path = tmp_path / "active.toml"
    path.write_text(text)
    return path


def test_the_closed_loop_poles_are_those_of_A_minus_BK(tmp_path, capsys):
    """The gain designed on the open-loop model (MODEL I-open), written and read back by the
    closed-loop model (MODEL I): its compiled equations' exact linearisation is A - B K of the
    design, matrix and poles, to 1e-8; and the design stabilises faster than the passive."""
    path = closed_loop_file(tmp_path)
    assert main(["control", "design", str(path), "--model", "I-open", "--seat-acc", "0.1",
                 "--travel", "0.1", "--out", str(tmp_path / "gain.toml"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["actuators"] == ["susp1_actuator", "susp2_actuator"]
    design = design_lqr(pipeline.prepare(str(path), "flat", model="I-open", compile_c=False),
                        seat_acc=0.1, travel=0.1)
    closed = pipeline.linearize(pipeline.prepare(str(path), "flat", model="I", compile_c=False))
    assert closed.states == design["states"]
    expected = design["A"] - design["B"] @ design["K"]
    scale = np.abs(expected).max()
    np.testing.assert_allclose(closed.A, expected, atol=1e-8 * scale)
    poles = np.sort_complex(np.linalg.eigvals(closed.A))
    np.testing.assert_allclose(poles, np.sort_complex(design["closed_loop_poles"]),
                               atol=1e-8 * np.abs(poles).max())
    assert np.all(poles.real < 0)
    # the terrain reference enters the closed loop's elevation inputs: B_z + B_u K S
    k = len(design["terrain"])
    assert closed.inputs[:k] == design["terrain"]
    plant = pipeline.linearize(pipeline.prepare(str(path), "flat", model="I-open",
                                                compile_c=False))
    expected_B = plant.B[:, :k] + design["B"] @ design["K"] @ design["S"]
    np.testing.assert_allclose(closed.B[:, :k], expected_B, atol=1e-8 * np.abs(expected_B).max())
    # S is the configuration of rest on the elevations: A S + B_z = 0
    np.testing.assert_allclose(plant.A @ design["S"], -plant.B[:, :k],
                               atol=1e-9 * np.abs(plant.B).max())
    # the B of the design: each actuator's lag, 2 pi f_b on its own row
    B = design["B"]
    for k, name in enumerate(design["actuators"]):
        column = np.zeros(len(design["states"]))
        column[design["states"].index(name)] = 2 * math.pi * 10.0
        np.testing.assert_allclose(B[:, k], column, rtol=1e-12)


@pytest.mark.parametrize("example, model, seat_acc, travel", [
    ("two-axle-active", "I-open", 0.1, 0.1), ("m113a1-b-active", "III-active-open", 3.0, 0.05)])
def test_the_committed_example_gain_is_the_design_its_comment_names(example, model, seat_acc,
                                                                    travel):
    """The examples' gain files are what `ridsim control design` writes for them today, with
    the weights their comments give (a change to the model or the design that leaves one
    stale fails here)."""
    import tomllib
    committed = tomllib.loads((EXAMPLES / f"{example}-gain.toml").read_text())
    assert f"--seat-acc {seat_acc:g}" in (EXAMPLES / f"{example}.toml").read_text()
    design = design_lqr(pipeline.prepare(str(EXAMPLES / f"{example}.toml"), "flat",
                                         model=model, compile_c=False),
                        seat_acc=seat_acc, travel=travel)
    assert committed["states"] == design["states"]
    assert committed["terrain"] == design["terrain"]
    for key in ("K", "S"):
        np.testing.assert_allclose(committed[key], design[key], rtol=1e-6,
                                   atol=1e-9 * np.abs(design[key]).max())


def actuator_model(limit=3000.0, rate_limit=2.0e5, bandwidth=10.0):
    m = Model("actuator")
    y = m.coordinate("y")
    m.body("mass", 100.0, 0.0, Frame(ca.vertcat(0, y.q), 0))
    m.element("spring", y.q, 1.0e4 * y.q)
    force = Active(bandwidth, limit, rate_limit).force(m, "unit", "unit", y.qd)
    m.element("actuator", y.q, 0, force)
    return m


def test_the_actuator_meets_its_bandwidth_force_and_rate_limits():
    """At prescribed states: the force state's rate is 2 pi f_b (u - f) for small demands (the
    linear lag the design sees), never beyond the rate limit, and drives f towards at most the
    force limit however large the demand."""
    model = build(actuator_model(), compile_c=False)
    ode = model.system("cvodes")
    n = model.n
    k = model.coordinate_names.index("unit_actuator")

    def f_rate(force, demand):
        p = model.p({"unit_act_demand": demand})
        x = np.zeros(2 * n)
        x[k] = force
        return float(np.array(ode(0.0, x, [], np.append(p, 0.0), [])[0]).ravel()[k])

    omega = 2 * math.pi * 10.0
    for demand, force in ((10.0, 0.0), (-5.0, 2.0), (0.0, 7.0)):
        # tanh(x) = x (1 - x^2 / 3): (u / F)^2 and (2 pi f_b u / R)^2, about 1e-5 here
        np.testing.assert_allclose(f_rate(force, demand), omega * (demand - force), rtol=1e-4)
    for demand in (1e4, 1e6, -1e6, 1e8):
        for force in (-2900.0, 0.0, 2900.0):
            rate = f_rate(force, demand)
            assert abs(rate) <= 2.0e5 * (1 + 1e-12)
            target = 3000.0 * math.tanh(demand / 3000.0)
            assert abs(target) <= 3000.0 and np.sign(rate) == np.sign(target - force)


@pytest.mark.parametrize("gain_text, fragment", [
    (None, "no such file"),
    ('actuators = ["susp1_actuator"]\nstates = ["y_h"]\n', "no 'K' in it"),
    ('actuators = ["susp1_actuator"]\nstates = ["y_h", "y_x"]\nK = [[1.0, 2.0]]\n',
     "the gain's state unknown state or output 'y_x'"),
    ('actuators = ["susp9_actuator"]\nstates = ["y_h"]\nK = [[1.0]]\n',
     "the gain's actuator unknown actuator 'susp9_actuator'"),
    ('actuators = ["susp1_actuator"]\nstates = ["y_h", "theta_h"]\nK = [[1.0]]\n',
     "K is 1 x 1, but it names 1 actuators and 2 states"),
    ('actuators = ["susp1_actuator"]\nstates = ["y_h"\n', "cannot be read"),
    ('actuators = ["susp1_actuator"]\nstates = ["y_h"]\nK = [[1.0]]\nS = [[1.0]]\n',
     "a terrain reference needs both S and terrain"),
    ('actuators = ["susp1_actuator"]\nstates = ["y_h"]\nK = [[1.0]]\nS = [[1.0]]\n'
     'terrain = ["wheel7"]\n', "the gain's terrain reference unknown contact 'wheel7'"),
])
def test_a_bad_gain_file_gives_one_line(tmp_path, capsys, gain_text, fragment):
    if gain_text is not None:
        (tmp_path / "gain.toml").write_text(gain_text)
    path = closed_loop_file(tmp_path)
    assert main(["modes", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert fragment in err and len(err.splitlines()) == 1, err


def test_control_design_refuses_what_it_cannot_design(tmp_path, capsys):
    for argv, fragment in (
            (["control", "design", str(EXAMPLES / "two-axle.toml"), "--out", str(tmp_path / "g.toml")],
             "no active actuators"),
            (["control", "design", str(EXAMPLE), "--model", "I-open",
              "--out", str(tmp_path / "g.txt")], "a gain file ends in"),
            (["control", "design", str(EXAMPLE), "--model", "I-open", "--travel", "-1",
              "--out", str(tmp_path / "g.toml")], "--travel must be a positive")):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert fragment in err and len(err.splitlines()) == 1, err
    (tmp_path / "old.toml").write_text("kept")
    assert main(["control", "design", str(EXAMPLE), "--model", "I-open",
                 "--out", str(tmp_path / "old.toml")]) == 2
    assert "exists: give --force" in capsys.readouterr().err
    assert (tmp_path / "old.toml").read_text() == "kept"


def test_the_lqr_example_rides_better_than_the_passive_one(tmp_path, capsys):
    """Over LETE48 at 20 km/h the LQR actuators (3 kN) more than halve the passive example's
    absorbed power; the open-loop plant (demand 0) rides as the passive vehicle does (its
    actuators follow a zero demand: no force)."""
    runs = {}
    for name, vehicle, model in (("passive", "two-axle.toml", "I"),
                                 ("open", "two-axle-active.toml", "I-open"),
                                 ("lqr", "two-axle-active.toml", "I")):
        assert main(["simulate", str(EXAMPLES / vehicle), "--model", model, "--course",
                     "lete48", "--speed", "20", "--t-end", "12", "--out",
                     str(tmp_path / f"{name}.h5"), "--json"]) == 0
        runs[name] = json.loads(capsys.readouterr().out)["metrics"]
    np.testing.assert_allclose(runs["open"]["absorbed_power_w"],
                               runs["passive"]["absorbed_power_w"], rtol=0.01)
    assert runs["open"]["actuator_rms_force_n"] == 0.0
    assert runs["lqr"]["absorbed_power_w"] < 0.5 * runs["passive"]["absorbed_power_w"]
    assert 0 < runs["lqr"]["actuator_peak_force_n"] <= 3000.0
    assert runs["lqr"]["actuator_drive_power_w"] > 0


def test_an_output_feedback_closes_the_loop_as_A_minus_B_K_C(tmp_path):
    """A gain over named outputs (the seat's vertical acceleration, a unit's deflection: any
    output is a sensor): the closed loop's linearisation is A - B K C with C those outputs'
    rows of the open loop's state space, though the seat's acceleration reads the
    accelerations (a rate may: core Model.rate)."""
    path = closed_loop_file(tmp_path)
    open_loop = pipeline.linearize(pipeline.prepare(str(path), "flat", model="I-open",
                                                    compile_c=False))
    design = design_lqr(pipeline.prepare(str(path), "flat", model="I-open", compile_c=False))
    sensors = ["seat_acc_y", "susp1_deflection", "susp2_deflection"]
    K = np.array([[300.0, 2.0e4, 0.0], [-150.0, 0.0, 2.0e4]])
    (tmp_path / "gain.toml").write_text(
        'actuators = ["susp1_actuator", "susp2_actuator"]\n'
        f'states = {json.dumps(sensors)}\n'
        f"K = [{', '.join('[' + ', '.join(map(repr, row)) + ']' for row in K.tolist())}]\n")
    closed = pipeline.linearize(pipeline.prepare(str(path), "flat", model="I", compile_c=False))
    C = open_loop.select(sensors).C
    expected = open_loop.A - design["B"] @ K @ C
    np.testing.assert_allclose(closed.A, expected, atol=1e-8 * np.abs(expected).max())


def sensed_oscillator(omega, **sensor):
    """A unit mass on a spring at omega rad/s, its velocity read through a sensor."""
    from ridsim_sym.components.sensors import sensed
    m = Model("sensed_oscillator")
    y = m.coordinate("y")
    m.body("mass", 1.0, 0.0, Frame(ca.vertcat(0, y.q), 0))
    m.element("spring", y.q, omega ** 2 * y.q, energy=0.5 * omega ** 2 * y.q ** 2)
    m.output("velocity", y.qd, "m/s")
    m.output("reading", sensed(m, "velocity", y.qd, "m/s", "velocity", **sensor), "m/s")
    return m


def test_a_sensor_delay_is_the_first_order_pade_of_its_delay():
    """An oscillation read through a delay T: in the steady state the reading has the
    signal's amplitude and lags it by 2 atan(omega T / 2), the first-order Pade's phase (a
    pure delay's omega T, to within its third-order term)."""
    from ridsim_sym.solvers import simulate, static_equilibrium
    omega, T = 2 * math.pi * 2.0, 0.02
    model = build(sensed_oscillator(omega, delay_s=T), compile_c=False)
    p = model.p()
    q0 = static_equilibrium(model, p).q + np.array([0.01, 0.0])
    result = simulate(model, p, q0, 3.0, rtol=1e-9, atol=1e-12, dt_out=1 / 600)
    late = result.t >= 1.0                                   # whole periods: 2 s = 4 T_osc
    t = result.t[late]
    basis = np.column_stack([np.sin(omega * t), np.cos(omega * t)])
    fit = lambda y: np.linalg.lstsq(basis, y, rcond=None)[0]
    (a, b), (c, d) = fit(result.outputs["velocity"][late]), fit(result.outputs["reading"][late])
    np.testing.assert_allclose(np.hypot(c, d), np.hypot(a, b), rtol=1e-4)
    lag = np.angle(complex(a, b) / complex(c, d))        # y = R sin(omega t + phase)
    np.testing.assert_allclose(lag, 2 * math.atan(omega * T / 2), rtol=1e-4)
    assert abs(lag - omega * T) < (omega * T) ** 3 / 12 * 1.01


def test_sensor_noise_has_its_rms_and_its_band():
    """The noise added to a reading of 0: over 38 s its rms is the level asked (within 3 %),
    its power lies below its band's edge, two sensors' noises are uncorrelated, and the same
    sensor and seed give the same noise (a run is reproducible), another seed another."""
    from ridsim_sym.components.sensors import sensed
    t = np.arange(0, 38.4, 1 / 400)     # whole periods of the 20/64 Hz line spacing: no leakage
    level = 0.3

    def noise(name, seed=0):
        m = Model(f"noise_{name}")
        reading = sensed(m, name, 0.0, "m/s", name, noise_rms=level, noise_hz=20.0, seed=seed)
        f = ca.Function("noise", [m.time, m.parameters.symbols], [reading])
        values = np.repeat(m.parameters.values()[:, None], len(t), axis=1)
        return np.array(f.map(len(t))(t[None, :], values)).ravel()

    a, b, a_again, a_other = noise("a"), noise("b"), noise("a"), noise("a", seed=1)
    rms = lambda x: np.sqrt(np.mean(x ** 2))
    np.testing.assert_allclose([rms(a), rms(b)], level, rtol=0.03)
    # 64 lines of independent phases: a correlation of about 1 / sqrt(128) = 0.09 at most
    assert abs(np.corrcoef(a, b)[0, 1]) < 0.3 and abs(np.corrcoef(a, a_other)[0, 1]) < 0.3
    np.testing.assert_array_equal(a, a_again)
    spectrum = np.abs(np.fft.rfft(a)) ** 2
    freq = np.fft.rfftfreq(len(a), 1 / 400)
    assert spectrum[freq > 21.0].sum() < 1e-6 * spectrum.sum()


@pytest.mark.parametrize("sensors, fragment", [
    ("{ seat_acc = { delay_s = 0.01 } }", "sensors: unknown signal of the gain 'seat_acc'"),
    ("{ y_h = { noise_rms = -1.0 } }", "noise_rms: must not be negative"),
    ("{ y_h = { lag = 1.0 } }", "unknown key 'lag'"),
    ("{ y_h = 3 }", "must be a table"),
])
def test_a_bad_sensor_entry_gives_one_line(tmp_path, capsys, sensors, fragment):
    path = closed_loop_file(tmp_path, gain=str(EXAMPLES / "two-axle-active-gain.toml"))
    text = path.read_text().replace("control = { gain =", f"control = {{ sensors = {sensors}, gain =")
    path.write_text(text)
    assert main(["modes", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert fragment in err and len(err.splitlines()) == 1, err


def test_a_noisy_delayed_feedback_still_rides_and_says_its_sensors(tmp_path, capsys):
    """The example's feedback with 5 ms of delay on its hull rates and 1 cm/s of noise on
    one: the run goes through, and the noise level is a parameter (--set takes it): switched
    off, the ride changes, by less than a fifth."""
    path = closed_loop_file(tmp_path, gain=str(EXAMPLES / "two-axle-active-gain.toml"))
    plain = path.read_text()
    path.write_text(plain.replace("control = { gain =", "control = { sensors = { y_h_d = { "
                                  "delay_s = 0.005, noise_rms = 0.01 }, theta_h_d = { "
                                  "delay_s = 0.005 } }, gain ="))
    runs = {}
    for label, extra in (("noisy", []), ("quiet", ["--set", "control_y_h_d_sensor_noise=0"])):
        assert main(["simulate", str(path), "--course", "lete48", "--speed", "15", "--t-end",
                     "5", "--out", str(tmp_path / f"{label}.h5"), "--json", *extra]) == 0
        runs[label] = json.loads(capsys.readouterr().out)["metrics"]
    assert runs["noisy"]["absorbed_power_w"] != runs["quiet"]["absorbed_power_w"]
    assert runs["noisy"]["absorbed_power_w"] == pytest.approx(runs["quiet"]["absorbed_power_w"],
                                                              rel=0.2)
