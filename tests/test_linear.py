"""The linearised model as a product: state space with terrain inputs, frequency responses,
export. Against the quarter car's closed-form transmissibility, the damped modes, and a file
round trip."""
import casadi as ca
import numpy as np
import pytest

from ridsim_sym import pipeline
from ridsim_sym.components import PointContactWheel, course
from ridsim_sym.core import Frame, Model
from ridsim_sym.solvers import build, natural_modes, static_equilibrium
from ridsim_sym.solvers.linear import linearize

MS, MU, KS, CS, KT, CT, R = 400.0, 40.0, 2.0e4, 1.5e3, 2.0e5, 300.0, 0.3


def quarter_car_on_a_contact():
    """Sprung and unsprung masses, a spring-damper between them, a point-contact tyre (linear
    spring and dashpot under the centre) on flat ground."""
    m = Model("quarter_car_contact")
    ys, yu = m.coordinate("y_s"), m.coordinate("y_u")
    m.body("sprung", MS, 0.0, Frame(ca.vertcat(0, 1.0 + ys.q), 0))
    m.body("unsprung", MU, 0.0, Frame(ca.vertcat(0, R + yu.q), 0))
    stroke = yu.q - ys.q
    m.element("suspension", stroke, KS * stroke, CS * m.velocity(stroke))
    PointContactWheel(m, "tyre", ca.vertcat(0, R + yu.q), R, KT, CT, course("flat"))
    m.output("sprung_acc", m.acceleration(ys.q), "m/s^2", "sprung mass acceleration")
    return m


def closed_form(omega):
    """X_s / Z of the two-mass quarter car: [[-w^2 m_s + k + iwc, -(k + iwc)], [-(k + iwc),
    -w^2 m_u + k + kt + iw(c + ct)]] [X_s, X_u] = [0, (kt + iw ct) Z]."""
    out = []
    for w in omega:
        s, t = KS + 1j * w * CS, KT + 1j * w * CT
        A = np.array([[-w ** 2 * MS + s, -s], [-s, -w ** 2 * MU + s + t]])
        out.append(np.linalg.solve(A, [0, t])[0])
    return np.array(out)


def test_quarter_car_transmissibility_is_the_closed_form():
    model = build(quarter_car_on_a_contact(), compile_c=False)
    p = model.p()
    settled = static_equilibrium(model, p, q0=[-0.03, -0.02])
    linear = linearize(model, p, settled.q)
    assert linear.inputs == ["z_tyre", "z_tyre_rate"] and linear.input_units == ["m", "m/s"]
    omega = 2 * np.pi * np.array([0.5, 1.0, 1.2, 3.0, 8.0, 10.0, 15.0, 30.0])
    ours = linear.profile_response(omega, speed=5.0)[linear.outputs.index("sprung_acc")]
    theirs = -omega ** 2 * closed_form(omega)
    np.testing.assert_allclose(ours, theirs, rtol=1e-9)
    # not trivially zero: the body resonance amplifies (~1.1 Hz), the wheel hop isolates
    displacement = np.abs(ours / omega ** 2)
    assert displacement[2] > 1.5 and displacement[-1] < 0.02


def test_the_state_matrix_has_the_damped_modes_and_the_file_round_trips(tmp_path):
    import scipy.io
    case = pipeline.prepare("m113a1-B", "flat", compile_c=False)
    settled, modes = pipeline.modes(case)
    linear = linearize(case.model, case.p, settled.q)
    n = case.model.n
    assert linear.A.shape == (2 * n, 2 * n) and linear.B.shape == (2 * n, 2 * 7)
    eigen = np.linalg.eigvals(linear.A)
    oscillating = np.sort(eigen[eigen.imag > 1e-9].imag / (2 * np.pi))
    np.testing.assert_allclose(oscillating, np.sort(modes.damped_f_hz), rtol=1e-9)
    # on flat ground the seven contacts' elevations raised together lift the vehicle bodily:
    # no steady acceleration anywhere (the profile response at w -> 0 of an acceleration)
    low = linear.profile_response([1e-3], speed=4.0)[:, 0]
    assert abs(low[linear.outputs.index("hull_acc_y")]) < 1e-4
    np.testing.assert_allclose(pipeline.linearize(case).A, linear.A, rtol=1e-6, atol=1e-9)
    path = tmp_path / "lin.mat"
    linear.to_mat(path)
    back = scipy.io.loadmat(path)
    for name in ("A", "B", "C", "D", "M", "K"):
        np.testing.assert_array_equal(back[name], getattr(linear, name))
    assert [str(s[0]) for s in back["inputs"].ravel()] == linear.inputs
    npz = tmp_path / "lin.npz"
    linear.save(npz)
    assert list(np.load(npz)["outputs"]) == linear.outputs
    import h5py
    linear.save(tmp_path / "lin.h5")
    with h5py.File(tmp_path / "lin.h5") as archive:
        np.testing.assert_array_equal(archive["B"][()], linear.B)
        assert [s.decode() for s in archive["states"][()]] == linear.states


def test_to_control_carries_the_names_or_says_what_to_install(monkeypatch):
    import sys

    from ridsim_sym.errors import InputError
    model = build(quarter_car_on_a_contact(), compile_c=False)
    p = model.p()
    linear = linearize(model, p, static_equilibrium(model, p, q0=[-0.03, -0.02]).q)
    control = pytest.importorskip("control")
    system = linear.to_control()
    assert system.input_labels == linear.inputs and system.output_labels == linear.outputs
    omega = np.array([2.0, 20.0])
    np.testing.assert_allclose(system(1j * omega), linear.frf(omega), rtol=1e-10)
    monkeypatch.setitem(sys.modules, "control", None)          # as if it were not installed
    with pytest.raises(InputError, match=r"pip install 'ridsim_sym\[control\]'"):
        linear.to_control()
    assert control.__name__ == "control"


def test_a_secant_linearisation_uses_the_secant_matrix():
    case = pipeline.prepare("m113a1-B", "flat", compile_c=False)
    settled = pipeline.equilibrium(case)
    secant = linearize(case.model, case.p, settled.q, stiffness="secant")
    f_secant = natural_modes(case.model, case.p, settled.q, stiffness="secant").f_hz
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(secant.M, secant.K)).real)
    np.testing.assert_allclose(np.sqrt(w2) / (2 * np.pi), f_secant, rtol=1e-9)
    with pytest.raises(Exception, match="unknown stiffness"):
        linearize(case.model, case.p, settled.q, stiffness="soft")


def test_linearize_cli_writes_the_matrices_with_their_names(tmp_path, capsys):
    import json
    from pathlib import Path

    from ridsim_sym.cli import main
    vehicle = str(Path(__file__).resolve().parents[1] / "examples" / "two-axle.toml")
    out = tmp_path / "lin.npz"
    assert main(["linearize", vehicle, "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["inputs"] == ["z_wheel1", "z_wheel2", "z_wheel1_rate", "z_wheel2_rate"]
    assert summary["shape"]["B"] == [8, 4] and len(summary["damped_f_hz"]) == 4
    saved = np.load(out)
    assert saved["A"].shape == (8, 8) and list(saved["states"])[:4] == summary["states"][:4]
    assert main(["linearize", vehicle, "--out", str(tmp_path / "lin.txt")]) == 2
    assert "must end in .mat, .npz or .h5" in capsys.readouterr().err


@pytest.mark.parametrize("f_hz", [1.5, 3.0, 6.0])
def test_the_profile_response_is_the_nonlinear_models_over_a_small_sine(tmp_path, f_hz):
    """The two-axle example (point contact, linear suspension) over a 4 mm sine at 36 km/h:
    the steady seat acceleration amplitude of the time-domain run, by a least-squares fit at
    the excitation frequency over the last 4 s of 8, against the linearised profile response
    times the amplitude (within 5 %; where the model is this linear, much closer)."""
    from pathlib import Path
    vehicle = str(Path(__file__).resolve().parents[1] / "examples" / "two-axle.toml")
    speed, amplitude = 10.0, 0.004
    wavelength = speed / f_hz
    x = np.arange(0.0, 100.0, 0.02)
    course_file = tmp_path / "sine.csv"
    np.savetxt(course_file, np.column_stack([x, amplitude * np.sin(2 * np.pi * x / wavelength)]),
               delimiter=",")
    case = pipeline.prepare(vehicle, str(course_file), speed_kmh=speed / pipeline.KMH,
                            compile_c=False)
    result, settled, _, _ = pipeline.run(case, 8.0, rtol=1e-6)
    t, seat = result.t, result.outputs["seat_acc_y"]
    steady = t > 4.0
    w = 2 * np.pi * f_hz
    basis = np.column_stack([np.cos(w * t[steady]), np.sin(w * t[steady]),
                             np.ones(steady.sum())])
    fit = np.linalg.lstsq(basis, seat[steady], rcond=None)[0]
    measured = np.hypot(fit[0], fit[1])
    linear = linearize(case.model, case.p, settled.q)
    predicted = amplitude * abs(linear.profile_response([w], speed)[
        linear.outputs.index("seat_acc_y"), 0])
    assert measured == pytest.approx(predicted, rel=0.05)
    assert measured > 0.05                               # the sine is felt


def test_frf_cli_gives_the_response_and_its_figure(tmp_path, capsys):
    import json
    from pathlib import Path

    from ridsim_sym.cli import main
    vehicle = str(Path(__file__).resolve().parents[1] / "examples" / "two-axle.toml")
    figure = tmp_path / "frf.png"
    assert main(["frf", vehicle, "--speed", "36", "--plot", str(figure), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["output"] == "seat_acc_y" and summary["unit"] == "m/s^2/m"
    assert len(summary["f_hz"]) == len(summary["magnitude"]) == 200
    assert 0.5 <= summary["peak_f_hz"] <= 30 and figure.stat().st_size > 10_000
    assert main(["frf", vehicle, "--output", "seat_acc"]) == 2
    assert "unknown output 'seat_acc'" in capsys.readouterr().err


def test_the_spectral_estimate_is_the_linear_models_run_over_the_same_course():
    """The two-axle example on the Belgian pave at 25 km/h: the spectral route (the course's
    PSD through the profile response) against the same linear model integrated over the same
    profile (scipy.signal.lsim: an independent, time-domain route) and against the nonlinear
    run, which is nearly linear there. Without the piecewise-linear profile's sinc^4 the
    spectral absorbed power was 40 % high."""
    import scipy.signal
    from pathlib import Path

    from ridsim_sym.ride.metrics import trace_metrics
    from ridsim_sym.ride.spectral import spectral_ride
    vehicle = str(Path(__file__).resolve().parents[1] / "examples" / "two-axle.toml")
    speed_kmh = 25.0
    speed = speed_kmh * pipeline.KMH
    case = pipeline.prepare(vehicle, "belgian-pave", speed_kmh=speed_kmh, compile_c=False)
    settled = pipeline.equilibrium(case)
    linear = linearize(case.model, case.p, settled.q)
    estimate = spectral_ride(linear, case.course, speed)
    on = (case.course.x[0] - linear.input_x.min()) / speed
    off = (case.course.x[-1] - linear.input_x.max()) / speed
    result, *_ = pipeline.run(case, off)
    t = result.t
    z = np.interp(linear.input_x[None, :] + speed * t[:, None], case.course.x, case.course.y)
    u = np.hstack([z, np.gradient(z, t, axis=0)])
    _, y, _ = scipy.signal.lsim(scipy.signal.StateSpace(linear.A, linear.B, linear.C, linear.D),
                                u, t)
    window = t >= on
    names = ("seat_acc_y", "hull_acc_y", "pitch_acc")
    linear_run = trace_metrics(t[window], {n: y[window, linear.outputs.index(n)] for n in names})
    nonlinear = trace_metrics(t[window], {n: result.outputs[n][window] for n in names})
    for run, tolerance in ((linear_run, 0.05), (nonlinear, 0.1)):
        assert estimate["rms_g"] == pytest.approx(run["seat_rms_g"], rel=tolerance)
        assert estimate["absorbed_power_w"] == pytest.approx(run["absorbed_power_w"],
                                                             rel=2 * tolerance)
        assert estimate["wk_rms_m_s2"] == pytest.approx(run["seat_wk_rms_m_s2"], rel=tolerance)


def test_spectral_cli_gives_the_three_metrics_in_milliseconds(capsys, tmp_path):
    import json
    from pathlib import Path

    from ridsim_sym.cli import main
    vehicle = str(Path(__file__).resolve().parents[1] / "examples" / "two-axle.toml")
    assert main(["spectral", vehicle, "--course", "belgian-pave", "--speed", "25",
                 "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["course"] == "belgian-pave" and summary["course_seed"] == 0
    assert 0 < summary["rms_g"] < 1 and summary["absorbed_power_w"] > 0
    assert summary["wall_s"] < 1.0
    assert main(["spectral", vehicle, "--speed", "-3"]) == 2
    capsys.readouterr()
    figure = tmp_path / "psd.png"
    assert main(["spectral", vehicle, "--plot", str(figure)]) == 0
    assert figure.stat().st_size > 10_000 and "figure:" in capsys.readouterr().out


def test_an_iso_8608_class_four_times_rougher_gives_four_times_the_power(capsys):
    import json
    from pathlib import Path

    from ridsim_sym.cli import main
    vehicle = str(Path(__file__).resolve().parents[1] / "examples" / "two-axle.toml")
    estimates = {}
    for iso_class in ("C", "D"):
        assert main(["spectral", vehicle, "--iso-class", iso_class, "--speed", "30",
                     "--json"]) == 0
        estimates[iso_class] = json.loads(capsys.readouterr().out)
    assert estimates["C"]["course"] == "ISO 8608 class C"
    ratio = lambda key: estimates["D"][key] / estimates["C"][key]
    assert ratio("absorbed_power_w") == pytest.approx(4.0, rel=1e-12)
    assert ratio("rms_g") == pytest.approx(2.0, rel=1e-12)
    assert main(["spectral", vehicle, "--iso-class", "Z"]) == 2
