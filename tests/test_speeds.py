"""Limiting speeds by bracketed search: the answer lies where the metric crosses its limit."""
import numpy as np
import pytest

from ridsim_sym.speeds import SHOCK_LIMIT_G, limiting_speed, limiting_speeds, scan_speeds
from test_vehicle_files import SMALL


def test_shock_limiting_speed_of_a_small_vehicle_over_the_triangular_bump(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    found = limiting_speed(str(path), "triangle-bump", "shock", bracket=(5.0, 150.0),
                           tol_kmh=0.5)
    assert found.speed_kmh is not None, found.note
    speeds, peaks = np.array(found.curve).T
    below, above = peaks < SHOCK_LIMIT_G, peaks > SHOCK_LIMIT_G
    # the answer separates the evaluated speeds that stay below 2.5 g from those above it
    assert speeds[below].max() < speeds[above].min() + 1e-9
    assert speeds[below].max() - 0.5 <= found.speed_kmh <= speeds[above].min() + 0.5
    nearest = int(np.argmin(np.abs(speeds - found.speed_kmh)))
    assert peaks[nearest] == pytest.approx(SHOCK_LIMIT_G, rel=0.15)


def test_limits_cli_draws_the_sweep_and_keeps_the_curve(tmp_path, capsys):
    import json

    from ridsim_sym.cli import main
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    figure = tmp_path / "sweep.png"
    assert main(["limits", str(path), "--course", "triangle-bump", "--bracket", "5", "10",
                 "--out", str(tmp_path / "a.h5"), "--plot", str(figure), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["figure"] == str(figure) and figure.stat().st_size > 10_000
    assert [row["speed_kmh"] for row in report["curve"]] == scan_speeds(5.0, 10.0)


def test_a_limit_not_reached_in_the_bracket_says_so(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    found = limiting_speed(str(path), "triangle-bump", "shock", bracket=(5.0, 10.0))
    assert found.speed_kmh is None and "stays below 2.5" in found.note
    assert [v for v, _ in found.curve] == scan_speeds(5.0, 10.0)
    assert scan_speeds(5.0, 10.0) == pytest.approx([5.0, 50 ** 0.5, 10.0])


EXAMPLES = __import__("pathlib").Path(__file__).resolve().parents[1] / "examples"


def test_each_speed_of_a_search_is_the_run_simulate_makes_at_that_speed():
    """limiting_speed evaluates every speed from the set-up a fresh `simulate` starts from
    (pipeline.equilibrium writes what it finds into the case's parameters)."""
    from ridsim_sym import pipeline
    vehicle = str(EXAMPLES / "two-axle.toml")
    found = limiting_speed(vehicle, "triangle-bump", "shock", bracket=(8.0, 30.0),
                           t_end=2.0, tol_kmh=2.0)
    assert len(found.curve) >= 3
    for speed, value in found.curve:
        case = pipeline.prepare(vehicle, "triangle-bump", speed_kmh=speed)
        assert pipeline.run(case, 2.0)[3]["seat_peak_g"] == pytest.approx(value, rel=1e-9)


@pytest.mark.parametrize("course, bracket", [("belgian-pave", (30.0, 60.0)),
                                             ("lete48", (8.0, 30.0))])
def test_ride_limits_of_the_two_axle_example_on_the_random_courses(course, bracket):
    """The issue's failure: `limits examples/two-axle.toml --kind ride --course belgian-pave`
    stopped with an IDAS restart error where `simulate` succeeded. Every evaluated speed now
    completes, and the answer (or its absence) is consistent with the curve."""
    found = limiting_speed(str(EXAMPLES / "two-axle.toml"), course, "ride", bracket=bracket,
                           tol_kmh=2.0)
    speeds, powers = np.array(found.curve).T
    assert np.all(np.isfinite(powers)) and np.all(powers > 0)
    if found.speed_kmh is None:
        assert ("exceeds" in found.note) == (powers[0] > 6.0)
    else:
        assert speeds[powers < 6.0].max() - 2.0 <= found.speed_kmh <= speeds[powers > 6.0].min() + 2.0


@pytest.mark.parametrize("course", ["belgian-pave", "lete48"])
def test_ride_limit_search_runs_on_the_tracked_example(course, monkeypatch):
    """examples/tracked-6.toml (six stations, track 2, suspended seat) on CasADi's VM, over 4.5 s
    runs on each random course (the stationary part after the rear is on and settled): every speed of the search completes with a positive
    absorbed power, and the answer is consistent with the curve."""
    monkeypatch.setenv("RIDSIM_COMPILE", "0")
    found = limiting_speed(str(EXAMPLES / "tracked-6.toml"), course, "ride", bracket=(20.0, 40.0),
                           t_end=4.5, tol_kmh=5.0)
    speeds, powers = np.array(found.curve).T
    assert np.all(np.isfinite(powers)) and np.all(powers > 0)
    assert (found.speed_kmh is None) == (np.all(powers < 6.0) or np.all(powers > 6.0))


def test_ride_limits_over_seeds_give_the_mean_and_spread_of_the_samples(monkeypatch):
    """On a synthetic random course the limit is searched on each sample (seed); the report
    is their mean and range, and the samples are different courses."""
    monkeypatch.setenv("RIDSIM_COMPILE", "0")
    found = limiting_speeds(str(EXAMPLES / "two-axle.toml"), "lete48", [0, 1], kind="ride",
                            bracket=(8.0, 30.0), t_end=4.5, tol_kmh=2.0)
    report = found.as_dict()
    assert report["seeds"] == [0, 1] and set(report["by_seed"]) == {"0", "1"}
    assert found.by_seed[0].curve[0][1] != found.by_seed[1].curve[0][1]
    speeds = found.found
    if speeds:
        assert report["speed_kmh"] == pytest.approx(np.mean(speeds))
        assert report["min_kmh"] <= report["speed_kmh"] <= report["max_kmh"]
    else:
        assert report["speed_kmh"] is None


def test_the_bracket_stays_in_the_vehicles_speed_range_and_short_runs_are_named(tmp_path):
    """Before, a bracket up to 500 km/h ran at 500 km/h, and a short t_end reported the speed at
    which the wheels merely reached the obstacle, silently."""
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    found = limiting_speed(str(path), "triangle-bump", "shock", bracket=(5.0, 500.0),
                           t_end=0.5, tol_kmh=5.0)
    assert max(v for v, _ in found.curve) <= 180.0                     # V <= 50 m/s
    assert "clipped to the vehicle's speed range, 180 km/h" in found.note
    assert "covers 0.7 m of the" in found.note and "crossing" in found.note


def test_a_vehicle_without_a_seat_is_judged_at_the_hull(tmp_path):
    path = tmp_path / "seatless.toml"
    path.write_text(f'extends = "{EXAMPLES / "two-axle.toml"}"\n[seat]\ntype = "none"\n')
    found = limiting_speed(str(path), "triangle-bump", "shock", bracket=(5.0, 10.0))
    assert found.metric == "hull_peak_g" and "no seat: hull_peak_g at the hull c.g." in found.note
    assert all(np.isfinite(value) and value > 0 for _, value in found.curve)


@pytest.mark.parametrize("start", [14.0, 20.0, 27.0, None])
def test_a_search_started_at_a_hint_finds_the_same_crossing_in_fewer_runs(start):
    """speed_search on metric = (v / 20)^2, limit 1 (crossing at 20 km/h) in 3-64 km/h: from
    any hint it ends within the tolerance of 20 km/h, and from a hint near it in fewer runs
    than the scan from 3 km/h; a metric below the limit everywhere, hinted at the top, is told
    in one run; one above it everywhere, hinted at the bottom, too."""
    from ridsim_sym.speeds import drive, speed_search
    calls = []

    def metric(v):
        calls.append(v)
        return (v / 20.0) ** 2

    speed, note = drive(speed_search(3.0, 64.0, 1.0, 0.2, start), metric)
    assert note == "found" and speed == pytest.approx(20.0, abs=0.2)
    hinted = len(calls)
    calls.clear()
    drive(speed_search(3.0, 64.0, 1.0, 0.2), metric)
    if start is None:
        assert hinted == len(calls) >= 6                     # the scan from 3 km/h
    else:
        assert hinted < len(calls)
    for limit, hint, told in ((100.0, 64.0, "stays below 100 up to 64 km/h"),
                              (0.1, 3.0, "exceeds 0.1 already at 3 km/h")):
        calls.clear()
        assert drive(speed_search(3.0, 64.0, limit, 0.2, hint),
                     lambda v: calls.append(v) or 0.5) == (None, told) and len(calls) == 1


@pytest.mark.parametrize("start, slope", [(14.0, 2.0), (27.0, 2.0), (20.5, 2.0), (14.0, 4.0),
                                          (35.0, 0.8)])
def test_a_search_guided_by_the_slope_brackets_in_a_step_and_ends_within_the_tolerance(start,
                                                                                     slope):
    """speed_search with the spectral estimate's slope on metric = (v / 20)^2 (limit 1, the
    crossing at 20 km/h): with the right slope one Newton step aimed past the limit brackets
    the crossing, and the search ends within the tolerance in at most 4 runs, fewer than the
    hinted search's HINT_RATIO steps from a start far off, never more; with a wrong slope (4, 0.8) the secant takes over and it
    still ends there; from a start within LOG_TOL above the limit it ends at once, and a metric
    that levels off just under the limit is not taken for a crossing."""
    from ridsim_sym.speeds import LOG_TOL, drive, speed_search
    calls = []

    def metric(v):
        calls.append(v)
        return (v / 20.0) ** 2

    # a metric that levels off just under the limit (0.2 % below) is never "found"
    plateau = lambda v: min((v / 20.0) ** 2, 0.998)
    assert drive(speed_search(3.0, 64.0, 1.0, 0.2, start, slope), plateau) == (
        None, "stays below 1 up to 64 km/h")

    speed, note = drive(speed_search(3.0, 64.0, 1.0, 0.2, start, slope), metric)
    assert note == "found" and speed == pytest.approx(20.0, abs=0.2)
    guided = len(calls)
    if 0 <= 2 * np.log(start / 20.0) <= LOG_TOL:
        assert guided == 1
        return
    below, above = [v < 20.0 for v in calls[:2]]
    if slope == 2.0:
        assert below != above and guided <= 4       # the first step brackets the crossing
    calls.clear()
    drive(speed_search(3.0, 64.0, 1.0, 0.2, start), metric)
    assert guided <= len(calls)
    if slope == 2.0 and abs(np.log(start / 20.0)) > 0.2:       # far: fewer runs
        assert guided < len(calls)
    for limit, hint, told in ((100.0, 64.0, "stays below 100 up to 64 km/h"),
                              (0.1, 3.0, "exceeds 0.1 already at 3 km/h")):
        calls.clear()
        assert drive(speed_search(3.0, 64.0, limit, 0.2, hint, slope),
                     lambda v: calls.append(v) or 0.5) == (None, told) and len(calls) == 1


def test_a_ride_search_begins_at_the_spectral_estimate_and_ends_where_the_scan_does():
    """limiting_speed's ride search starts at speeds.spectral_start (the linearised model's
    absorbed power over the course's PSD reaching 6 W): the two-axle example over LETE48 gets
    the scan's limit within the tolerance. Its estimate is 50 % high there (12.6 km/h against
    8.4: stops and lift-off make the runs rougher than the linear model,
    docs/spectral_vs_time.md), so it saves no run here; nearer, it does (the nrmm test)."""
    from ridsim_sym import pipeline
    from ridsim_sym.components import course
    from ridsim_sym.speeds import limiting_speed, spectral_start
    vehicle = str(EXAMPLES / "two-axle.toml")
    hinted = limiting_speed(vehicle, "lete48", "ride", bracket=(3.0, 60.0))
    scanned = limiting_speed(vehicle, "lete48", "ride", bracket=(3.0, 60.0), start_kmh=None)
    assert hinted.speed_kmh == pytest.approx(scanned.speed_kmh, abs=0.3, rel=0.01)
    assert len(hinted.curve) <= len(scanned.curve) and scanned.curve[0][0] == 3.0
    linear = pipeline.linearize(pipeline.prepare(vehicle, "lete48", compile_c=False))
    start, slope = spectral_start(linear, course("lete48"), (3.0, 60.0))
    assert hinted.curve[0][0] == pytest.approx(start, rel=1e-6) and 1.0 < slope < 5.0
    assert 1.2 < hinted.curve[0][0] / hinted.speed_kmh < 1.8


@pytest.mark.parametrize("vehicle", ["two-axle.toml", "two-axle-semiactive.toml"])
def test_a_metrics_only_run_gives_the_full_runs_metrics_from_its_traces_alone(vehicle):
    """A limit search's runs evaluate only the outputs the metrics read (ride.metric_outputs:
    the seat's, the hull's and pitch accelerations, an actuator's force, power and command) and
    the contact patches (pipeline.PATCH_LIMIT_DEG's check): every metric is the full run's to
    the bit, and nothing else is kept. With a C compiler the set is compiled with the model
    (solvers.compiled.build's subsets), not formed on the VM per run."""
    from ridsim_sym import pipeline
    from ridsim_sym.ride.metrics import metric_outputs
    from dataclasses import replace
    case = pipeline.prepare(str(EXAMPLES / vehicle), "lete48", speed_kmh=15.0)
    # each from the parameters prepare gave (a run's set-up writes its own into case.p)
    full = pipeline.run(replace(case, p=case.p.copy()), 3.0)
    alone = pipeline.run(replace(case, p=case.p.copy()), 3.0, metrics_only=True)
    assert alone[3] == full[3]
    kept = set(alone[0].outputs)
    patches = {name for name in full[0].outputs if name.endswith("_patch_deg")}
    assert patches and kept == set(metric_outputs(full[0].outputs)) | patches
    assert "seat_acc_y" in kept
    assert ("semiactive" in vehicle) == any("_actuator_" in name for name in kept)
    assert len(kept) < len(full[0].outputs)
    from ridsim_sym.core.compile import compiler
    if compiler() is not None:
        names = tuple(pipeline.metrics_only_outputs(case.model.output_names))
        assert set(names) == kept
        assert case.model.outputs_subset(names).name() == "outputs_subset_0"


def test_a_spine_limit_is_where_iso2631_5s_risk_factor_reaches_its_limit():
    """`limits --kind spine`: the first speed at which R of the crossing (ISO 2631-5:2018, the
    default exposure) reaches SPINE_LIMIT_R; below it R is under the limit at the speeds the
    search ran, at it within the search's tolerance; a vehicle without a seat is refused."""
    from ridsim_sym.errors import InputError
    from ridsim_sym.speeds import LOG_TOL, SPINE_LIMIT_R, limiting_speed
    found = limiting_speed("m113a1-B", "half-round-6in", kind="spine", bracket=(5.0, 30.0))
    assert found.metric == "seat_r_factor" and found.limit == SPINE_LIMIT_R
    assert found.speed_kmh is not None and 5.0 < found.speed_kmh < 30.0
    at = dict(found.curve)
    assert abs(np.log(at[found.speed_kmh] / SPINE_LIMIT_R)) <= LOG_TOL
    assert all(r < SPINE_LIMIT_R for v, r in found.curve if v < found.speed_kmh - 0.2)
    higher = limiting_speed("m113a1-B", "half-round-6in", kind="spine", bracket=(5.0, 45.0),
                            limit=1.42)                      # --r-limit: Table C.2's 50 %
    assert higher.limit == 1.42 and higher.speed_kmh > found.speed_kmh
    with pytest.raises(InputError, match="r-limit"):
        limiting_speed("m113a1-B", "half-round-6in", kind="shock", limit=1.42)
    with pytest.raises(InputError, match="seat"):
        limiting_speed("m923", "half-round-6in", kind="spine", bracket=(5.0, 30.0))
