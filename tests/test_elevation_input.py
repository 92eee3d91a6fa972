"""`linearize --input elevation`: the elevation-only state space (the rate folded in), plain
where no output feels the rate at once, descriptor form where one does. Checked against the
two-input model's H_z + i w H_rate, against `ridsim frf`, and through python-control's own
frequency response."""
import json

import numpy as np
import pytest

from ridsim_sym import pipeline
from ridsim_sym.cli import main
from ridsim_sym.solvers.linear import linearize

W = 2 * np.pi * np.array([0.5, 1.3, 4.0, 11.0, 27.0])


def linear_model(vehicle):
    case = pipeline.prepare(vehicle, "flat", compile_c=False)
    return linearize(case.model, case.p, pipeline.equilibrium(case).q)


@pytest.mark.parametrize("vehicle", ["examples/two-axle.toml", "m113a1-B"])
def test_the_elevation_only_model_is_the_two_input_one_with_the_rate_folded_in(vehicle):
    two = linear_model(vehicle)
    k = len(two.input_x)
    H = two.frf(W)
    expected = H[:, :k] + 1j * W * H[:, k:]
    one = two.elevation_only()
    assert one.E is not None                 # every output: a wheel's acceleration feels z'
    assert one.inputs == two.inputs[:k] and not one.with_rates
    rows = np.isfinite(expected).all(axis=(1, 2))        # (|F| outputs at zero force: NaN)
    np.testing.assert_allclose(one.frf(W)[rows], expected[rows], rtol=1e-9,
                               atol=1e-9 * np.abs(expected[rows]).max())
    np.testing.assert_allclose(one.profile_response(W, 4.0)[rows],
                               two.profile_response(W, 4.0)[rows], rtol=1e-9, atol=1e-12)


def test_a_seats_response_over_newtonian_stations_is_an_ordinary_state_space_for_control(
        capsys, tmp_path):
    """The issue's trap: bode(sys['seat_acc_y', 'z_wheel1']) of the two-input model misses the
    rate channel; the elevation-only model's channel is the whole response, and python-control's
    frequency response of it, delayed per contact, is `ridsim frf`'s."""
    control = pytest.importorskip("control")
    two = linear_model("examples/two-axle.toml").select(["seat_acc_y"])
    one = two.elevation_only()
    assert one.E is None                          # the seat feels no wheel's rate at once
    system = one.to_control()
    speed_kmh = 30.0
    response = sum(
        control.frequency_response(system[0, j], W).complex.ravel()
        * np.exp(-1j * W * (one.input_x.max() - x) / (speed_kmh / 3.6))
        for j, x in enumerate(one.input_x))
    np.testing.assert_allclose(response, one.profile_response(W, speed_kmh / 3.6)[0],
                               rtol=1e-9)
    k = len(two.input_x)
    H = two.frf(W)
    wrong = control.frequency_response(two.to_control()[0, 0], W).complex.ravel()
    assert np.abs(wrong - (H[0, 0] + 1j * W * H[0, k])).max() > 1e-3 * np.abs(wrong).max()
    # and `ridsim frf` (the same linearisation, 200 frequencies): the same curve
    assert main(["frf", "examples/two-axle.toml", "--speed", str(speed_kmh), "--json", "-q"]) == 0
    frf = json.loads(capsys.readouterr().out)
    omega = 2 * np.pi * np.array(frf["f_hz"])
    np.testing.assert_allclose(np.abs(one.profile_response(omega, speed_kmh / 3.6)[0]),
                               frf["magnitude"], rtol=1e-9)


def test_linearize_writes_the_descriptor_form_with_its_E(tmp_path, capsys):
    out = tmp_path / "m.npz"
    assert main(["linearize", "m113a1-B", "--input", "elevation", "--out", str(out),
                 "--json", "-q"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["descriptor"] and summary["input_form"] == "elevation"
    data = np.load(out, allow_pickle=True)
    n = data["A"].shape[0]
    assert data["E"].shape == (n, n) and np.linalg.matrix_rank(data["E"]) < n
    assert main(["linearize", "examples/two-axle.toml", "--input", "elevation", "--outputs",
                 "seat_acc_y,hull_acc_y", "--json", "-q"]) == 0
    assert not json.loads(capsys.readouterr().out)["descriptor"]
    assert main(["linearize", "examples/two-axle.toml", "--outputs", "seat_acc", "-q"]) == 2
    assert "did you mean" in capsys.readouterr().err
