"""The report machinery of `validate` and `bench`, on small models (the full runs are figures,
not tests)."""
import json
from pathlib import Path
from types import SimpleNamespace

import h5py
import numpy as np
from pytest import approx

from models import quarter_car
from ridsim_sym.bench import solve_ivp_run
from ridsim_sym.io import write_report
from ridsim_sym.solvers import build, simulate, static_equilibrium
from ridsim_sym import pipeline
from ridsim_sym.validate import markdown, secant_and_tangent


def test_solve_ivp_driven_by_the_compiled_functions_follows_the_default_integrator():
    """The explicit-ODE form the benchmark hands to solve_ivp is the same problem: released from
    a displaced state, both integrators give the same trajectory."""
    model = build(quarter_car())
    p = model.p()
    q0 = static_equilibrium(model, p).q + np.array([0.02, 0.0])
    ours = simulate(model, p, q0, 1.0, rtol=1e-8, atol=1e-10)
    _, ivp = solve_ivp_run(SimpleNamespace(model=model, p=p), q0, 1.0, 1e-8, 1e-10, None)
    assert ivp.success
    assert np.max(np.abs(ivp.y[0] - ours.q[:, 0])) < 2e-6        # 1e-4 of the 2 cm release


def test_validation_report_goes_to_markdown_and_the_archive(tmp_path):
    rows = [{"quantity": "bounce Hz", "target": 1.856, "thesis": 1.856, "ours": 1.85,
             "error_pct": -0.32}]
    predictions = [{"condition": "x", "seat_peak_g": 1.0, "seat_rms_g": 0.2,
                    "pitch_rms_rad_s2": 1.5, "absorbed_power_w": 3.0},
                   {"condition": "y", "seat_peak_g": 1.0, "seat_rms_g": 0.2,
                    "pitch_rms_rad_s2": 1.5, "absorbed_power_w": 3.0,
                    "spread": {"seat_peak_g": [0.9, 1.1], "seat_rms_g": [0.1, 0.3],
                               "pitch_rms_rad_s2": [1.4, 1.6], "absorbed_power_w": [2.5, 3.5]}}]
    rows.append({"quantity": "MODEL I seat_peak_g", "target": 0.66, "thesis": None,
                 "ours": 0.726, "error_pct": 10.0})                   # not disclosed: a dash
    comparison = [{"wheel": "ideal-spring", "track": "2", "varied": "wheel", "wall_s": 0.07,
                   "seat_peak_g": 0.726, "seat_rms_g": 0.197, "pitch_rms_rad_s2": 0.8}]
    text = markdown(rows, predictions, comparison)
    assert "| bounce Hz | 1.856 | 1.856 | 1.85 | -0.3 |" in text and "| x | 1.000 |" in text
    assert "| MODEL I seat_peak_g | 0.66 | — | 0.726 | +10.0 |" in text
    assert ("| ideal-spring | 2 | 0.726 (+10 %) | 0.197 (+0 %) | 0.800 (-50 %) | 0.07 |"
            in text)
    assert "| y | 1.000 (0.900-1.100) |" in text and "3.00 (2.50-3.50) |" in text
    archive = tmp_path / "v.h5"
    write_report(archive, "validation", {"rows": rows}, text)
    with h5py.File(archive) as f:
        assert json.loads(f["reports/validation"].attrs["rows"])["rows"] == rows
        assert f["reports/validation"].attrs["markdown"] == text


def test_calibration_tangent_column_is_the_same_mode_not_the_same_rank(monkeypatch):
    """MODEL III's road-arm modes are ordered differently by the two stiffnesses (under the
    tangent the track couples them, two share theta_w2 as dominant): each secant mode in the
    targets' order gets the tangent frequency of its own mode, every tangent frequency once;
    station 5's is the tangent mode theta_w5 dominates, not the highest (rank would give it)."""
    monkeypatch.setenv("RIDSIM_COMPILE", "0")          # modes only: nothing worth compiling
    case = pipeline.prepare("m113a1-B", "flat", model="III")
    secant, tangent = secant_and_tangent(case)
    _, exact = pipeline.modes(case, "tangent")
    np.testing.assert_allclose(sorted(tangent), exact.f_hz, rtol=1e-9)
    of = {c: exact.f_hz[exact.dominant.index(c)] for c in ("y_h", "theta_h", "theta_w5")}
    np.testing.assert_allclose([tangent[0], tangent[1], tangent[6]],
                               [of["y_h"], of["theta_h"], of["theta_w5"]], rtol=1e-9)
    assert of["theta_w5"] < max(exact.f_hz) - 0.5
    assert secant[0] > secant[1] and all(t > s for s, t in zip(secant, tangent))


def test_the_run_cost_split_adds_up_and_its_compiled_part_is_the_run_states():
    """bench.where_the_time_goes: integrator + callbacks = the run's wall; callbacks = the
    compiled evaluations + the Python around them. run_costs times the compiled right-hand
    side over the run's own states (on the quarter-car: positive, and each state counted)."""
    from ridsim_sym.bench import run_costs, where_the_time_goes
    model = build(quarter_car())
    p = model.p()
    q0 = static_equilibrium(model, p).q + np.array([0.02, 0.0])
    result = simulate(model, p, q0, 1.0)
    rhs_s, jac_s = run_costs(SimpleNamespace(model=model, p=p), result)
    assert 0 < rhs_s < 1e-3 and 0 < jac_s < 1e-3
    row = {"wall_s": result.wall_s, **result.stats}
    split = where_the_time_goes(row, rhs_s, jac_s)
    assert split["integrator_s"] + split["callbacks_s"] == approx(result.wall_s)
    assert split["rhs_s"] + split["jacobian_s"] + split["callback_overhead_s"] == approx(
        split["callbacks_s"])
    assert split["rhs_s"] == approx(result.stats["nfevals"] * rhs_s)
    assert where_the_time_goes(dict(row, residual_wall_s=None, jacobian_wall_s=None), rhs_s,
                               jac_s)["integrator_s"] is None        # CasADi's own integrators


def test_bench_scaling_runs_one_nrmm_job_on_each_executor_and_finds_the_same_limits(
        monkeypatch, capsys):
    """bench --scaling's parallel part (bench.parallel_scaling) on a small job: the two-axle
    example's ride limit on one course sample and a shock limit, on pools of 1 and 2 workers:
    the same limits on both, the efficiency T_1 / (n T_n) of each (1 for the one-worker pool by
    definition), and the command prints it and refuses --quick with --scaling in one line."""
    from ridsim_sym import bench
    from ridsim_sym.cli import main
    from ridsim_sym.solvers.executors import LocalPool
    vehicle = str(Path(__file__).resolve().parents[1] / "examples" / "two-axle.toml")
    monkeypatch.setattr(bench, "SCALING_JOB", {"vehicle": vehicle, "rms_in": (2.0,),
                                               "heights_in": (10.0,), "seeds": 1})
    report = bench.parallel_scaling([LocalPool(1), LocalPool(2)])
    assert report["same_limits"] and not report["dask"]
    one, two = report["executors"]
    assert one["efficiency"] == approx(1.0) and one["runs"] == two["runs"] > 2
    assert two["efficiency"] == approx(one["wall_s"] / (2 * two["wall_s"]))
    assert main(["bench", "--quick", "--scaling"]) == 2
    assert "two different benchmarks" in capsys.readouterr().err
