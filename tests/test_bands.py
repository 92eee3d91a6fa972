"""Prediction bands over the estimates (ridsim_sym/bands.py, `validate --bands`): the ranges'
checks, the bundled files' ranges naming real parameters, and the machinery on a small
vehicle: a Latin hypercube through the sweep engine, the band around the point prediction,
the influence ranking, resuming."""
import json

import numpy as np
import pytest

from ridsim_sym.bands import run_bands, sampled_estimates
from ridsim_sym.cli import main
from ridsim_sym.components import course
from ridsim_sym.vehicles import bundled, vehicle
from ridsim_sym.vehicles.files import load
from test_nrmm import InProcess
from test_vehicle_files import SMALL

ESTIMATES = """
[[estimates]]
name = "RATES"
value = 40000.0
unit = "N/m"
source = "made up for the test"
calibrated_against = "nothing"
parameters = "susp?_k"
range = [0.5, 2.0]
range_reason = "a factor of two either way"
[[estimates]]
name = "PITCH"
value = 900.0
unit = "kg m^2"
source = "made up for the test"
calibrated_against = "nothing"
parameters = "I_h"
range = [0.99, 1.01]
range_reason = "known to 1 %"
"""


def test_every_bundled_estimate_says_its_range_or_why_it_has_none():
    """A range names parameters that exist in one of the file's MODELs (a mistyped glob would
    sample nothing, silently), and every estimate gives the reason for its width."""
    for name, path in bundled().items():
        spec = load(path)
        names = set()
        for model in spec["models"]:
            names |= set(vehicle(name, course("flat"), model=model).model.parameters.names)
        for estimate in spec.get("estimates", []):
            assert estimate.get("range_reason"), (name, estimate["name"])
            if "range" in estimate:
                assert sampled_estimates({"estimates": [estimate]}, names), \
                    (name, estimate["name"], estimate["parameters"])


@pytest.mark.parametrize("entry, fragment", [
    ('parameters = "I_h"\nrange = [1.2, 2.0]\nrange_reason = "x"', "0 < low <= 1 <= high"),
    ('parameters = "I_h"\nrange = [0.5]\nrange_reason = "x"', "0 < low <= 1 <= high"),
    ('parameters = "I_h"\nrange = [1.0, 1.0]\nrange_reason = "x"', "low < high"),
    ('range = [0.5, 2.0]\nrange_reason = "x"', "needs the parameters it varies")])
def test_a_bad_range_gives_one_line(tmp_path, capsys, entry, fragment):
    path = tmp_path / "v.toml"
    path.write_text(SMALL.replace('calibrated_against = "nothing"',
                                  f'calibrated_against = "nothing"\n{entry}'))
    assert main(["modes", str(path)]) == 2
    err = capsys.readouterr().err
    assert fragment in err and len(err.strip().splitlines()) == 1


def test_bands_on_a_small_vehicle_rank_the_estimate_that_matters(tmp_path, caplog,
                                                                  monkeypatch):
    path = tmp_path / "small.toml"
    path.write_text(SMALL.split("[[estimates]]")[0] + ESTIMATES)
    conditions = [{"vehicle": str(path), "course": "triangle-bump", "speed_kmh": 20.0,
                   "t_end": 2.0, "label": "bump", "targets": {"seat_peak_g": 1.0}}]
    report = run_bands(conditions, 32, 0, InProcess(), 1, tmp_path, model="I")
    rows = {r["metric"]: r for r in report["rows"]}
    peak = rows["seat_peak_g"]
    assert peak["failed"] == 0 and peak["p5"] < peak["median"] < peak["p95"]
    assert peak["p5"] <= peak["point"] <= peak["p95"]       # the file's values inside the band
    assert peak["inside"] == (peak["p5"] <= 1.0 <= peak["p95"])
    # the rates move by x4 across their range, the pitch inertia by 2 %: rates first
    for row in rows.values():
        assert row["ranking"][0][0] == "RATES" and row["ranking"][0][1] > 0.5, row
    again = run_bands(conditions, 32, 0, InProcess(stop_after=0), 1, tmp_path, model="I")
    assert again["rows"] == report["rows"]                  # resumed: nothing ran again
    # other samples: the archive's runs are of no use, and the bands start afresh, saying so
    import logging
    monkeypatch.setattr(logging.getLogger("ridsim_sym"), "propagate", True)  # a CLI test's
    with caplog.at_level("WARNING", logger="ridsim_sym"):                   # handler aside
        fewer = run_bands(conditions, 16, 0, InProcess(), 1, tmp_path, model="I")
    assert "start afresh" in caplog.text and fewer["rows"][0]["failed"] == 0


def test_without_salib_the_bands_say_how_to_get_it(monkeypatch, capsys):
    import sys
    for name in [m for m in sys.modules if m == "SALib" or m.startswith("SALib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "SALib", None)            # import SALib fails
    assert main(["validate", "--bands", "--no-predictions"]) == 2
    err = capsys.readouterr().err
    assert "pip install 'ridsim_sym[bands]'" in err and len(err.strip().splitlines()) == 1


def test_the_model_form_and_course_spreads_widen_each_side_in_quadrature():
    """widen(): with forms e^0.1 and e^-0.1 about a point of 1, s_form = 0.1 (their rms log
    deviation), and each side's log half-width becomes sqrt(h^2 + (1.6449 s)^2); with no
    alternatives the band is the parameters' own."""

    from ridsim_sym.bands import Z_5_95, coverage, widen
    row = {"point": 1.0, "median": 1.0, "p5": 0.8, "p95": 1.25, "failed": 0, "target": 0.7,
           "inside": False, "ranking": []}
    same = widen(row, {})
    assert (same["p5"], same["p95"]) == pytest.approx((0.8, 1.25), rel=1e-12)
    assert same["s_form"] == same["s_seed"] == 0.0 and same["inside"] is False
    wide = widen(row, {"form": [np.exp(0.1), np.exp(-0.1), None], "seed": [np.exp(0.2)]})
    assert wide["s_form"] == pytest.approx(0.1) and wide["s_seed"] == pytest.approx(0.2)
    s = np.hypot(0.1, 0.2)
    assert np.log(1 / wide["p5"]) == pytest.approx(np.hypot(np.log(1 / 0.8), Z_5_95 * s))
    assert np.log(wide["p95"]) == pytest.approx(np.hypot(np.log(1.25), Z_5_95 * s))
    assert wide["p5_parameters"] == 0.8 and wide["inside"] is True      # 0.7 now inside
    assert wide["half_width"] == pytest.approx((wide["p95"] - wide["p5"]) / 2)
    assert wide["forms"] == [pytest.approx(np.exp(0.1)), pytest.approx(np.exp(-0.1)), None]
    assert coverage([wide, same]) == {"rows_with_target": 2, "inside": 1, "fraction": 0.5,
                                      "nominal": 0.90, "mean_half_width": pytest.approx(
                                          (wide["half_width"] + same["half_width"]) / 2)}


def test_a_synthetic_courses_sample_has_a_parametric_name_of_the_same_profile():

    from ridsim_sym.components.terrain import RANDOM_COURSES, seeded_course_name
    for name in RANDOM_COURSES:
        for seed in (0, 4):
            a, b = course(name, seed), course(seeded_course_name(name, seed))
            assert np.array_equal(a.x, b.x) and np.array_equal(a.y, b.y)
    assert not np.array_equal(course("lete48", 1).y, course("lete48", 2).y)


def test_bands_with_model_forms_and_course_samples_on_a_small_vehicle(tmp_path):
    """The forms and the further course samples run as studies of their own (resumable), and
    their spread widens the parameters' band: never narrower, wider where they disagree."""
    path = tmp_path / "small.toml"
    path.write_text(SMALL.split("[[estimates]]")[0] + ESTIMATES)
    conditions = [{"vehicle": str(path), "course": "triangle-bump", "speed_kmh": 20.0,
                   "t_end": 2.0, "label": "bump", "targets": {"seat_peak_g": 1.0}},
                  {"vehicle": str(path), "course": "lete48", "speed_kmh": 20.0, "t_end": 4.0,
                   "label": "random"}]
    # a form the file does not have (the M113A1's III-midpoint) gives no draw and no run
    forms = (("I", "tread-band", None), ("I", "adaptive-spring", None),
             ("III-midpoint", None, None))
    report = run_bands(conditions, 16, 0, InProcess(), 1, tmp_path, model="I", forms=forms,
                       seeds=(1, 2))
    rows = {(r["condition"], r["metric"]): r for r in report["rows"]}
    for (label, _), r in rows.items():
        assert r["p5"] <= r["p5_parameters"] and r["p95"] >= r["p95_parameters"]
        assert len(r["forms"]) == 3 and r["forms"][2] is None and r["s_form"] > 0
        assert r["s_form"] == pytest.approx(np.sqrt(np.mean(np.log(
            np.array(r["forms"][:2]) / r["point"]) ** 2)))      # the rms over the forms that ran
        assert (r["s_seed"] > 0) == (label == "random")          # only the random course
    assert report["forms"] == ["MODEL I, tread-band wheels", "MODEL I, adaptive-spring wheels",
                               "MODEL III-midpoint"]
    assert not list(tmp_path.glob("forms_*III-midpoint*"))
    assert report["coverage"]["rows_with_target"] == 1
    again = run_bands(conditions, 16, 0, InProcess(stop_after=0), 1, tmp_path, model="I",
                      forms=forms, seeds=(1, 2))
    assert again["rows"] == report["rows"]                  # resumed: nothing ran again


def test_band_runs_of_other_samples_are_moved_aside_and_deleted_only_when_forced(tmp_path):
    """validate --bands --samples 9 after an 8-sample run deleted the 8-sample runs (10 min of
    work on the M113A1) with only a warning: they are moved aside now, --force deletes them."""
    from ridsim_sym.io.archive import read_study
    path = tmp_path / "small.toml"
    path.write_text(SMALL.split("[[estimates]]")[0] + ESTIMATES)
    conditions = [{"vehicle": str(path), "course": "triangle-bump", "speed_kmh": 20.0,
                   "t_end": 1.0, "label": "bump"}]
    run_bands(conditions, 8, 0, InProcess(), 1, tmp_path, model="I")
    run_bands(conditions, 9, 0, InProcess(), 1, tmp_path, model="I")
    aside = list(tmp_path.glob("bands_small.*.h5"))
    assert len(aside) == 1 and len(read_study(aside[0])["rows"]) == 9     # 8 samples + point
    assert len(read_study(tmp_path / "bands_small.h5")["rows"]) == 10
    run_bands(conditions, 8, 0, InProcess(), 1, tmp_path, model="I", other="delete")
    assert list(tmp_path.glob("bands_small.*.h5")) == aside               # none added


def test_a_limits_interval_holds_the_estimates_and_resumes_after_a_kill(tmp_path, capsys):
    """limits --bands on the two-axle example over the triangular bump: the search at the file's
    values, at every hypercube point; the interval holds the parameters' band; a job killed
    after three searches keeps them and runs only the rest."""
    from pathlib import Path

    from ridsim_sym.limit_bands import plan_searches, run_limit_band
    example = Path(__file__).resolve().parents[1] / "examples" / "two-axle.toml"
    path = tmp_path / "small.toml"
    path.write_text(example.read_text().split("[[estimates]]")[0] + ESTIMATES)
    options = {"bracket": (3.0, 60.0), "t_end": None, "stationary_s": None,
               "absorbed_power": "lee-pradko"}
    plan = plan_searches(str(path), "triangle-bump", "shock", 8, 0, options=options)
    assert len(plan["jobs"]) == 9 and not plan["forms"]       # MODEL I alone: no other form
    with pytest.raises(KeyboardInterrupt):
        run_limit_band(plan, tmp_path / "a.h5", InProcess(stop_after=3))
    band = run_limit_band(plan, tmp_path / "a.h5", InProcess())
    # the search at the file's values ran first (alone), then three of the others
    assert band["kept"] == 4 and band["ran"] == 5 and band["failed"] == 0
    assert band["samples_found"] == 9
    assert band["p5_kmh"] <= band["p5_parameters_kmh"] < band["p95_parameters_kmh"] <= \
        band["p95_kmh"]
    assert band["p5_parameters_kmh"] <= band["speed_kmh"] <= band["p95_parameters_kmh"]
    assert band["ranking"][0][0] == "RATES"              # the rates, not the 1 % pitch inertia
    # the command gives the same interval from the archive, running nothing again
    assert main(["limits", str(path), "--kind", "shock", "--course", "triangle-bump",
                 "--bracket", "3", "60", "--bands", "--samples", "8", "--workers", "1",
                 "--out", str(tmp_path / "a.h5"), "--json", "-q"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["ran"] == 0 and again["kept"] == 9
    assert (again["speed_kmh"], again["p5_kmh"], again["p95_kmh"]) == pytest.approx(
        (band["speed_kmh"], band["p5_kmh"], band["p95_kmh"]))


def test_a_frequency_table_is_banded_over_the_estimates_that_reach_its_model(tmp_path):
    """frequency_bands: the small vehicle's own secant frequencies as targets lie inside their
    bands; the spring rates' x0.5-2 moves the bounce frequency by about x0.7-1.4 (sqrt), so
    its band is wide; a layout no estimate reaches has the point as its band; every table
    validate bands is there, the fitted ones marked."""
    from ridsim_sym import pipeline
    from ridsim_sym.bands import frequency_bands
    from ridsim_sym.validate import frequencies, frequency_sets
    path = tmp_path / "small.toml"
    path.write_text(SMALL.split("[[estimates]]")[0] + ESTIMATES)
    own = frequencies(pipeline.prepare(str(path), "flat", model="I", compile_c=False))
    entry = {"table": "own", "vehicle": str(path), "model": "I", "targets": own[:2],
             "names": ["bounce", "pitch"]}
    rows = frequency_bands(entry, 16, 0)
    assert [r["inside"] for r in rows] == [True, True] and rows[0]["family"] == "own"
    assert 0.15 < rows[0]["half_width"] < 0.45 and rows[0]["ranking"][0][0] == "RATES"
    bare = tmp_path / "bare.toml"
    bare.write_text(SMALL)                             # its one estimate names no parameter
    flat = frequency_bands(dict(entry, vehicle=str(bare)), 16, 0)
    assert flat[0]["half_width"] == 0 and flat[0]["p5"] == flat[0]["p95"] == flat[0]["point"]
    tables = {}
    for e in frequency_sets():
        tables.setdefault(e["table"], []).append(e.get("calibrated", False))
    assert {t: len(v) for t, v in tables.items()} == {
        "Table 3.5": 4, "Table 5.3": 4, "Table 4.4": 5, "Table 4.9": 4, "Table 6.2": 1,
        "Table 6.4": 1}
    assert not any(tables["Table 4.4"] + tables["Table 4.9"]) and all(tables["Table 3.5"])


def test_a_search_without_a_limit_in_the_range_counts_at_its_end_and_the_interval_stops_there():
    """summarise_band censors: samples never limited below the top count at the top (not
    dropped, which would leave the interval of the few that crossed), and an interval that
    quadrature widening pushes past the range is clipped there and says so."""
    from ridsim_sym.bands import hypercube
    from ridsim_sym.limit_bands import summarise_band
    problem, unit = hypercube(["X"], 8, 0)
    jobs = [{"key": f"point-{k:03d}"} for k in range(9)] + [{"key": "form-II-file-file"}]
    speeds = [40.0, 30.0, 35.0, None, None, None, None, None, 45.0]
    rows = {f"point-{k:03d}": {"status": "ok", "speed_kmh": v, "runs": 1,
                               "bound_kmh": None if v is not None else 64.0}
            for k, v in enumerate(speeds)}
    rows["form-II-file-file"] = {"status": "ok", "speed_kmh": 20.0, "runs": 1}
    plan = {"vehicle": "v", "course": "c", "kind": "ride", "model": "III", "jobs": jobs,
            "unit": unit, "problem": problem, "forms": [("II", None, None)],
            "estimates": [{"name": "X"}], "range_kmh": (3.0, 64.0)}
    band = summarise_band(plan, rows, 0, 0.0)
    assert band["speed_kmh"] == 40.0 and band["samples_found"] == 4
    assert band["p95_kmh"] == 64.0 and band["p95_at_range_end"]       # half never limited
    assert band["median_kmh"] == 64.0 and not band["p5_at_range_end"]
    assert 3.0 < band["p5_kmh"] < 30.0                              # MODEL II's 20 widens it
