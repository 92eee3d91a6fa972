"""Parametric studies: study files, the case table, local pool and Dask, resuming after a kill."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ridsim_sym import pipeline
from ridsim_sym.cli import main
from ridsim_sym.io import read_study
from ridsim_sym.solvers.executors import DaskCluster, LocalPool
from ridsim_sym.study import load_study, run_study
from test_vehicle_files import SMALL

STUDY = """name = "small-k"
description = "suspension rate and damping of a small vehicle"
vehicle = "small.toml"
[[runs]]
course = "triangle-bump"
speed_kmh = [10.0, 20.0]
t_end = 1.5
[vary]
method = "grid"
[vary.parameters]
"susp?_k" = { scale = [0.8, 1.0, 1.2] }
"susp?_c" = [1000.0, 3000.0]
"""


def study_file(folder, text=STUDY, name="study.toml"):
    (folder / "small.toml").write_text(SMALL)
    path = folder / name
    path.write_text(text)
    return path


def recorded_cases(path) -> int:
    """How many cases a study archive holds, read cheaply (read_study checks the whole archive
    first, too slow to poll a running sweep with)."""
    import h5py
    with h5py.File(path, "r") as archive:
        return len(archive["study/case"]) if "study/case" in archive else 0


def without_wall_time(rows):
    return [{k: v for k, v in row.items() if k != "wall_s"} for row in rows]


def test_grid_list_and_latin_hypercube_expand_as_asked(tmp_path):
    grid = load_study(study_file(tmp_path))
    assert len(grid.cases()) == 2 * 3 * 2                 # speeds x rates x dampings
    assert {c["point"]["susp?_c"] for c in grid.cases()} == {1000.0, 3000.0}
    listed = load_study(study_file(tmp_path, STUDY.replace('"grid"', '"list"').replace(
        "[0.8, 1.0, 1.2]", "[0.8, 1.2]")))
    assert [c["point"] for c in listed.cases()][:2] == [{"susp?_k": 0.8, "susp?_c": 1000.0},
                                                          {"susp?_k": 1.2, "susp?_c": 3000.0}]
    lhs_text = STUDY.replace('"grid"', '"lhs"\nsamples = 8\nseed = 3').replace(
        '{ scale = [0.8, 1.0, 1.2] }', '{ scale_range = [0.8, 1.2] }').replace(
        '[1000.0, 3000.0]', '{ range = [1000.0, 3000.0] }')
    lhs = load_study(study_file(tmp_path, lhs_text))
    points = np.array([[p["susp?_k"], p["susp?_c"]] for p in lhs.points])
    assert points.shape == (8, 2)
    for column, (low, high) in zip(points.T, ((0.8, 1.2), (1000.0, 3000.0))):
        bins = np.floor((column - low) / (high - low) * 8).astype(int)
        assert sorted(bins) == list(range(8))             # one sample in each stratum
    again = load_study(study_file(tmp_path, lhs_text))
    assert again.points == lhs.points and again.digest() == lhs.digest()


@pytest.mark.parametrize("old, new, fragment", [
    ('name = "small-k"', 'nme = "small-k"', "nme: unknown key"),
    ('"grid"', '"sobol"', "'sobol' is not one of grid, list, lhs"),
    ('"grid"', '"list"', "the list method needs lists of one length"),
    ('"susp?_c"', '"sus?_c"', "unknown parameter 'sus?_c'"),
    ("t_end = 1.5", "t_end = -1.5", "runs[1].t_end: must be positive"),
], ids=["key", "method", "lengths", "parameter", "t_end"])
def test_a_mistake_in_a_study_file_gives_one_line_and_exit_2(tmp_path, capsys, old, new,
                                                             fragment):
    path = study_file(tmp_path, STUDY.replace(old, new))
    assert main(["sweep", str(path), "--workers", "1", "--out", str(tmp_path / "s.h5")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err, err


def test_pool_and_dask_give_the_same_case_table_and_it_is_the_direct_run(tmp_path):
    study = load_study(study_file(tmp_path))
    pool = run_study(study, tmp_path / "pool.h5", LocalPool(2), 2)
    dask = run_study(study, tmp_path / "dask.h5", DaskCluster(None, 2), 2)
    assert pool["ok"] == dask["ok"] == 12 and pool["failed"] == dask["failed"] == 0
    rows = read_study(tmp_path / "pool.h5")["rows"]
    assert without_wall_time(rows) == without_wall_time(read_study(tmp_path / "dask.h5")["rows"])
    # one case against a direct run with the same overrides: the study sets what it says
    row = next(r for r in rows if r["speed_kmh"] == 20.0 and r["point"] == {"susp?_k": 1.2,
                                                                            "susp?_c": 3000.0})
    assert row["applied"] == {"susp1_k": 48000.0, "susp2_k": 48000.0, "susp1_c": 3000.0,
                              "susp2_c": 3000.0}
    case = pipeline.prepare(study.vehicle, "triangle-bump", speed_kmh=20.0,
                            overrides=row["applied"])
    metrics = pipeline.run(case, 1.5)[3]
    for name, value in row["metrics"].items():
        assert value == pytest.approx(metrics[name], rel=1e-12)
    # stiffer suspension, harder ride at a given damping: the table is physics, not noise
    peaks = {r["point"]["susp?_k"]: r["metrics"]["seat_rms_g"] for r in rows
             if r["speed_kmh"] == 10.0 and r["point"]["susp?_c"] == 1000.0}
    assert peaks[0.8] < peaks[1.0] < peaks[1.2]


def test_a_failed_case_is_recorded_the_study_goes_on_and_a_retry_reruns_it(tmp_path, capsys):
    """No suspension rate: valid input, but nothing holds the hull up (the static solution
    fails). --retry-failed runs those cases again, and their rows replace the old ones."""
    path = study_file(tmp_path, STUDY.replace('{ scale = [0.8, 1.0, 1.2] }', '[40000.0, 0.0]'))
    out = tmp_path / "s.h5"
    sweep = ["sweep", str(path), "--workers", "1", "--out", str(out), "--json"]
    assert main(sweep) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["ok"] == 4 and summary["failed"] == 4
    failed = [r for r in read_study(out)["rows"] if r["status"] == "failed"]
    assert {r["point"]["susp?_k"] for r in failed} == {0.0}
    for row in failed:
        assert all(v is None for v in row["metrics"].values())
        assert "Error" in row["error"], row["error"]
    assert main(sweep) == 0 and json.loads(capsys.readouterr().out)["ran"] == 0
    assert main([*sweep, "--retry-failed"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["ran"] == 4 and again["kept"] == 4 and again["failed"] == 4
    assert sorted(r["case"] for r in read_study(out)["rows"]) == list(range(8))


@pytest.mark.parametrize("old, new, fragment", [
    ('[1000.0, 3000.0]', '[1000.0, -5.0]', "susp1_c = -5 N s/m is outside its valid range"),
    ('course = "triangle-bump"', 'course = "moon"', "unknown course"),
    ("speed_kmh = [10.0, 20.0]", "speed_kmh = 1000", "speed_kmh: must be at most 180"),
    ('name = "small-k"', 'name = "../../x"', "name: '../../x': use letters"),
], ids=["range", "course", "speed", "name"])
def test_a_bad_study_stops_before_any_case_runs(tmp_path, capsys, old, new, fragment):
    path = study_file(tmp_path, STUDY.replace(old, new))
    out = tmp_path / "s.h5"
    assert main(["sweep", str(path), "--workers", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err, err
    assert not out.exists()


@pytest.mark.parametrize("old, new, fragment", [
    ("t_end = 1.5", "t_end = 1.5\n", None),
    ('description = "suspension', 'traces = "false"\ndescription = "suspension',
     "traces: must be true or false"),
    ('description = "suspension', 'metrics = []\ndescription = "suspension',
     "metrics: must be a non-empty list"),
    ('"susp?_c" = [1000.0, 3000.0]', '"susp?_c" = [1000.0, 3000.0]\n"susp?_friction" = '
     + str([float(k) for k in range(2000)]) + '\n"susp?_upper_rate" = '
     + str([float(k) for k in range(2000)]), "more cases than the cap allows"),
], ids=["nothing", "traces", "metrics", "cap"])
def test_study_fields_are_type_checked_and_a_huge_grid_is_refused(tmp_path, old, new, fragment):
    from ridsim_sym.errors import InputError
    path = study_file(tmp_path, STUDY.replace(old, new))
    if fragment is None:
        assert load_study(path).traces is True
        return
    with pytest.raises(InputError, match=fragment):
        load_study(path)


def test_a_killed_sweep_resumes_keeping_every_finished_case_and_running_none_twice(tmp_path):
    """SIGKILL the sweep (and its workers) once a few batches are recorded; the restart runs
    only the cases not in the archive, and the recorded ones keep their rows (wall times
    included: they were not run again)."""
    text = STUDY.replace("speed_kmh = [10.0, 20.0]", "speed_kmh = [8.0, 10.0, 12.0, 14.0, 16.0]")
    text = text.replace("t_end = 1.5", "t_end = 4.0")
    path = study_file(tmp_path, text)
    out = tmp_path / "s.h5"
    command = [sys.executable, "-m", "ridsim_sym.cli", "sweep", str(path), "--workers", "1",
               "--out", str(out), "--json"]
    sweep = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             start_new_session=True, env=dict(os.environ))
    deadline = time.monotonic() + 120
    recorded = 0
    while recorded < 8 and time.monotonic() < deadline and sweep.poll() is None:
        time.sleep(0.05)
        if out.exists():
            try:
                recorded = recorded_cases(out)
            except Exception:        # caught between the copy and the rename: read again
                pass
    os.killpg(sweep.pid, signal.SIGKILL)
    sweep.wait()
    before = read_study(out)["rows"]
    assert 8 <= len(before) < 30, "the sweep finished before it could be killed"
    finished = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert finished.returncode == 0, finished.stderr
    summary = json.loads(finished.stdout)
    assert summary["kept"] == len(before) and summary["ran"] == 30 - len(before)
    after = read_study(out)["rows"]
    assert [r["case"] for r in after] == list(range(30))
    kept = {r["case"]: r for r in before}
    assert all(r == kept[r["case"]] for r in after if r["case"] in kept)
    assert not list(tmp_path.glob(".s.h5.*.tmp"))          # no scratch copy left behind


def test_report_sorts_the_table_and_draws_the_study(tmp_path, capsys):
    study = load_study(study_file(tmp_path))
    run_study(study, tmp_path / "s.h5", LocalPool(1), 1)
    assert main(["report", str(tmp_path / "s.h5"), "--sort", "seat_rms_g",
                 "--figures", str(tmp_path / "fig"), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for speed in (10.0, 20.0):
        values = [r["metrics"]["seat_rms_g"] for r in report["rows"] if r["speed_kmh"] == speed]
        assert values == sorted(values)
    assert len(report["figures"]) == 4                      # traces and metrics per speed
    assert all(Path(f).stat().st_size > 10_000 for f in report["figures"])


def test_the_bundled_thesis_studies_load_and_name_real_parameters():
    """The five studies of sec 5.4-5.5, each over the 6" obstacle and LETE48; every pattern
    matches parameters of every layout it runs (assembled, not compiled)."""
    from ridsim_sym.study import check_parameters
    sizes = {"wheel-stiffness": 6, "torsion-bar-rate": 6, "shock-damping": 6,
             "shock-placement": 6, "hydrogas": 8}
    for name, size in sizes.items():
        study = load_study(name)
        assert len(study.cases()) == size
        assert {c["course"] for c in study.cases()} == {"half-round-6in", "lete48"}
        check_parameters(study)


def _dies_or_squares(k):
    """A job for the pool: job 3 kills its worker every time, job 5 the first time only."""
    import tempfile
    once = Path(tempfile.gettempdir()) / f"ridsim-test-once-{os.getppid()}"
    if k == 3 or (k == 5 and not once.exists()):
        once.touch()
        os.kill(os.getpid(), signal.SIGKILL)
    return k * k


def test_a_dead_worker_takes_only_its_own_job_down():
    """Before, one killed worker aborted the whole sweep (BrokenProcessPool)."""
    from ridsim_sym.solvers.executors import WorkerDied
    import tempfile
    results = dict(LocalPool(2).map_unordered(_dies_or_squares, range(8)))
    (Path(tempfile.gettempdir()) / f"ridsim-test-once-{os.getpid()}").unlink(missing_ok=True)
    assert sorted(results) == list(range(8))
    assert isinstance(results.pop(3), WorkerDied)
    assert results == {k: k * k for k in range(8) if k != 3}          # job 5 on its second try


def _quiet_settings(_):
    import dask
    from ridsim_sym.solvers.executors import QUIET_WORKERS
    return tuple(dask.config.get(key) for key in QUIET_WORKERS)


def test_a_local_dask_clusters_workers_run_quiet():
    """The statistical profiler's 10 ms stack samples and the event loop's fast timers contend
    for the GIL with CVODE's Python callbacks (the NRMM job on two workers: 102 s with the
    profiler, 85 s without); the settings reach the workers, and the parent keeps its own."""
    pytest.importorskip("distributed")
    from ridsim_sym.solvers.executors import QUIET_WORKERS
    before = _quiet_settings(None)
    assert before != tuple(QUIET_WORKERS.values())
    seen = set(dict(DaskCluster(None, 2).map_unordered(_quiet_settings, [0, 1])).values())
    assert seen == {tuple(QUIET_WORKERS.values())}
    assert _quiet_settings(None) == before


@pytest.mark.parametrize("executor", ["LocalPool(2)", "DaskCluster(None, 2)"])
def test_workers_end_when_the_parent_is_killed(tmp_path, executor):
    """The pool's workers watch their parent; a local Dask cluster's go with its scheduler,
    which lives in the parent."""
    script = f"""
import os, time
from ridsim_sym.solvers.executors import DaskCluster, LocalPool
def job(k):
    open({str(tmp_path)!r} + f"/worker-{{os.getpid()}}", "w").close()
    time.sleep(120)
if __name__ == "__main__":
    list({executor}.map_unordered(job, range(2)))
"""
    (tmp_path / "parent.py").write_text(script)
    parent = subprocess.Popen([sys.executable, str(tmp_path / "parent.py")], cwd=tmp_path)
    deadline = time.time() + 60
    while len(list(tmp_path.glob("worker-*"))) < 2 and time.time() < deadline:
        time.sleep(0.2)
    workers = [int(p.name.split("-")[1]) for p in tmp_path.glob("worker-*")]
    assert len(workers) == 2
    parent.kill()
    parent.wait()
    deadline = time.time() + 45
    alive = lambda pid: Path(f"/proc/{pid}").exists() and "zombie" not in \
        Path(f"/proc/{pid}/status").read_text().lower()
    while any(alive(pid) for pid in workers) and time.time() < deadline:
        time.sleep(0.2)
    assert not any(alive(pid) for pid in workers)


def test_a_garbled_study_archive_is_named_as_damaged_not_resumed(tmp_path):
    """Before, a study archive garbled in the middle was reported as '8 kept' by sweep."""
    import h5py
    from ridsim_sym.errors import InputError
    from ridsim_sym.io import write_study_rows
    study = load_study(study_file(tmp_path))
    cases = study.cases()
    rows = [{"case": c["case"], "status": "ok", "error": "", "wall_s": 1.0, "applied": {},
             "metrics": dict.fromkeys(study.metrics, 0.5), "result": None} for c in cases[:8]]
    out = tmp_path / "s.h5"
    write_study_rows(out, study, cases, rows)
    with h5py.File(out, "r") as archive:
        chunk = archive["study/speed_kmh"].id.get_chunk_info(0)
    data = bytearray(out.read_bytes())
    data[chunk.byte_offset + 3] ^= 0xFF
    out.write_bytes(bytes(data))
    with pytest.raises(InputError, match="is damaged"):
        run_study(study, out, LocalPool(1), 1)


def test_a_study_over_two_courses_builds_its_vehicle_once(tmp_path, monkeypatch):
    """The thesis's studies run each variant over the 6" half-round and LETE48: with the course
    as run-time data one model library serves both (counted in an empty cache, the workers'
    builds included)."""
    monkeypatch.setenv("RIDSIM_CACHE", str(tmp_path / "cache"))
    two_courses = STUDY.replace('speed_kmh = [10.0, 20.0]', 'speed_kmh = 10.0').replace(
        't_end = 1.5', 't_end = 0.5\n[[runs]]\ncourse = "half-round-6in"\nspeed_kmh = 12.0\n'
                       't_end = 0.5').replace('{ scale = [0.8, 1.0, 1.2] }', '[40000.0]')
    summary = run_study(load_study(study_file(tmp_path, two_courses)), tmp_path / "s.h5",
                        LocalPool(1), 1)
    assert summary["ok"] == 4 and summary["failed"] == 0
    models = [p for p in (tmp_path / "cache").glob("ridsim_*.so")]
    assert len(models) == 1, models
    # the archive is complete without the vehicle file: its text, its spec, each run's
    info = read_study(tmp_path / "s.h5")
    assert info["vehicle_file_text"] == SMALL and info["vehicle_spec"]["name"] == "two-axle"
    import h5py
    with h5py.File(tmp_path / "s.h5") as archive:
        runs = archive["runs"]
        assert len(runs) == 4
        assert all(json.loads(run.attrs["vehicle_spec"])["name"] == "two-axle"
                   and "parameter_table" in run for run in runs.values())


def test_an_edited_vehicle_file_or_course_is_another_study(tmp_path):
    """A resume keeps the recorded rows only of the same study made of the same inputs: the
    digest follows the vehicle file's content and the course's points, so an archive is not
    resumed after either changed (run_study refuses it, "holds another study")."""
    csv = tmp_path / "bump.csv"
    csv.write_text("x,y\n0,0\n1,0.05\n2,0\n")
    path = study_file(tmp_path, STUDY.replace('course = "triangle-bump"', f'course = "{csv}"'))
    first = load_study(path).digest()
    assert load_study(path).digest() == first
    csv.write_text("x,y\n0,0\n1,0.06\n2,0\n")
    second = load_study(path).digest()
    assert second != first
    (tmp_path / "small.toml").write_text(SMALL.replace("mass = 1000.0", "mass = 1100.0"))
    assert load_study(path).digest() not in (first, second)


def test_a_second_job_on_an_archive_in_use_is_refused_naming_the_first(tmp_path, capsys):
    """Two jobs on one new archive both used to exit 0, one's cases gone or mixed into the
    other's. A job holds its archive from start to end: a sweep or an nrmm job started on an
    archive another job holds is refused in one line that names it, and writes nothing."""
    from ridsim_sym.io.archive import job_lock
    out = tmp_path / "two.h5"
    path = study_file(tmp_path)
    with job_lock(out, "the study first-job"):
        assert main(["sweep", str(path), "--workers", "1", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert "is in use by the study first-job" in err and err.count("\n") == 1
        assert main(["nrmm", "examples/two-axle.toml", "--rms", "1", "--heights", "none",
                     "--seeds", "1", "--workers", "1", "--out", str(out)]) == 2
        assert "is in use by the study first-job" in capsys.readouterr().err
    assert not out.exists()
    # held no longer, the archive takes the job
    assert main(["sweep", str(path), "--workers", "1", "--out", str(out)]) == 0


@pytest.mark.parametrize("name", ["../../../escaped", "/tmp/escaped-absolute", "a/b\\c"])
def test_names_read_from_an_archive_never_lead_its_figures_out_of_the_folder(tmp_path, capsys,
                                                                          name):
    """An archive is untrusted input: a study name of '../../../x' or an absolute path made
    `report --figures figs` write its PNGs outside figs."""
    import h5py
    study = load_study(study_file(tmp_path))
    out = tmp_path / "deep" / "s.h5"
    run_study(study, out, LocalPool(1), 1)
    with h5py.File(out, "a") as archive:
        archive["study"].attrs["name"] = name
    figures = tmp_path / "deep" / "figs"
    assert main(["report", str(out), "--figures", str(figures), "--json"]) == 0
    written = [Path(f).resolve() for f in json.loads(capsys.readouterr().out)["figures"]]
    assert written and all(f.parent == figures.resolve() for f in written)
    assert not list(tmp_path.glob("escaped*")) and not Path("/tmp/escaped-absolute_flat").exists()


def test_export_writes_a_study_or_nrmm_archives_case_table(tmp_path, capsys):
    """`export` of an nrmm archive said it held no runs: a study's or an nrmm job's archive
    exports its case table as CSV (a units row under the names), its name made safe."""
    import csv
    out = tmp_path / "s.h5"
    run_study(load_study(study_file(tmp_path)), out, LocalPool(1), 1)
    assert main(["export", str(out), "--csv", str(tmp_path / "csv"), "--json"]) == 0
    written = json.loads(capsys.readouterr().out)["written"]
    table = [Path(f) for f in written if f.endswith("_cases.csv")]
    assert len(table) == 1 and table[0].parent == tmp_path / "csv"
    rows = list(csv.reader(table[0].open()))
    assert rows[0][:3] == ["case", "model", "course"] and rows[1][3] == "km/h"
    assert "seat_peak_g" in rows[0] and rows[1][rows[0].index("seat_peak_g")] == "g"
    assert len(rows) - 2 == len(read_study(out)["rows"])
