"""`ridsim calibrate` (ridsim_sym/calibrate.py): known values recovered from noisy synthetic
measurements within the standard errors it reports, an estimate the runs cannot see named and
refused a value, the overlay file (extends, scales, provenance in the archive), a measured
trace giving the metrics the model's own trace gives, and bad measurement files one line."""
import math
from pathlib import Path

import numpy as np
import pytest

from ridsim_sym import pipeline
from ridsim_sym.calibrate import (MEASUREMENTS, EXAMPLE, calibrate, json_schema,
                                  measurements_markdown, trace_file_metrics)
from ridsim_sym.cli import main
from test_bands import ESTIMATES as BAND_ESTIMATES

EXAMPLE_VEHICLE = Path(__file__).resolve().parents[1] / "examples" / "two-axle.toml"
RATES = "[[estimates]]" + BAND_ESTIMATES.split("[[estimates]]")[1]     # susp?_k, x0.5-2
ESTIMATES = RATES + """\
[[estimates]]
name = "DAMPING"
value = 2000.0
unit = "N s/m"
source = "made up for the test"
calibrated_against = "nothing"
parameters = "susp?_c"
range = [0.5, 2.0]
range_reason = "a factor of two either way"
[[estimates]]
name = "HULL_DAMPING"
value = 100000.0
unit = "N s/m"
source = "made up for the test: the hull never touches the ground on these runs"
calibrated_against = "nothing"
parameters = "C_hull_*"
range = [0.5, 2.0]
range_reason = "a factor of two either way"
"""
RUNS = [("bump-15", 15.0), ("bump-25", 25.0)]
METRICS = ("seat_peak_g", "seat_rms_g", "pitch_rms_rad_s2")
TRUTH = {"susp?_k": 1.25, "susp?_c": 0.8}
SIGMA = 0.02


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """The two-axle example with three estimates, and measurements made with its rates x1.25
    and dampers x0.8, each metric with 2 % noise (seeded) and said to have it."""
    folder = tmp_path_factory.mktemp("calibrate")
    vehicle = folder / "small.toml"
    vehicle.write_text(EXAMPLE_VEHICLE.read_text().split("[[estimates]]")[0] + ESTIMATES)
    noise = np.random.default_rng(7).standard_normal((len(RUNS), len(METRICS)))
    lines = ['vehicle = "small"']
    for (name, speed), z in zip(RUNS, noise):
        case = pipeline.prepare(str(vehicle), "triangle-bump", speed_kmh=speed)
        names = case.model.parameters.names
        nominal = dict(zip(names, case.model.parameters.values()))
        truth = {n: nominal[n] * f for p, f in TRUTH.items() for n in names
                 if __import__("fnmatch").fnmatchcase(n, p)}
        case = pipeline.prepare(str(vehicle), "triangle-bump", speed_kmh=speed, overrides=truth)
        metrics = pipeline.run(case, 2.0)[3]
        lines += ["[[runs]]", f'name = "{name}"', 'course = "triangle-bump"',
                  f"speed_kmh = {speed}", "duration_s = 2.0", f"uncertainty = {SIGMA}",
                  "[runs.measured]"]
        lines += [f"{m} = {metrics[m] * math.exp(SIGMA * e)!r}" for m, e in zip(METRICS, z)]
    measurements = folder / "runs.toml"
    measurements.write_text("\n".join(lines) + "\n")
    return folder, vehicle, measurements


def test_known_values_are_recovered_within_the_standard_errors_reported(small):
    _, vehicle, measurements = small
    fit = calibrate(str(vehicle), measurements, ["RATES", "DAMPING"])
    rows = {e["name"]: e for e in fit["estimates"]}
    for name, pattern in (("RATES", "susp?_k"), ("DAMPING", "susp?_c")):
        row = rows[name]
        assert row["identified"] and not row["at_bound"]
        # informative (2 % noise on six metrics; the two scales trade off over these runs,
        # correlated 0.98: 15-18 % on each, measured), and honest (3 sigma)
        assert row["se_log"] < 0.25, row
        assert abs(math.log(row["scale"] / TRUTH[pattern])) < 3 * row["se_log"], row
        assert row["p5"] < row["value"] < row["p95"]
    assert fit["unidentified"] == [] and fit["dof"] == 4
    assert fit["chi2"] < fit["cost_file"] / 10        # the file's values miss; the fit does not
    assert set(fit["correlations"]) == {"RATES", "DAMPING"}
    for run in fit["runs"]:
        for row in run["metrics"].values():           # residuals of the stated 2 % noise
            assert abs(row["residual_pct"]) < 6 and math.isfinite(row["loo_pct"])


def test_an_estimate_the_runs_cannot_see_is_named_and_gets_no_value(small, capsys):
    """The hull never touches the ground on these runs: HULL_DAMPING's column of the Jacobian
    is 0. It is named, given no value, left out of the overlay; the rates are still fitted."""
    folder, vehicle, measurements = small
    overlay = folder / "stops.toml"
    assert main(["calibrate", str(vehicle), str(measurements), "--estimates",
                 "RATES,HULL_DAMPING", "--overlay", str(overlay)]) == 0
    out = capsys.readouterr().out
    assert "not identified" in out and "warning: HULL_DAMPING" in out
    text = overlay.read_text()
    assert '"susp?_k"' in text and "C_hull" not in text
    assert 'unidentified = ["HULL_DAMPING"]' in text
    fit = calibrate(str(vehicle), measurements, ["RATES", "HULL_DAMPING"])
    rows = {e["name"]: e for e in fit["estimates"]}
    assert rows["HULL_DAMPING"]["value"] is None and rows["RATES"]["identified"]


def test_the_overlay_extends_the_vehicle_scales_it_and_its_runs_carry_the_fit(small, capsys):
    import json

    import h5py
    folder, vehicle, measurements = small
    overlay = folder / "fit.toml"
    before = vehicle.read_text()
    assert main(["calibrate", str(vehicle), str(measurements), "--estimates", "RATES,DAMPING",
                 "--overlay", str(overlay), "--json"]) == 0
    fit = json.loads(capsys.readouterr().out)
    assert vehicle.read_text() == before                     # the original is never changed
    from ridsim_sym.vehicles import vehicle as build
    from ridsim_sym.components import course
    scaled = build(str(overlay), course("flat")).model.parameters
    plain = build(str(vehicle), course("flat")).model.parameters
    rates = {e["name"]: e["scale"] for e in fit["estimates"]}
    assert scaled["susp1_k"].default == pytest.approx(plain["susp1_k"].default * rates["RATES"])
    assert scaled["susp2_c"].default == pytest.approx(plain["susp2_c"].default
                                                      * rates["DAMPING"])
    assert scaled["I_h"].default == plain["I_h"].default
    # the overlay's run at the fit's tolerance (pipeline.GRADIENT_RTOL) reproduces the fit's
    # prediction, and its archive holds the provenance
    archive = folder / "run.h5"
    assert main(["simulate", str(overlay), "--course", "triangle-bump", "--speed", "15",
                 "--t-end", "2", "--rtol", "1e-5", "--out", str(archive), "--json"]) == 0
    metrics = json.loads(capsys.readouterr().out)["metrics"]
    fitted = fit["runs"][0]["metrics"]["seat_rms_g"]["fitted"]
    assert metrics["seat_rms_g"] == pytest.approx(fitted, rel=1e-6)
    with h5py.File(archive) as f:
        spec = json.loads(next(iter(f["runs"].values())).attrs["vehicle_spec"])
    assert spec["calibration"]["measurements_sha256"] == fit["measurements_sha256"]
    from ridsim_sym.io.archive import list_runs, run_provenance
    provenance = run_provenance(archive, list_runs(archive)[0])
    assert provenance["calibration"]["scales"]["susp?_k"] == pytest.approx(rates["RATES"])
    # the bands sample the fitted range, not the file's factor of two
    from ridsim_sym.bands import sampled_estimates
    from ridsim_sym.vehicles.files import load
    ranges = {e["name"]: e["range"] for e in sampled_estimates(load(overlay), ["susp1_k"])}
    low, high = ranges["RATES"]
    se_log = {e["name"]: e["se_log"] for e in fit["estimates"]}["RATES"]
    assert [low, high] == pytest.approx([math.exp(-1.6449 * se_log), math.exp(1.6449 * se_log)],
                                        rel=1e-4)
    assert 0.5 < low < 1 < high < 2                     # inside the file's factor of two
    # a second calibration to the same overlay name keeps the first
    assert main(["calibrate", str(vehicle), str(measurements), "--estimates", "RATES",
                 "--overlay", str(overlay)]) == 2
    assert "--force" in capsys.readouterr().err


def test_a_measured_trace_gives_the_metrics_the_models_own_trace_gives(tmp_path):
    """The same 25 Hz low-pass, peak and rms: the trace CSV of a run's own outputs, in g and
    rad/s^2 with their units in the header, gives that run's metrics."""
    case = pipeline.prepare(str(EXAMPLE_VEHICLE), "triangle-bump", speed_kmh=20.0)
    result, _, _, metrics = pipeline.run(case, 2.0)
    from ridsim_sym.ride.metrics import G as g
    rows = ["t_s,seat_acc_g,pitch_acc_rad_s2"] + [
        f"{float(t)!r},{float(a) / g!r},{float(p)!r}" for t, a, p in zip(result.t, result.outputs["seat_acc_y"],
                                                   result.outputs["pitch_acc"])]
    path = tmp_path / "trace.csv"
    path.write_text("\n".join(rows) + "\n")
    measured = trace_file_metrics(path, "test")
    assert set(measured) == {"seat_peak_g", "seat_rms_g", "pitch_rms_rad_s2",
                             "absorbed_power_w", "seat_wk_rms_m_s2", "seat_vdv_m_s175"}
    for name, value in measured.items():
        assert value == pytest.approx(metrics[name], rel=1e-9), name


GOOD_RUN = ('[[runs]]\nname = "a"\ncourse = "triangle-bump"\nspeed_kmh = 15.0\n'
            'duration_s = 2.0\n[runs.measured]\nseat_peak_g = 0.5\n')


@pytest.mark.parametrize("text, fragment", [
    ("", "runs: missing"),
    (GOOD_RUN.replace("speed_kmh", "speed"), "unknown key 'speed'"),
    (GOOD_RUN + GOOD_RUN, "'a' names two runs"),
    (GOOD_RUN.replace("seat_peak_g = 0.5", "seat_peak_g = 500.0"), "physical range"),
    (GOOD_RUN.replace("[runs.measured]\nseat_peak_g = 0.5\n", ""), "gives no measured metric"),
    (GOOD_RUN.replace("duration_s = 2.0", 'duration_s = 2.0\nfit = ["seat_rms_g"]'),
     "seat_rms_g not measured"),
    (GOOD_RUN.replace("duration_s = 2.0", "duration_s = 2.0\nwindow_s = [1.0, 3.0]"),
     "after the run's duration_s"),
    (GOOD_RUN.replace("duration_s = 2.0", 'duration_s = 2.0\ntrace = "bad.csv"'),
     "the header must name t_s"),
    (GOOD_RUN.replace("duration_s = 2.0", 'duration_s = 2.0\ntrace = "slow.csv"'),
     "below the 60 Hz"),
    ('vehicle = "m923"\n' + GOOD_RUN, "but the vehicle calibrated is"),
])
def test_a_bad_measurements_file_gives_one_line_and_exit_2(tmp_path, capsys, text, fragment):
    (tmp_path / "bad.csv").write_text("time,seat\n0,1\n1,2\n2,3\n")
    (tmp_path / "slow.csv").write_text("t_s,seat_acc_g\n0,0.1\n0.1,0.2\n0.2,0.1\n")
    path = tmp_path / "m.toml"
    path.write_text(text)
    assert main(["calibrate", str(EXAMPLE_VEHICLE), str(path), "--estimates",
                 "everything"]) == 2
    err = capsys.readouterr().err
    assert fragment in err and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize("extra, fragment", [
    (["--estimates", "NOPE"], "unknown estimate 'NOPE'"),
    (["--estimates", ","], "give estimate names"),
    (["--overlay", "fit.txt"], "ends in .toml")])
def test_an_unknown_estimate_or_a_bad_overlay_name_is_one_line(tmp_path, capsys, extra,
                                                                fragment):
    path = tmp_path / "m.toml"
    path.write_text(GOOD_RUN)
    assert main(["calibrate", str(EXAMPLE_VEHICLE), str(path), *extra]) == 2
    err = capsys.readouterr().err
    assert fragment in err and len(err.strip().splitlines()) == 1, err


def test_the_measurements_reference_and_its_json_schema_are_generated(capsys):
    jsonschema = pytest.importorskip("jsonschema")
    import tomllib
    root = Path(__file__).resolve().parents[1]
    assert (root / "docs" / "measurements_file.md").read_text().strip() == \
        measurements_markdown().strip()
    jsonschema.validate(tomllib.loads(EXAMPLE), json_schema())
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"runs": [{"name": "a"}]}, json_schema())
    assert set(MEASUREMENTS.keys) == {"vehicle", "description", "runs"}


def test_calibrating_a_calibrated_vehicle_keeps_the_earlier_scale(small, capsys):
    """The overlay of an overlay: tables merge key by key, so the second fit writes the product
    of both scales (they apply to the original file's values); refitting the same runs then
    lands where the first fit did, not back at the file's values times the small second scale."""
    import json
    folder, vehicle, measurements = small
    first, second = folder / "first.toml", folder / "second.toml"
    for source, out in ((vehicle, first), (first, second)):
        assert main(["calibrate", str(source), str(measurements), "--estimates",
                     "RATES,DAMPING", "--overlay", str(out), "--json"]) == 0
        fit = json.loads(capsys.readouterr().out)
    once = {e["name"]: e for e in calibrate(str(vehicle), measurements,
                                            ["RATES", "DAMPING"])["estimates"]}
    from ridsim_sym.components import course
    from ridsim_sym.vehicles import vehicle as build
    twice = build(str(second), course("flat")).model.parameters
    plain = build(str(vehicle), course("flat")).model.parameters
    assert twice["susp1_k"].default / plain["susp1_k"].default == pytest.approx(
        once["RATES"]["scale"], rel=0.02)
    assert {e["name"]: e["scale"] for e in fit["estimates"]} == pytest.approx(
        {"RATES": 1.0, "DAMPING": 1.0}, abs=0.02)            # the second fit moves nothing
