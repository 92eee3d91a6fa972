"""docs/first_vehicle.md's file loads, runs, and has the frequencies its hand check gives:
quarter-car wheel hop, the pitch of two ride rates at +-a, and the hull-and-seat pair's two
frequencies from their 2x2 characteristic equation."""
import json
import re
from pathlib import Path

import numpy as np
import pytest

from ridsim_sym.cli import main

DOC = Path(__file__).resolve().parents[1] / "docs" / "first_vehicle.md"


def test_the_tutorials_vehicle_has_the_frequencies_worked_out_by_hand(tmp_path, capsys):
    import tomllib
    text = re.search(r"```toml\n(.*?)```", DOC.read_text(), re.S).group(1)
    path = tmp_path / "light-4x4.toml"
    path.write_text(text)
    spec = tomllib.loads(text)
    assert main(["modes", str(path), "--json", "-q"]) == 0
    modes = {m["dominant"]: m["f_hz"] for m in json.loads(capsys.readouterr().out)["modes"]}
    front, rear = spec["models"]["I"]["stations"]
    k, k_t, m_w = front["law"]["k"], front["contact_stiffness"], front["wheel_mass"]
    ride = k * k_t / (k + k_t)
    M, inertia = spec["hull"]["mass"], spec["hull"]["pitch_inertia"]
    m, k_s = spec["seat"]["mass"], spec["seat"]["law"]["k"]
    K = 2 * ride
    hz = lambda w2: np.sqrt(w2) / (2 * np.pi)
    bounce, seat = sorted(hz(np.roots([M * m, -(M * k_s + m * (K + k_s)), K * k_s])))
    assert modes["y_h"] == pytest.approx(bounce, rel=0.01)
    assert modes["y_0"] == pytest.approx(seat, rel=0.01)
    assert modes["theta_h"] == pytest.approx(hz(K * front["a"] ** 2 / inertia), rel=0.025)
    for wheel in ("y_w1", "y_w2"):
        assert modes[wheel] == pytest.approx(hz((k + k_t) / m_w), rel=0.005)
    assert front["a"] == -rear["a"]                       # the symmetry the hand check needs
