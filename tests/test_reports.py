"""The report machinery of `validate` and `bench`, on small models (the full runs are figures,
not tests)."""
import json
from types import SimpleNamespace

import h5py
import numpy as np

from models import quarter_car
from ridsim_sym.bench import solve_ivp_run
from ridsim_sym.io import write_report
from ridsim_sym.solvers import build, simulate, static_equilibrium
from ridsim_sym.validate import markdown


def test_solve_ivp_driven_by_the_compiled_functions_follows_idas():
    """The explicit-ODE form the benchmark hands to solve_ivp is the same problem: released from
    a displaced state, both integrators give the same trajectory."""
    model = build(quarter_car())
    p = model.p()
    q0 = static_equilibrium(model, p).q + np.array([0.02, 0.0])
    idas = simulate(model, p, q0, 1.0, rtol=1e-8, atol=1e-10)
    _, ivp = solve_ivp_run(SimpleNamespace(model=model, p=p), q0, 1.0, 1e-8, 1e-10, None)
    assert ivp.success
    assert np.max(np.abs(ivp.y[0] - idas.q[:, 0])) < 2e-6        # 1e-4 of the 2 cm release


def test_validation_report_goes_to_markdown_and_the_archive(tmp_path):
    rows = [{"quantity": "bounce Hz", "target": 1.856, "thesis": 1.856, "ours": 1.85,
             "error_pct": -0.32}]
    predictions = [{"condition": "x", "seat_peak_g": 1.0, "seat_rms_g": 0.2,
                    "pitch_rms_rad_s2": 1.5, "absorbed_power_w": 3.0}]
    text = markdown(rows, predictions)
    assert "| bounce Hz | 1.856 | 1.856 | 1.85 | -0.3 |" in text and "| x | 1.000 |" in text
    archive = tmp_path / "v.h5"
    write_report(archive, "validation", {"rows": rows}, text)
    with h5py.File(archive) as f:
        assert json.loads(f["reports/validation"].attrs["rows"])["rows"] == rows
        assert f["reports/validation"].attrs["markdown"] == text
