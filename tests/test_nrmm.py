"""NRMM ride and shock curves: the parametric courses, the search against a brute-force scan,
the stationary window, resuming a killed job, and the limits outside the speed range."""
import csv
import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from ridsim_sym import pipeline
from ridsim_sym.components.terrain import (CORNER_WAVELENGTH, course, nrmm_roughness,
                                           random_profile, rms_roughness, sine)
from ridsim_sym.errors import InputError, SolveError
from ridsim_sym.io.archive import read_study
from ridsim_sym.solvers.executors import WorkerDied
from ridsim_sym.nrmm import plan_nrmm, run_nrmm
from ridsim_sym.speeds import (RIDE_LIMIT_W, SETTLE_S, SHOCK_LIMIT_G, RunPlan, drive, run_at,
                               limiting_speed, scan_speeds, speed_search)
from test_vehicle_files import SMALL

INCH = 0.0254


class InProcess:
    """An executor running the jobs here, one after another; `stop_after` jobs it raises, as a
    killed job would stop."""
    name = "in process"

    def __init__(self, stop_after=None):
        self.stop_after = stop_after

    def map_unordered(self, function, jobs):
        for index, job in enumerate(jobs):
            if index == self.stop_after:
                raise KeyboardInterrupt
            yield index, function(job)


class Dying(InProcess):
    """An executor whose every job's worker dies."""

    def map_unordered(self, function, jobs):
        for index, _ in enumerate(jobs):
            yield index, WorkerDied("killed")


@pytest.fixture()
def small(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(SMALL.replace('default_model = "I"', 'default_model = "I"\n'
                                                         'max_speed_kmh = 120.0'))
    return str(path)


@pytest.mark.parametrize("name, height", [("half-round:12in", 0.3048), ("half-round:12", 0.3048),
                                          ("half-round:0.3m", 0.3), ("half-round:25cm", 0.25)])
def test_a_half_round_has_the_height_asked(name, height):
    profile = course(name)
    assert profile.y.max() == pytest.approx(height, rel=1e-12)
    assert profile.x[np.argmax(profile.y)] == pytest.approx(height)        # a half circle


def test_a_random_course_has_the_rms_asked_and_its_seed_is_its_own():
    profile = course("random:1.5in:2")
    assert rms_roughness(profile.y) == pytest.approx(1.5 * INCH, rel=1e-12)
    again, other = course("random:1.5in", seed=2), course("random:1.5in:3")
    assert np.array_equal(profile.y, again.y) and not np.allclose(profile.y, other.y)
    assert profile.synthetic and profile.seed == 2 and profile.length == pytest.approx(500, abs=1)
    short = course("random:0.04m:0:length=120m:waviness=2.5")
    assert short.length == pytest.approx(120, abs=0.31)
    assert rms_roughness(short.y) == pytest.approx(0.04, rel=1e-12)


def test_a_random_course_keeps_its_spectral_slope():
    """n^-w: the displacement PSD of a long course falls by 10^-w over a decade of n."""
    import scipy.signal
    profile = course("random:2in:0:length=990m:waviness=2.5:corner=100m")
    n, gd = scipy.signal.welch(profile.y, fs=1 / 0.3048, nperseg=1024)
    band = (n > 0.1) & (n < 1.0)
    slope = np.polyfit(np.log10(n[band]), np.log10(gd[band]), 1)[0]
    assert slope == pytest.approx(-2.5, abs=0.2)


def test_nrmm_roughness_removes_the_long_waves_only():
    """A 0.76 m sine passes the 3 m detrend untouched (so Table 3.1's sine row cannot tell the
    two definitions apart); a 30 m one is removed."""
    short = sine(wavelength=0.76, length=121.6)
    assert nrmm_roughness(short) == pytest.approx(rms_roughness(short.y), rel=0.02)
    long = sine(wavelength=30.0, peak_to_peak=0.2, length=300.0, spacing=0.3)
    assert nrmm_roughness(long) < 0.02 * rms_roughness(long.y)
    mixed = random_profile("m", 500, 0.3048, rms=0.05, corner_wavelength=CORNER_WAVELENGTH)
    assert 0.3 < nrmm_roughness(mixed) / 0.05 < 0.6


@pytest.mark.parametrize("name, message", [
    ("half-round:x", "is not a length"), ("half-round:60in", "must lie in"),
    ("random:2in:1:2", "neither the seed"), ("random:2in:colour=red", "neither the seed"),
    ("random:2in:length=5000m", "length must lie in"), ("random:-1in", "is not a length")])
def test_bad_parametric_courses_are_refused(name, message):
    with pytest.raises(InputError, match=message):
        course(name)


def test_a_seed_in_the_name_and_another_given_is_refused():
    with pytest.raises(InputError, match="names seed 1, and --seed 2"):
        course("random:1in:1", seed=2)
    with pytest.raises(InputError, match="only the synthetic random courses"):
        course("half-round:6in", seed=1)


def test_the_search_takes_the_first_crossing():
    """speed_search on a metric known in closed form, with a second crossing beyond a dip."""
    metric = lambda v: 3.0 * np.exp(-((v - 20) / 6) ** 2) + (v / 40) ** 4 * 3
    speed, note = drive(speed_search(5.0, 60.0, SHOCK_LIMIT_G, tol_kmh=0.05), metric)
    from scipy.optimize import brentq
    first = brentq(lambda v: metric(v) - SHOCK_LIMIT_G, 5.0, 20.0)   # the bump's rising side
    assert metric(45.0) > SHOCK_LIMIT_G > metric(30.0)                # and a later crossing
    assert note == "found" and speed == pytest.approx(first, abs=0.05)


def test_the_shock_search_agrees_with_a_brute_force_scan(small):
    """Over the triangular bump the small vehicle's peak rises, dips and rises again (a
    resonance near 18 km/h) before it reaches 2.5 g: the search finds the crossing a 3 km/h
    scan brackets."""
    found = limiting_speed(small, "triangle-bump", "shock", bracket=(3.0, 120.0), tol_kmh=0.1)
    prepared = pipeline.prepare(small, "triangle-bump")
    plan = RunPlan.make(prepared.vehicle.spec, prepared.course, "shock", (3.0, 120.0))
    speeds = np.arange(3.0, 120.01, 3.0)
    peaks = []
    for v in speeds:
        case = pipeline.prepare(small, "triangle-bump", speed_kmh=v)
        peaks.append(pipeline.run(case, plan.window(v)[0])[3]["seat_peak_g"])
    peaks = np.array(peaks)
    first = int(np.argmax(peaks >= SHOCK_LIMIT_G))
    assert 0 < first and peaks[first] >= SHOCK_LIMIT_G, peaks
    assert np.any(np.diff(peaks[:first]) < 0)                 # not monotonic before it
    low, high = speeds[first - 1], speeds[first]
    assert found.speed_kmh is not None and low - 0.1 <= found.speed_kmh <= high + 0.1


def test_the_ride_search_agrees_with_a_brute_force_scan_over_the_stationary_window(small):
    found = limiting_speed(small, "random:1.5in:0:length=300m", "ride", bracket=(3.0, 60.0),
                           tol_kmh=0.1, stationary_s=10.0)
    prepared = pipeline.prepare(small, "random:1.5in:0:length=300m")
    plan = RunPlan.make(prepared.vehicle.spec, prepared.course, "ride", (3.0, 60.0),
                        stationary_s=10.0)
    speeds = np.arange(3.0, 60.01, 4.0)
    powers = []
    for v in speeds:
        t_end, window = plan.window(v)
        assert window == pytest.approx((3.6 / (v / 3.6) + SETTLE_S, 3.6 / (v / 3.6) + SETTLE_S
                                        + 10.0))
        case = pipeline.prepare(small, "random:1.5in:0:length=300m", speed_kmh=v)
        powers.append(pipeline.run(case, t_end, window=window)[3]["absorbed_power_w"])
    powers = np.array(powers)
    first = int(np.argmax(powers >= RIDE_LIMIT_W))
    assert 0 < first, powers
    assert speeds[first - 1] - 0.1 <= found.speed_kmh <= speeds[first] + 0.1
    # the window drops the entry: the whole run's power differs from the stationary part's
    case = pipeline.prepare(small, "random:1.5in:0:length=300m", speed_kmh=20.0)
    t_end, window = plan.window(20.0)
    whole = pipeline.run(case, t_end)[3]["absorbed_power_w"]
    assert whole != pytest.approx(pipeline.run(case, t_end, window=window)[3]
                                  ["absorbed_power_w"], rel=0.02)


def test_a_ride_run_needs_a_stationary_part(small):
    prepared = pipeline.prepare(small, "lete48")
    with pytest.raises(InputError, match="has no stationary part"):
        RunPlan.make(prepared.vehicle.spec, prepared.course, "ride", (3.0, 60.0), t_end=3.0)
    with pytest.raises(InputError, match="shorter than a stationary run"):
        RunPlan.make(prepared.vehicle.spec, prepared.course, "ride", (3.0, 60.0),
                     stationary_s=25.0)


def test_nrmm_resumes_a_killed_job_and_says_where_limits_leave_the_range(small, tmp_path):
    """Killed after its first search, `nrmm` keeps what it recorded; run again it replays that
    search from the archive and runs only the others, to the same answers as a run that was
    never stopped. A roughness too small to limit the vehicle says so."""
    slower = small.replace(".toml", "-60.toml")                  # fewer runs per search
    Path(slower).write_text(Path(small).read_text().replace("max_speed_kmh = 120.0",
                                                            "max_speed_kmh = 60.0"))
    plan = lambda: plan_nrmm(slower, rms_in=(0.05, 1.5), heights_in=(4.0,), seeds=1)
    out = tmp_path / "killed.h5"
    with pytest.raises(KeyboardInterrupt):
        run_nrmm(plan(), out, InProcess(stop_after=1))
    resumed = run_nrmm(plan(), out, InProcess())
    assert resumed["kept"] == 1 and resumed["ran"] == 2
    straight = run_nrmm(plan(), tmp_path / "straight.h5", InProcess())
    assert straight["kept"] == 0
    for curve in ("ride", "shock"):
        assert json.dumps(resumed[curve]) == json.dumps(straight[curve])
    smooth, rough = resumed["ride"]
    assert smooth["speed_kmh"] is None and smooth["note"] == "not ride-limited below 60 km/h"
    assert rough["speed_kmh"] is not None and rough["measured_at"] == "driver's seat"
    assert 0.3 < rough["rms_nrmm_in"] / rough["rms_in"] < 0.6
    rows = list(csv.DictReader(open(resumed["csv"])))
    assert rows[0]["speed_kmh"] == "km/h" and [r["curve"] for r in rows[1:]] == \
        ["ride", "ride", "shock"]
    with h5py.File(out) as archive:
        assert archive["nrmm/ride/speed_kmh"].attrs["units"] == "km/h"
        assert archive["nrmm/shock/height_in"][()].tolist() == [4.0]
        assert archive["study"].attrs["cases_total"] == resumed["runs"]
    with pytest.raises(InputError, match="holds another job"):
        run_nrmm(plan_nrmm(slower, rms_in=(1.0,), heights_in=(), seeds=1), out, InProcess())
    # the same plan, its vehicle file edited since: its recorded runs are of another vehicle
    Path(slower).write_text(Path(slower).read_text().replace("mass = 1000.0", "mass = 1100.0"))
    with pytest.raises(InputError, match="its vehicle file or a course changed since"):
        run_nrmm(plan(), out, InProcess())


def test_a_failed_search_is_replayed_unless_retried(small, tmp_path, monkeypatch):
    """A run that failed (here: made to fail) is recorded and ends its search; a resume replays
    that answer as it was, `retry_failed` searches again from the start, replaces the old runs
    (none left over in the case table) and answers as a run that never failed. A retry whose
    worker dies leaves nothing of the search recorded, so the next resume searches it again."""
    import ridsim_sym.nrmm as nrmm
    slower = small.replace(".toml", "-60.toml")                  # fewer runs per search
    Path(slower).write_text(Path(small).read_text().replace("max_speed_kmh = 120.0",
                                                            "max_speed_kmh = 60.0"))
    plan = lambda: plan_nrmm(slower, rms_in=(1.5,), heights_in=(), seeds=1)
    real, calls = nrmm.run_at, []

    def second_run_fails(prepared, run_plan, v_kmh):
        calls.append(v_kmh)
        if len(calls) == 2:
            raise SolveError("made to fail")
        return real(prepared, run_plan, v_kmh)

    monkeypatch.setattr(nrmm, "run_at", second_run_fails)
    out = tmp_path / "failed.h5"
    first = run_nrmm(plan(), out, InProcess())
    assert first["ride"][0]["speed_kmh"] is None and len(calls) == 2
    monkeypatch.setattr(nrmm, "run_at", real)
    replayed = run_nrmm(plan(), out, InProcess())
    assert replayed["kept"] == 1 and replayed["ran"] == 0 and replayed["retried"] == 0
    assert json.dumps(replayed["ride"]) == json.dumps(first["ride"])
    dying = tmp_path / "dying.h5"                       # the same, its retry's worker killed
    Path(dying).write_bytes(out.read_bytes())
    died = run_nrmm(plan(), dying, Dying(), retry_failed=True)
    assert died["ride"][0]["speed_kmh"] is None and read_study(dying)["rows"] == []
    assert run_nrmm(plan(), dying, InProcess())["ran"] == 1  # nothing recorded: searched again
    retried = run_nrmm(plan(), out, InProcess(), retry_failed=True)
    assert retried["kept"] == 0 and retried["ran"] == 1 and retried["retried"] == 1
    straight = run_nrmm(plan(), tmp_path / "straight.h5", InProcess())
    assert straight["ride"][0]["speed_kmh"] is not None
    assert json.dumps(retried["ride"]) == json.dumps(straight["ride"])
    table = read_study(out)
    assert [row["status"] for row in table["rows"]] == ["ok"] * straight["runs"]
    assert table["cases_total"] == straight["runs"]


def test_the_nrmm_command_line(small, tmp_path, capsys):
    from ridsim_sym.cli import main
    out = tmp_path / "n.h5"
    assert main(["nrmm", small, "--rms", "none", "--heights", "4", "--workers", "1",
                 "--out", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["ride"] == [] and len(report["shock"]) == 1
    assert (tmp_path / "n.png").stat().st_size > 10_000 and (tmp_path / "n.csv").exists()
    # the job's wall holds its planning, its searches and its figure; the searches' their own
    assert report["wall_s"] > report["searches_wall_s"] > 0
    for argv, message in ((["--rms", "a,b"], "not a list of inches"),
                          (["--seeds", "0"], "--seeds must be a count"),
                          (["--rms", "-1"], "positive inches"),
                          (["--bands", "--samples", "3"], "--samples must lie in 8")):
        assert main(["nrmm", small, *argv, "--out", str(tmp_path / "x.h5")]) == 2
        assert message in capsys.readouterr().err


def test_the_nrmm_command_line_with_intervals(tmp_path, capsys):
    from ridsim_sym.cli import main
    from test_bands import ESTIMATES
    path = tmp_path / "banded.toml"
    # the tread band, not SMALL's point contact: a point follower meets a half-round's vertical
    # foot as a step, and its peaks there (up to 200 g once the steps resolve it) are no limit
    path.write_text(SMALL.split("[[estimates]]")[0].replace(
        'default_model = "I"', 'default_model = "I"\nmax_speed_kmh = 60.0').replace(
        'model = "point"', 'model = "tread-band"') + ESTIMATES)
    out = tmp_path / "b.h5"
    assert main(["nrmm", str(path), "--rms", "none", "--heights", "8", "--workers", "1",
                 "--bands", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "5-95 %" in text and "9 searches (0 from the archive, 9 now, 0 failed)" in text
    assert main(["nrmm", str(path), "--rms", "none", "--heights", "8", "--workers", "1",
                 "--bands", "--out", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    shock = report["shock"][0]
    assert report["bands"]["kept"] == 9
    assert 0 < shock["p5_kmh"] < shock["speed_kmh"] < shock["p95_kmh"]
    assert (tmp_path / "b.png").stat().st_size > 10_000


def test_a_vehicle_too_fast_for_the_longest_course_is_told_what_to_set(tmp_path):
    path = tmp_path / "fast.toml"
    path.write_text(SMALL)                                 # no max_speed_kmh: 180 km/h
    with pytest.raises(InputError, match="give the vehicle file max_speed_kmh"):
        plan_nrmm(str(path))


def test_scan_speeds_are_geometric_and_close_enough():
    speeds = scan_speeds(3.0, 64.0)
    assert speeds[0] == 3.0 and speeds[-1] == pytest.approx(64.0)
    assert max(b / a for a, b in zip(speeds, speeds[1:])) <= 1.5


def test_the_ride_limit_takes_the_absorbed_power_form_asked_for(small):
    """--absorbed-power: the filter form's limit is searched on absorbed_power_filter_w (eq 1.7
    on absorbed_power_w), an nrmm job of the other form is another job (digest), an unknown
    form is one line."""
    prepared = pipeline.prepare(small, "random:1.5in:0:length=300m")
    make = lambda **form: RunPlan.make(prepared.vehicle.spec, prepared.course, "ride",
                                       (3.0, 60.0), stationary_s=10.0, **form)
    assert make().metric == "absorbed_power_w"
    assert make(absorbed_power="filter").metric == "absorbed_power_filter_w"
    with pytest.raises(InputError, match="lee-pradko"):
        make(absorbed_power="pradko")
    from ridsim_sym.nrmm import plan_nrmm
    plans = [plan_nrmm(small, rms_in=(1.0,), heights_in=(), seeds=1, absorbed_power=form)
             for form in ("lee-pradko", "filter")]
    assert plans[0].digest() != plans[1].digest()
    assert plans[1].searches[0].as_job(plans[1])["absorbed_power"] == "filter"


@pytest.mark.parametrize("options, fragment", [
    ({"seeds": 100_000}, "over the job budget"),
    ({"rms_in": (1.0, 1.0)}, "lists a value twice"),
    ({"heights_in": (6.0, 6.0)}, "lists a value twice"),
])
def test_an_nrmm_job_is_checked_before_any_course_is_built(small, options, fragment):
    """--seeds 100000 built 700 000 courses before any check and showed nothing for minutes;
    --rms 1,1 counted as two levels, --heights 6,6 failed after every search had run."""
    from ridsim_sym.nrmm import plan_nrmm
    with pytest.raises(InputError, match=fragment):
        plan_nrmm(small, **{"rms_in": (1.0,), "heights_in": (6.0,), "seeds": 1, **options})


def test_nrmm_bands_give_each_limit_its_interval_and_resume_after_a_kill(tmp_path):
    """`nrmm --bands` on the two-axle test vehicle with a sampled spring rate: each curve point
    gets the interval of its searches over the hypercube (the search at the file's values
    agrees with the curve's own first-sample search), the ride points widened by the job's
    own course samples; the CSV and the archive's tables carry it; a job killed during the
    band searches keeps the finished ones."""
    from ridsim_sym.limit_bands import run_curve_bands
    from ridsim_sym.nrmm import write_curves
    from test_bands import ESTIMATES
    path = tmp_path / "banded.toml"
    path.write_text(SMALL.split("[[estimates]]")[0].replace(
        'default_model = "I"', 'default_model = "I"\nmax_speed_kmh = 60.0') + ESTIMATES)
    plan = lambda: plan_nrmm(str(path), rms_in=(1.5,), heights_in=(4.0,), seeds=2)
    out = tmp_path / "bands.h5"
    report = run_nrmm(plan(), out, InProcess())
    with pytest.raises(KeyboardInterrupt):
        run_curve_bands(plan(), report, out, InProcess(stop_after=4), 8, 0)
    report = run_nrmm(plan(), out, InProcess())
    run_curve_bands(plan(), report, out, InProcess(), 8, 0)
    assert report["bands"]["kept"] == 4 and report["bands"]["searches"] == 18
    write_curves(out, plan(), report)
    ride, shock = report["ride"][0], report["shock"][0]
    # the band's search at the file's values starts where the curve's ended, and ends within
    # the search's tolerance of it
    assert ride["band_point_kmh"] == pytest.approx(ride["by_seed"][0], abs=0.3, rel=0.01)
    assert ride["p5_kmh"] <= ride["p5_parameters_kmh"] < ride["p95_parameters_kmh"] \
        <= ride["p95_kmh"]
    # the 4 in half-round limits the file's vehicle below 3 km/h (its point contact wheels),
    # and so does the band's search at its values; softer samples are limited above it: the
    # interval starts at the range's bottom, and says so
    assert shock["outcome"] == "below range" and shock["band_point_kmh"] is None
    assert shock["p5_kmh"] == 3.0 and shock["p5_at_range_end"]
    assert 3.0 < shock["p95_kmh"] and 0 < shock["samples_found"] < 9
    assert ride["s_seed"] > 0 and shock["s_seed"] == 0          # only the ride has samples
    assert ride["p5_kmh"] < ride["p5_parameters_kmh"]            # and they widen it
    rows = list(csv.DictReader(open(out.with_suffix(".csv"))))
    assert rows[0]["p5_kmh"] == "km/h" and float(rows[1]["p5_kmh"]) == pytest.approx(
        ride["p5_kmh"], rel=1e-3)
    with h5py.File(out) as archive:
        assert archive["nrmm/shock/p95_kmh"].attrs["units"] == "km/h"
        assert json.loads(archive["nrmm"].attrs["bands"])["searches"] == 18


def test_ride_searches_begun_at_the_spectral_estimate_agree_with_the_scan_in_fewer_runs(
        small, tmp_path):
    """plan_nrmm's ride searches start at the speed where the linearised model's spectral
    absorbed power reaches 6 W (spectral_starts); the limit found is the scan's within the
    search's tolerance, in fewer runs; the digest tells the two jobs apart."""
    slower = small.replace(".toml", "-60.toml")
    Path(slower).write_text(Path(small).read_text().replace("max_speed_kmh = 120.0",
                                                            "max_speed_kmh = 60.0"))
    hinted = plan_nrmm(slower, rms_in=(1.5,), heights_in=(), seeds=1)
    scanned = plan_nrmm(slower, rms_in=(1.5,), heights_in=(), seeds=1, spectral=False)
    assert hinted.searches[0].start_kmh is not None and scanned.searches[0].start_kmh is None
    assert hinted.digest() != scanned.digest()
    a = run_nrmm(hinted, tmp_path / "hinted.h5", InProcess())
    b = run_nrmm(scanned, tmp_path / "scanned.h5", InProcess())
    assert a["ride"][0]["speed_kmh"] == pytest.approx(b["ride"][0]["speed_kmh"], abs=0.3,
                                                      rel=0.01)
    assert a["runs"] < b["runs"]
    # the estimate is where the limit is, roughly (linear: the two-axle example's stops and
    # lift-off make the runs rougher than the estimate, docs/spectral_vs_time.md)
    assert 0.4 < hinted.searches[0].start_kmh / a["ride"][0]["speed_kmh"] < 2.5


def test_one_spectral_curve_serves_every_roughness_of_a_seed(small):
    """The spectral estimate is linear in the course's PSD: spectral_starts takes the power
    curve of one roughness times the elevations' scale squared for the others (the roughness
    levels of one seed are one profile scaled), and gives the starts computed one by one."""
    from ridsim_sym.nrmm import elevation_scale, spectral_starts
    from ridsim_sym.speeds import spectral_start
    plan = plan_nrmm(small, rms_in=(1.0, 2.5), heights_in=(), seeds=1, spectral=False)
    first, second = (s.profile for s in plan.searches)
    assert elevation_scale(first, second) == pytest.approx(2.5, rel=1e-12)
    assert elevation_scale(first, course("random:1in:1:length=%gm" % plan.course_length)) is None
    linear = pipeline.linearize(pipeline.prepare(small, "flat", compile_c=False))
    shared = spectral_starts(plan)
    for search in plan.searches:
        alone = spectral_start(linear, search.profile, plan.bracket)
        assert shared[search.value_in] == pytest.approx(alone, rel=1e-9)
    assert shared[1.0][0] > shared[2.5][0]          # a rougher course limits a slower speed


def test_a_ride_run_keeps_to_the_converged_answer_where_a_wheel_meets_a_second_bump(monkeypatch):
    """NRMM's random:3in:2 at this speed (one run of `nrmm m113a1-B --seeds 3`'s search): at
    22.5 s into the stationary window wheel 1's rim meets a second bump. On one machine, with a
    step bound of a quarter of the course's spacing, CVODE at the ride tolerance stepped over
    that onset and landed on a wrong branch (the wheel driven into rebound under a 236 kN
    contact force, its patch 122 deg): the absorbed power 15 % high, the seat peak 10 %,
    against rtol 1e-4 (pipeline.STEPS_PER_FEATURE). Whether a run lands there depends on the
    last bits of the course and the libraries (on another machine no bound from 1 to 8 steps a
    feature did), so each bound here must give either the converged answer or a patch that
    marks the run for the rerun, which gives it; and the rerun itself is made to happen by a
    patch limit below this run's own patch."""
    prepared = pipeline.prepare("m113a1-B", "random:3in:2:length=500m", speed_kmh=3.0)
    plan = RunPlan.make(prepared.vehicle.spec, prepared.course, "ride", (3.0, 64.0),
                        stationary_s=25.0)
    v_kmh = 12.273820307063485
    ours = run_at(prepared, plan, v_kmh)
    case = pipeline.prepare("m113a1-B", "random:3in:2:length=500m", speed_kmh=v_kmh)
    t_end, window = plan.window(v_kmh)
    converged = pipeline.run(case, t_end, window=window, rtol=1e-4, metrics_only=True)[3]
    metrics = ("absorbed_power_w", "seat_peak_g")
    for metric in metrics:
        assert ours[metric] == pytest.approx(converged[metric], rel=0.01), metric
    for steps in (2, 4):
        monkeypatch.setattr(pipeline, "STEPS_PER_FEATURE", steps)
        result, _, _, guarded = pipeline.run(case, t_end, window=window, metrics_only=True)
        if "rerun_rtol" in result.stats:
            assert result.stats["widest_patch_deg_first"] > pipeline.PATCH_LIMIT_DEG
        assert result.stats["widest_patch_deg"] < 70
        for metric in metrics:
            assert guarded[metric] == pytest.approx(converged[metric], rel=0.01), (steps, metric)
    monkeypatch.setattr(pipeline, "STEPS_PER_FEATURE", 8)
    monkeypatch.setattr(pipeline, "PATCH_LIMIT_DEG", 50.0)       # this run's patch: 52-65 deg
    result, _, _, guarded = pipeline.run(case, t_end, window=window, metrics_only=True)
    assert result.stats["rerun_rtol"] == pipeline.CHECK_RTOL
    assert result.stats["widest_patch_deg_first"] > 50.0
    for metric in metrics:
        assert guarded[metric] == pytest.approx(converged[metric], rel=1e-6), metric


def test_the_height_curve_can_judge_iso2631_5s_risk_factor_instead_of_the_peak(tmp_path):
    """`nrmm --shock-criterion spine`: the height searches judge seat_r_factor against
    SPINE_LIMIT_R (the runs record it), the job is another job (its digest differs, so an
    archive of the 2.5 g curve is not mixed with it), and at the speed found R is the limit
    within the search's tolerance."""
    from ridsim_sym.speeds import LOG_TOL, SPINE_LIMIT_R
    plan = lambda criterion: plan_nrmm("m113a1-B", rms_in=(), heights_in=(6.0,), seeds=1,
                                       shock_criterion=criterion)
    spine, peak = plan("spine"), plan("shock")
    assert [s.kind for s in spine.searches] == ["spine"]
    assert spine.digest() != peak.digest() and "seat_r_factor" in spine.metrics
    report = run_nrmm(spine, tmp_path / "spine.h5", InProcess())
    (row,) = report["shock"]
    assert row["metric"] == "seat_r_factor" and row["outcome"] == "found"
    runs = read_study(tmp_path / "spine.h5")["rows"]
    at = min(runs, key=lambda r: abs(r["speed_kmh"] - row["speed_kmh"]))
    assert abs(np.log(at["metrics"]["seat_r_factor"] / SPINE_LIMIT_R)) <= LOG_TOL
    with pytest.raises(InputError, match="criterion"):
        plan("sprint")
    stricter = plan_nrmm("m113a1-B", rms_in=(), heights_in=(6.0,), seeds=1,
                         shock_criterion="spine", spine_limit=1.42)       # --r-limit
    assert stricter.digest() != spine.digest()
    assert stricter.searches[0].as_job(stricter)["limit"] == 1.42
    with pytest.raises(InputError, match="r-limit"):
        plan_nrmm("m113a1-B", rms_in=(), heights_in=(6.0,), seeds=1, spine_limit=1.42)
