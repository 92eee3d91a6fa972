"""Outputs when the machine says no (issue 39): a full disk or a place that cannot be written
gives one line, leaves no partial file, and keeps what was archived before it."""
import errno
import json

import pytest

from ridsim_sym.cli import main
from ridsim_sym.errors import OutputError
from ridsim_sym.io.files import written
from test_vehicle_files import SMALL


def full(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


def test_a_failed_write_leaves_the_old_file_and_no_scratch(tmp_path):
    target = tmp_path / "curves.csv"
    target.write_text("old\n")
    with pytest.raises(OSError):
        with written(target) as scratch:
            scratch.write_text("half of the new")
            full()
    assert target.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == [
        "curves.csv"]
    with written(target) as scratch:
        scratch.write_text("new\n")
    assert target.read_text() == "new\n"


def test_a_full_disk_while_the_figures_are_drawn_is_one_line_and_keeps_the_run(tmp_path, capsys,
                                                                               monkeypatch):
    from matplotlib.figure import Figure

    from ridsim_sym.io import list_runs
    vehicle = tmp_path / "v.toml"
    vehicle.write_text(SMALL)
    monkeypatch.setattr(Figure, "savefig", full)
    code = main(["simulate", str(vehicle), "--course", "triangle-bump", "--speed", "20",
                 "--out", str(tmp_path / "runs.h5"), "--plot", str(tmp_path / "figs" / "run.png"),
                 "-q"])
    err = capsys.readouterr().err
    assert code == 1 and len(err.strip().splitlines()) == 1, err
    assert "No space left on device" in err and "internal error" not in err
    assert len(list_runs(tmp_path / "runs.h5")) == 1                    # the run is kept
    assert not list((tmp_path / "figs").glob("*"))                      # nothing partial


def test_matrices_where_nothing_can_be_written_are_one_line(tmp_path, capsys):
    vehicle = tmp_path / "v.toml"
    vehicle.write_text(SMALL)
    code = main(["linearize", str(vehicle), "--out", "/proc/ridsim-x.npz", "-q"])
    err = capsys.readouterr().err
    assert code in (1, 2) and len(err.strip().splitlines()) == 1, err
    assert "internal error" not in err


def test_a_full_disk_during_a_sweep_stops_it_in_one_line_with_the_archive_intact(
        tmp_path, monkeypatch):
    """The batch in flight runs again on resume; the cases recorded before stay as they were."""
    import shutil

    from ridsim_sym.io import archive
    from ridsim_sym.io.archive import read_study
    from ridsim_sym.study import load_study, run_study
    from test_nrmm import InProcess
    from test_study import STUDY, study_file
    study = load_study(study_file(tmp_path))
    out = tmp_path / "s.h5"
    calls = {"n": 0}
    copy = shutil.copyfile

    def filling(source, target, *args, **kwargs):     # the disk fills after the first batch
        calls["n"] += 1
        if calls["n"] > 1:
            full()
        return copy(source, target, *args, **kwargs)

    monkeypatch.setattr(archive.shutil, "copyfile", filling)
    with pytest.raises(OutputError, match="No space left on device.*resumes"):
        run_study(study, out, InProcess(), 1)
    before = read_study(out)["rows"]
    assert before and not list(tmp_path.glob(".s.h5.*.tmp"))
    monkeypatch.setattr(archive.shutil, "copyfile", copy)
    summary = run_study(study, out, InProcess(), 1)
    assert summary["kept"] == len(before) and summary["ok"] == len(study.cases())
    assert json.dumps(read_study(out)["rows"][:len(before)], default=str) == json.dumps(
        before, default=str)
    assert STUDY                                                       # (the study's text)


def _damaged_copies(tmp_path):
    """A real study archive and copies damaged as issue 39 found them: garbage at 1 %, 50 % and
    97 % of the file, /study a data set, a column gone, a run a data set, a run's t gone."""
    import h5py
    import numpy as np

    from ridsim_sym.study import load_study, run_study
    from test_nrmm import InProcess
    from test_study import study_file
    run_study(load_study(study_file(tmp_path)), tmp_path / "good.h5", InProcess(), 1)
    good = (tmp_path / "good.h5").read_bytes()
    rng = np.random.default_rng(0)

    def garbage(fraction):
        def damage(path):
            data = bytearray(path.read_bytes())
            at = int(len(data) * fraction)
            data[at:at + 4096] = rng.bytes(len(data[at:at + 4096]))
            path.write_bytes(bytes(data))
        return damage

    def edit(change):
        def damage(path):
            with h5py.File(path, "a") as archive:
                change(archive)
        return damage

    def study_as_data(archive):
        del archive["study"]
        archive["study"] = np.arange(3)

    def run_as_data(archive):
        del archive["runs/case-0000"]
        archive["runs/case-0000"] = np.zeros(2)

    damages = {"garbage at 1 %": garbage(0.01), "garbage at 50 %": garbage(0.5),
               "garbage at 97 %": garbage(0.97), "/study a data set": edit(study_as_data),
               "a column gone": edit(lambda a: a["study"].pop("applied")),
               "a run a data set": edit(run_as_data),
               "a run's t gone": edit(lambda a: a["runs/case-0000"].pop("t"))}
    copies = {}
    for k, (label, damage) in enumerate(damages.items()):
        path = tmp_path / f"damaged{k}.h5"
        path.write_bytes(good)
        damage(path)
        copies[label] = path
    return copies


def test_damaged_archives_are_named_before_report_export_or_a_resume_uses_them(tmp_path,
                                                                               capsys):
    from ridsim_sym.errors import InputError
    from ridsim_sym.io.archive import read_study
    from ridsim_sym.study import load_study, run_study
    from test_nrmm import InProcess
    from test_study import study_file
    study = load_study(study_file(tmp_path))
    for label, path in _damaged_copies(tmp_path).items():
        for argv in (["report", str(path), "--figures", str(tmp_path / "figs")],
                     ["export", str(path), "--csv", str(tmp_path / "csv")]):
            code = main([*argv, "-q"])
            err = capsys.readouterr().err
            assert code == 2 and "is damaged at" in err and len(err.splitlines()) == 1, \
                (label, argv[0], err)
        with pytest.raises(InputError, match="is damaged at"):      # a resume refuses it
            run_study(study, path, InProcess(), 1)
        with pytest.raises(InputError, match="is damaged at"):
            read_study(path)
    assert len(read_study(tmp_path / "good.h5")["rows"]) == len(study.cases())


def test_read_result_without_a_run_id_reads_the_newest_run(tmp_path):
    import numpy as np

    from ridsim_sym.io import read_result, write_run
    from ridsim_sym.io.result import RunResult
    path = tmp_path / "runs.h5"
    for k, name in enumerate(["zz-first", "aa-second", "mm-third"]):       # not in name order
        t = np.linspace(0, 1, 5)
        write_run(path, name, RunResult(t, np.zeros((5, 1)) + k, np.zeros((5, 1)),
                                        np.zeros((5, 1)), ["y_h"], {}, {}))
    assert read_result(path).q[0, 0] == 2.0
    assert read_result(path, "zz-first").q[0, 0] == 0.0


def _write_three(path, prefix):
    from test_archive import _write_one
    for k in range(3):
        _write_one(path, f"{prefix}-{k}")


def test_lock_files_last_only_as_long_as_the_command_and_still_exclude(tmp_path):
    """The turn's lock file is removed by its holder before it lets go (a waiter that locked the
    removed file takes the new one): ten processes adding three runs each to one archive keep all
    thirty, and no .lock or .job file is left behind."""
    from ridsim_sym.io import list_runs
    from ridsim_sym.io.archive import job_lock
    from test_archive import run_in_processes
    path = tmp_path / "shared.h5"
    assert run_in_processes(_write_three, [(str(path), f"w{k}") for k in range(10)]) == [0] * 10
    assert len(list_runs(path)) == 30
    with job_lock(path, "a test job"):
        assert (tmp_path / ".shared.h5.job").exists()
        with pytest.raises(Exception, match="in use by a test job"):
            with job_lock(path, "a second job"):
                pass
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shared.h5"]
