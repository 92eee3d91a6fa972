"""Prediction bands over the estimates (ridsim_sym/bands.py, `validate --bands`): the ranges'
checks, the bundled files' ranges naming real parameters, and the machinery on a small
vehicle: a Latin hypercube through the sweep engine, the band around the point prediction,
the influence ranking, resuming."""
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
    ('parameters = "I_h"\nrange = [1.2, 2.0]\nrange_reason = "x"', "0 < low < 1 < high"),
    ('parameters = "I_h"\nrange = [0.5]\nrange_reason = "x"', "0 < low < 1 < high"),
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
