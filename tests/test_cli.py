"""The CLI contract (DESIGN.md): JSON keys, one-line errors and exit codes."""
import json
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from ridsim_sym.cli import main

# The lightest M113A1 layout (MODEL I, point contact, no track): the CLI contract, not the physics.
LIGHT = ("--model", "I", "--wheel", "point", "--track", "none")
METRIC_KEYS = {"seat_peak_g", "seat_rms_g", "pitch_rms_rad_s2", "hull_peak_g", "absorbed_power_w",
               "seat_wk_rms_m_s2", "seat_vdv_m_s175"}


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli")
    out, plot = folder / "run.h5", folder / "run.png"
    return out, plot


def run_cli(capsys, *argv):
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_simulate_json_has_the_contract_keys_and_writes_archive_and_figure(capsys, simulated):
    out, plot = simulated
    # the sine course: point contact on a half-round's near-vertical flank gives the thesis's
    # eq I.1 fore-aft force F tan(gamma) with tan(gamma) up to 57, a pitch spike of tens of g at
    # the seat (physics of that model, tested in test_wheels), not what this contract test is for
    code, stdout, _ = run_cli(capsys, "simulate", "m113a1-B", *LIGHT, "--course", "sine",
                              "--speed", "14.3", "--t-end", "1.2", "--out", str(out),
                              "--plot", str(plot), "--json")
    assert code == 0
    summary = json.loads(stdout)
    for key in ("vehicle", "course", "speed_kmh", "t_end_s", "wall_s", "metrics"):
        assert key in summary
    # "at least" the contract's; the rest are the both absorbed-power forms and ISO 2631-1's set
    assert set(summary["metrics"]) == METRIC_KEYS | {
        "hull_absorbed_power_w", "absorbed_power_lee_pradko_w", "absorbed_power_filter_w",
        "hull_absorbed_power_lee_pradko_w", "hull_absorbed_power_filter_w", "seat_mtvv_m_s2",
        "seat_crest_factor", "seat_fore_aft_wd_rms_m_s2", "seat_vtv_m_s2", "seat_dz_m_s2",
        "seat_sed_mpa", "seat_r_factor",
        "course_covered_fraction"}
    metrics = summary["metrics"]
    # The course is felt: the seat sees several tenths of a g, the 25 Hz filter bounds the peak.
    assert 0.2 < metrics["seat_peak_g"] < 5.0 and 0 < metrics["seat_rms_g"] < metrics["seat_peak_g"]
    # weighted rms below the 25 Hz rms bound by Wk (<= 1.06) and above zero; VDV of a 1.2 s
    # record is at least rms * T^(1/4); absorbed power positive
    assert 0 < metrics["seat_wk_rms_m_s2"] < 1.1 * metrics["seat_rms_g"] * 9.81 * 1.5
    assert metrics["seat_vdv_m_s175"] >= metrics["seat_wk_rms_m_s2"] * 1.2 ** 0.25
    assert metrics["absorbed_power_w"] > 0
    assert summary["t_end_s"] == 1.2 and summary["speed_kmh"] == 14.3
    with h5py.File(out) as archive:
        (run_id,) = archive["runs"]
        assert archive["runs"][run_id]["t"][-1] == pytest.approx(1.2)
        assert "modes" in archive["runs"][run_id]
    assert plot.stat().st_size > 10_000
    spectra = plot.with_name("run_psd.png")
    assert str(spectra) in summary["figures"] and spectra.stat().st_size > 10_000
    bands = plot.with_name("run_bands.png")              # 1/3-octave rms against the FDP
    assert str(bands) in summary["figures"] and bands.stat().st_size > 10_000


def test_modes_json_lists_sorted_frequencies_with_shapes(capsys):
    code, stdout, _ = run_cli(capsys, "modes", "m113a1-B", *LIGHT, "--json")
    assert code == 0
    modes = json.loads(stdout)
    assert modes["coordinates"][:2] == ["y_h", "theta_h"]
    f = [m["f_hz"] for m in modes["modes"]]
    assert f == sorted(f) and len(f) == 7
    assert {m["dominant"] for m in modes["modes"][:2]} == {"y_h", "theta_h"}
    assert all(len(m["shape"]) == 7 for m in modes["modes"])
    assert 0.5 < f[0] < 3.0 and 8.0 < f[-1] < 20.0      # hull modes and wheel hop


def test_secant_modes_print_the_tangent_frequency_of_the_same_shape_beside(capsys):
    """MODEL III's torsion bars and bump stops make the secant and tangent stiffnesses differ:
    each secant mode gets one tangent mode (a permutation of the tangent run's), the hull
    modes with near-identical shapes (MAC > 0.95)."""
    common = ("modes", "m113a1-B", "--model", "III", "--wheel", "point", "--track", "none")
    code, stdout, _ = run_cli(capsys, *common, "--stiffness", "secant", "--json")
    assert code == 0
    secant = json.loads(stdout)
    tangent = json.loads(run_cli(capsys, *common, "--json")[1])
    beside = [m["f_hz"] for m in secant["tangent"]]
    np.testing.assert_allclose(sorted(beside), [m["f_hz"] for m in tangent["modes"]], rtol=1e-12)
    assert [m["f_hz"] for m in secant["modes"]] != pytest.approx(beside, rel=1e-3)
    assert all(m["mac"] > 0.95 for m in secant["tangent"][:2])
    assert all(0.0 <= m["mac"] <= 1.0 + 1e-9 for m in secant["tangent"])
    assert "tangent" not in tangent
    assert "tangent f (Hz)" in run_cli(capsys, *common, "--stiffness", "secant")[1]


@pytest.mark.parametrize("argv, fragment", [
    (["simulate", "m113a1-Z"], "unknown vehicle"),
    (["simulate", "m113a1-B", "--speed", "-5"], "speed"),
    (["simulate", "m113a1-B", *LIGHT, "--speed", "200"], "200 km/h is beyond the model's range"),
    (["simulate", "m113a1-B", "--course", "/no/such/profile.csv"], "cannot read course file"),
    (["simulate", "m113a1-B", "--course", "moon"], "unknown course"),
    (["simulate", "m113a1-B", "--t-end", "0"], "--t-end"),
    (["simulate", "m113a1-B", "--rtol", "5"], "--rtol"),
    (["simulate", "m113a1-B", *LIGHT, "--set", "k_s9=1"], "unknown parameter"),
    (["simulate", "m113a1-B", "--set", "m_h=abc"], "NAME=VALUE"),
    (["simulate", "m113a1-B", "--set", "m_h=-3"], "outside its valid range"),
    (["modes", "m113a1-B", "--model", "IV"], "unknown model 'IV'"),
    (["simulate", "m113a1-B", "--track", "5"], "invalid choice"),
    (["simulate", "m113a1-B", "--wheel", "square"], "invalid choice"),
    (["limits", "m113a1-B", "--bracket", "50", "5"], "--bracket needs 0 < LOW < HIGH"),
    (["limits", "m113a1-B", "--t-end", "0"], "--t-end must be a positive number"),
    (["limits", "m113a1-B", "--seeds", "3"], "--seeds needs a synthetic random course"),
    (["limits", "m113a1-B", "--kind", "ride", "--seeds", "0"], "a count >= 1"),
    (["simulate", "m113a1-B", "--seed", "2"], "only the synthetic random courses"),
    (["frobnicate"], "invalid choice"),
])
def test_bad_input_gives_one_line_and_exit_code_2(capsys, argv, fragment):
    code, stdout, stderr = run_cli(capsys, *argv)
    assert code == 2
    # a model built on the way announces its compile (cold cache only) before the error
    lines = [line for line in stderr.splitlines() if not line.startswith(("compiling ",
                                                                          "compiled in "))]
    assert len(lines) == 1 and fragment in lines[0] and lines[0].startswith("ridsim: error:")


@pytest.mark.parametrize("points", ["0,0\n1,0.1\n0.5,0", "0,0\n1,0\n1,0.1\n2,0.1",
                                    "0,0\n1,0.1\n1,0.1\n2,0"],
                         ids=["backwards", "vertical step", "duplicate point"])
def test_bad_csv_profile_is_refused(capsys, tmp_path, points):
    profile = tmp_path / "p.csv"
    profile.write_text(f"x,y\n{points}\n")
    code, _, stderr = run_cli(capsys, "simulate", "m113a1-B", *LIGHT, "--course", str(profile))
    assert code == 2 and "increase strictly" in stderr


def test_courses_lists_every_course_and_plots_the_synthetic_spectra(capsys, tmp_path):
    figure = tmp_path / "courses.png"
    code, stdout, _ = run_cli(capsys, "courses", "--json", "--plot", str(figure))
    assert code == 0
    report = json.loads(stdout)
    rows = {r["name"]: r for r in report["courses"]}
    assert {"half-round-6in", "sine", "lete48", "belgian-pave"} <= set(rows)
    assert rows["lete48"]["synthetic"] and not rows["sine"]["synthetic"]
    assert rows["lete48"]["rms_roughness_m"] == pytest.approx(0.059)
    assert rows["half-round-6in"]["rms_roughness_m"] is None       # an obstacle, not a course
    assert figure.stat().st_size > 10_000


def test_a_cold_build_says_so_on_stderr_once_and_not_with_json(capsys, monkeypatch, tmp_path):
    from test_vehicle_files import SMALL
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    from ridsim_sym.core.compile import compile_count, forget_loaded
    monkeypatch.setenv("RIDSIM_CACHE", str(tmp_path / "cold"))
    forget_loaded()                 # cold on disk and in this process (another test built it)
    argv = ["modes", str(path)]
    code, _, stderr = run_cli(capsys, *argv)
    assert code == 0
    lines = stderr.splitlines()
    assert lines[0].startswith("compiling two-axle MODEL I (point, track none) — first "
                               "time only, cached in ") and str(tmp_path / "cold") in lines[0]
    assert lines[1].startswith("compiled in ")
    assert run_cli(capsys, *argv)[2] == ""                         # warm: nothing
    monkeypatch.setenv("RIDSIM_CACHE", str(tmp_path / "cold-json"))
    forget_loaded()                                   # cold again, on disk and in this process
    built = compile_count()
    assert run_cli(capsys, *argv, "--json")[2] == ""
    assert compile_count() == built + 1                              # it did compile, silently


@pytest.mark.parametrize("option, value, fragment", [
    ("--out", "{folder}", "is a folder"),
    ("--out", "{folder}/notes.txt", "not an HDF5 archive"),
    ("--out", "", "the path is empty"),
    ("--plot", "{folder}/x.xyz", "must end in .png"),
    ("--animate", "{folder}/x.mp4", "must end in .gif"),
    ("--out", "{folder}/notes.txt/run.h5", "is not a folder"),
])
def test_outputs_are_checked_before_any_work(capsys, tmp_path, monkeypatch, option, value,
                                             fragment):
    (tmp_path / "notes.txt").write_text("notes")
    started = []
    from ridsim_sym import pipeline
    monkeypatch.setattr(pipeline, "prepare", lambda *a, **k: started.append(1))
    code, _, stderr = run_cli(capsys, "simulate", "m113a1-B", option,
                              value.format(folder=tmp_path))
    assert code == 2 and fragment in stderr and len(stderr.splitlines()) == 1
    assert not started


def test_a_bug_is_one_line_and_exit_1_and_debug_shows_it(capsys, monkeypatch):
    from ridsim_sym import cli
    monkeypatch.setattr(cli, "cmd_vehicles", lambda args: 1 / 0)
    code, _, stderr = run_cli(capsys, "vehicles")
    assert code == 1 and len(stderr.splitlines()) == 1
    assert stderr.startswith("ridsim: internal error: ZeroDivisionError") and "--debug" in stderr
    with pytest.raises(ZeroDivisionError):
        cli.main(["--debug", "vehicles"])


def test_a_closed_pipe_ends_quietly():
    """`ridsim ... | head`: 10 MB of output into a reader that leaves after 10 bytes."""
    import subprocess
    import sys
    script = ("import sys; from ridsim_sym import cli; "
              "cli.cmd_vehicles = lambda args: [print('x' * 1000) for _ in range(10000)]; "
              "sys.exit(cli.main(['vehicles']))")
    child = subprocess.run(f"{sys.executable} -c \"{script}\" | head -c 10", shell=True,
                           capture_output=True, text=True)
    assert child.stderr == "" and child.stdout == "x" * 10


def test_course_and_study_files_that_are_not_text_give_one_line(capsys, tmp_path):
    csv = tmp_path / "course.csv"
    csv.write_bytes(b"x,y\n0,0\n1,\xff\n")
    study = tmp_path / "study.toml"
    study.write_bytes(b'name = "caf\xe9"\n')
    for argv, fragment in [(["simulate", "m113a1-B", "--course", str(csv)], "not UTF-8"),
                           (["sweep", str(study)], "not UTF-8"),
                           (["simulate", "m113a1-B", "--course", "/dev/zero"],
                            "not a regular file")]:
        code, _, stderr = run_cli(capsys, *argv)
        assert code == 2 and fragment in stderr and len(stderr.splitlines()) == 1, stderr


def test_report_on_what_is_not_a_study_archive_gives_one_line(capsys, tmp_path):
    import h5py
    empty, foreign, text = tmp_path / "empty.h5", tmp_path / "foreign.h5", tmp_path / "a.txt"
    h5py.File(empty, "w").close()
    with h5py.File(foreign, "w") as archive:
        archive["data"] = [1.0, 2.0]
    text.write_text("notes")
    for argv, fragment in [(["report", str(empty)], "not a study archive"),
                           (["report", str(foreign)], "not a study archive"),
                           (["report", str(text)], "cannot read archive"),
                           (["report", str(foreign), "--figures", str(text)], "is a file"),
                           (["validate", "--out", str(tmp_path)], "is a folder")]:
        code, _, stderr = run_cli(capsys, *argv)
        assert code == 2 and fragment in stderr and len(stderr.splitlines()) == 1, stderr


def test_a_vehicle_given_by_path_gives_a_flat_run_id_and_the_version_is_known(capsys, tmp_path):
    """Before, examples/two-axle.toml became the nested run id runs/examples/two-axle.toml_...,
    which list_runs and read_run could not find."""
    import subprocess
    import sys

    from ridsim_sym import __version__
    from ridsim_sym.io import list_runs, read_run
    out = tmp_path / "a.h5"
    vehicle = str(Path(__file__).resolve().parents[1] / "examples" / "two-axle.toml")
    code, stdout, _ = run_cli(capsys, "simulate", vehicle, "--t-end", "0.2", "--out", str(out),
                              "--json")
    assert code == 0
    run_id = json.loads(stdout)["run_id"]
    assert run_id.startswith("two-axle_half-round-6in_") and "/" not in run_id
    assert list_runs(out) == [run_id] and read_run(out, run_id)["q"].shape[1] == 4
    child = subprocess.run([sys.executable, "-m", "ridsim_sym", "--version"],
                           capture_output=True, text=True)
    assert child.returncode == 0 and child.stdout.strip() == f"ridsim_sym {__version__}"


def test_quiet_keeps_only_errors(capsys, monkeypatch, tmp_path):
    """-q anywhere on the line: no warnings (here the broken compiler's), no compile line."""
    from ridsim_sym.core import compile as cache
    monkeypatch.setenv("CC", "false")
    monkeypatch.setenv("RIDSIM_CACHE", str(tmp_path / "cache"))
    vehicle = str(Path(__file__).resolve().parents[1] / "examples" / "two-axle.toml")
    monkeypatch.setattr(cache, "_working", {})
    code, _, stderr = run_cli(capsys, "modes", vehicle, "-q")
    assert code == 0 and stderr == ""
    monkeypatch.setattr(cache, "_working", {})
    code, _, stderr = run_cli(capsys, "modes", vehicle)
    assert code == 0 and stderr.startswith("ridsim: warning: the C compiler")
    code, _, stderr = run_cli(capsys, "--quiet", "modes", "no-such-vehicle")
    assert code == 2 and stderr.startswith("ridsim: error: unknown vehicle")


def test_help_says_a_vehicle_may_be_a_file_and_lists_the_courses(capsys):
    from ridsim_sym.components.terrain import COURSES
    for command in ("simulate", "limits", "spectral"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        assert "path of a vehicle file" in text and "or a CSV file" in text, command
        assert all(name in text.replace("- ", "-") for name in COURSES), command


def test_progress_shows_on_a_terminal_only_and_never_with_json(monkeypatch, tmp_path):
    """tqdm's bar on stderr when it is a terminal; nothing when it is not, nor with --json."""
    import io

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    vehicle = str(Path(__file__).resolve().parents[1] / "examples" / "two-axle.toml")
    argv = ["limits", vehicle, "--course", "triangle-bump", "--bracket", "5", "30",
            "--out", str(tmp_path / "l.h5")]
    for stream, extra, shown in ((Terminal(), [], True), (Terminal(), ["--json"], False),
                                 (io.StringIO(), [], False)):
        monkeypatch.setattr(sys, "stderr", stream)
        monkeypatch.setattr(sys, "stdout", io.StringIO())
        assert main([*argv, *extra]) == 0
        text = stream.getvalue()
        assert ("shock limit" in text and "run" in text) == shown, text


def test_simulate_forces_keeps_the_force_path_and_ranks_it(capsys, tmp_path):
    """--forces: the archive holds each force's part of the hull's and the seat's accelerations
    (units, the contribution axis), whose sum is the seat's own trace; the summary ranks them
    by their share of the seat peak; the figure is drawn."""
    from ridsim_sym.io.archive import read_run
    out, plot = tmp_path / "f.h5", tmp_path / "f.png"
    code, stdout, _ = run_cli(capsys, "simulate", "m113a1-B", *LIGHT, "--speed", "14.3",
                              "--t-end", "1.0", "--forces", "--out", str(out), "--plot",
                              str(plot), "--json")
    assert code == 0
    summary = json.loads(stdout)
    top = summary["force_path"]
    assert len(top) == 8 and {"name", "seat_peak_share", "seat_rms_share"} <= set(top[0])
    assert abs(top[0]["seat_peak_share"]) >= abs(top[-1]["seat_peak_share"])
    run = read_run(out, summary["run_id"])
    forces = run["forces"]
    assert forces["units"] == {"hull_force": "N", "pitch_moment": "N m", "seat_acc_y": "m/s^2"}
    assert forces["seat_acc_y"].shape == (run["t"].size, len(forces["names"]))
    np.testing.assert_allclose(forces["seat_acc_y"].sum(axis=1), run["outputs"]["seat_acc_y"],
                               atol=1e-8)
    assert (tmp_path / "f_forces.png").stat().st_size > 0


def test_a_course_in_millimetres_is_refused_with_a_hint(capsys, tmp_path):
    """The trap: a 6 in half-round written in millimetres (a 152 m bump) ran and gave a seat
    peak of 3e12 g with status ok. Now the course's relief within two vehicle lengths is held
    to ten c.g. heights, and the line says what is likely wrong."""
    x = np.linspace(0.0, 304.8, 41)
    y = np.sqrt(np.maximum(152.4 ** 2 - (x - 152.4) ** 2, 0.0))
    csv = tmp_path / "bump_mm.csv"
    csv.write_text("x,y\n" + "\n".join(f"{a:g},{b:g}" for a, b in zip(x, y)))
    code, _, err = run_cli(capsys, "simulate", "m113a1-B", *LIGHT, "--course", str(csv),
                           "--out", str(tmp_path / "r.h5"))
    assert code == 2 and "millimetres" in err and len(err.strip().splitlines()) == 1


def test_a_run_at_rest_over_a_course_is_refused():
    """The trap: prepare(vehicle, course) defaults to 0 km/h, and a run then gave all-zero
    metrics over a course the vehicle never reached."""
    from ridsim_sym import pipeline
    from ridsim_sym.errors import InputError
    case = pipeline.prepare("examples/two-axle.toml", "half-round-6in", compile_c=False)
    with pytest.raises(InputError, match="0 km/h"):
        pipeline.run(case, 1.0)


def test_simulate_crosses_the_course_by_default_and_flags_a_shorter_run(capsys, tmp_path):
    """Without --t-end the run lasts until the rear has left the course's rough part, plus 1 s
    (the trap: 2.5 s on every course, 21 m of the pave's 243 m at 30 km/h); a shorter run says
    so on stderr and in course_covered_fraction."""
    from ridsim_sym import pipeline
    case = pipeline.prepare("m113a1-B", "half-round-6in", *LIGHT[1::2], speed_kmh=20.0)
    expected = (0.3048 + 2.337 + 2.527) / (20.0 / 3.6) + 1.0
    assert pipeline.crossing_time(case) == pytest.approx(expected, rel=1e-3)
    code, stdout, err = run_cli(capsys, "simulate", "m113a1-B", *LIGHT, "--speed", "20",
                                "--out", str(tmp_path / "r.h5"), "--json")
    summary = json.loads(stdout)
    assert code == 0 and summary["t_end_s"] == pytest.approx(expected, rel=1e-3)
    assert summary["metrics"]["course_covered_fraction"] == 1.0 and "covers" not in err
    code, stdout, err = run_cli(capsys, "simulate", "m113a1-B", *LIGHT, "--speed", "20",
                                "--t-end", "0.5", "--out", str(tmp_path / "r.h5"), "--json")
    covered = json.loads(stdout)["metrics"]["course_covered_fraction"]
    assert covered == pytest.approx(0.5 * (20.0 / 3.6) / (0.3048 + 2.337 + 2.527), rel=1e-3)
    assert "ridsim: warning: the run covers" in err


def test_a_run_past_any_survivable_peak_ends_as_implausible(monkeypatch, tmp_path):
    """Metrics no vehicle survives are a wrong input: the run ends with a SolveError (exit 1
    from the command line), kept with status implausible, never stored as ok."""
    from ridsim_sym import pipeline
    from ridsim_sym.errors import SolveError
    monkeypatch.setattr(pipeline, "IMPLAUSIBLE_PEAK_G", 0.05)
    case = pipeline.prepare("m113a1-B", "half-round-6in", *LIGHT[1::2], speed_kmh=14.3)
    with pytest.raises(SolveError, match="implausible|beyond") as failed:
        pipeline.run(case, 1.0)
    assert failed.value.partial.status == "implausible"


@pytest.mark.parametrize("argv", [
    ("nrmm", "m113a1-B", "--out", "{folder}/n.png"),
    ("nrmm", "m113a1-B", "--plot", "{folder}/n.png", "--out", "{folder}/n.png"),
    ("nrmm", "m113a1-B", "--out", "{folder}/n.csv"),
    ("validate", "--no-predictions", "--out", "{folder}/v.md"),
    ("simulate", "m113a1-B", "--out", "{folder}/r.json"),
], ids=["nrmm figure", "nrmm figure twice", "nrmm csv", "validate report", "simulate json"])
def test_an_archive_given_a_derived_outputs_name_is_refused_before_any_work(capsys, tmp_path,
                                                                            argv):
    """The data-loss paths: each of these exited 0 with the archive written and then replaced
    by the figure, the Markdown report or the CSV that takes its name beside it."""
    code, _, err = run_cli(capsys, *(a.format(folder=tmp_path) for a in argv))
    assert code == 2 and "must end in .h5 or .hdf5" in err and len(err.splitlines()) == 1
    assert not list(tmp_path.iterdir())                      # nothing written


def test_an_export_or_matrices_never_replace_an_archive(capsys, tmp_path):
    """`export a.h5 --netcdf a.h5` deleted a.h5; `--netcdf other.h5` and `linearize --out
    other.h5` silently replaced another archive. Now each is one line, the archives intact."""
    import shutil
    archive = tmp_path / "a.h5"
    assert run_cli(capsys, "simulate", "m113a1-B", *LIGHT, "--t-end", "0.3", "--out",
                   str(archive))[0] == 0
    other = tmp_path / "other.h5"
    shutil.copy(archive, other)
    before = archive.read_bytes(), other.read_bytes()
    for argv, fragment in ((("export", str(archive), "--netcdf", str(archive)),
                            "is the archive being exported"),
                           (("export", str(archive), "--netcdf", str(other)),
                            "is a ridsim archive"),
                           (("linearize", "m113a1-B", *LIGHT, "--out", str(other)),
                            "is a ridsim archive")):
        code, _, err = run_cli(capsys, *argv)
        assert code == 2 and fragment in err and len(err.splitlines()) == 1, err
    assert (archive.read_bytes(), other.read_bytes()) == before


def test_a_fifo_given_as_a_course_a_vehicle_or_an_archive_is_refused_not_waited_on(capsys,
                                                                                  tmp_path):
    """Opening a FIFO blocks until something writes to it: each of these hung for ever."""
    import os
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    for argv in (("simulate", "m113a1-B", *LIGHT, "--course", str(fifo), "--out",
                  str(tmp_path / "r.h5")),
                 ("modes", str(fifo)),
                 ("report", str(fifo)),
                 ("simulate", "m113a1-B", *LIGHT, "--out", str(fifo))):
        code, _, err = run_cli(capsys, *argv)
        assert code == 2 and "FIFO" in err and len(err.splitlines()) == 1, (argv, err)


@pytest.mark.parametrize("argv", [("simulate", "m113a1-B", "--course", "lete48", "--seed", "-1"),
                                  ("spectral", "m113a1-B", "--course", "lete48", "--seed", "x"),
                                  ("validate", "--bands", "--seed", "-1")])
def test_a_negative_or_broken_seed_is_one_line_before_any_work(capsys, argv):
    """Negative seeds were internal errors (numpy's generators refuse them), one of them after
    20 s of band runs."""
    code, _, err = run_cli(capsys, *argv)
    assert code == 2 and "a seed is a whole number >= 0" in err and len(err.splitlines()) == 1


def test_json_output_is_strict_json():
    """report --json printed Infinity and NaN, which no JSON reader takes: not-finite numbers
    are null (numpy scalars and arrays included)."""
    from ridsim_sym.cli import _json
    text = _json({"a": float("inf"), "b": [np.nan, 1.0], "c": np.float64(-np.inf),
                  "d": np.array([2.0, np.nan])})
    assert json.loads(text) == {"a": None, "b": [None, 1.0], "c": None, "d": [2.0, None]}
    assert "Infinity" not in text and "NaN" not in text


def test_modes_labels_undamped_frequencies_and_prints_the_damped_poles(capsys, monkeypatch):
    """`modes` printed undamped frequencies without damping ratios while `linearize` gave damped
    poles, and nothing said which was which."""
    monkeypatch.setenv("RIDSIM_COMPILE", "0")
    code, out, _ = run_cli(capsys, "modes", "examples/two-axle.toml")
    assert code == 0 and "undamped natural frequencies" in out and "zeta" in out
    assert "damped, oscillatory poles:" in out


def test_quiet_verbose_and_debug_are_in_every_help_and_verbose_tells_the_stages(capsys,
                                                                               tmp_path):
    """-q, -v and --debug appeared in no --help, and -v showed nothing."""
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    assert "-v/--verbose" in capsys.readouterr().out
    code, _, err = run_cli(capsys, "simulate", "m113a1-B", *LIGHT, "--t-end", "0.2", "-v",
                           "--out", str(tmp_path / "v.h5"))
    assert code == 0
    assert "static equilibrium: residual" in err and "right-hand sides" in err


def test_an_unknown_parameter_points_at_params_and_an_unknown_model_lists_the_files(capsys):
    code, _, err = run_cli(capsys, "simulate", "m113a1-B", *LIGHT, "--set", "I_hh=6000")
    assert code == 2 and "did you mean I_h?" in err and "ridsim params" in err
    code, _, err = run_cli(capsys, "modes", "m113a1-B", "--model", "IV")
    assert code == 2 and "there are I, II, III, III-midpoint, III-shocks-125" in err


def test_a_run_reports_wheels_off_the_ground_and_units_on_their_stops(capsys, tmp_path):
    """Wheel lift-off and stop contact were not reported (a truck's rear wheel was airborne
    for 0.43 s unsaid). The summary and the archive say each wheel's time off the ground and
    each unit's time on its stops with the largest stop force, in the unit's own unit (MODEL
    III's torsion bars: a moment)."""
    from ridsim_sym.io.archive import read_run
    out = tmp_path / "e.h5"
    code, stdout, _ = run_cli(capsys, "simulate", "m113a1-B", "--model", "III", "--speed",
                              "29.4", "--t-end", "1.8", "--out", str(out), "--json")
    summary = json.loads(stdout)
    events = summary["events"]
    assert code == 0 and any("off_ground_s" in e for e in events.values())
    stops = {name: e for name, e in events.items() if "on_stop_s" in e}
    assert stops and all(name.startswith("torsion") and e["largest_stop_force"] > 0
                         and e["unit"] == "N m" for name, e in stops.items())
    assert read_run(out, summary["run_id"])["attrs"]["events"] == events


def test_a_second_interrupt_during_the_clean_up_ends_the_process_at_once(tmp_path):
    """A second Ctrl-C to a sweep whose clean-up waited on its workers printed 'interrupted'
    and never exited (400 s and more). Here a command's clean-up hangs after the first SIGINT
    and receives a second: the process ends with 130 at once."""
    import signal
    import subprocess
    import time
    script = tmp_path / "hang.py"
    script.write_text(
        "import os, signal, sys, time\n"
        "import ridsim_sym.cli as cli\n"
        "def hang(args):\n"
        "    try:\n"
        "        print('ready', flush=True)\n"
        "        time.sleep(60)\n"
        "    finally:\n"
        "        time.sleep(60)\n"
        "cli.cmd_vehicles = hang\n"
        "sys.exit(cli.main(['vehicles']))\n")
    process = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    assert process.stdout.readline().strip() == "ready"
    process.send_signal(signal.SIGINT)              # the first: the clean-up starts, and hangs
    time.sleep(0.5)
    started = time.monotonic()
    process.send_signal(signal.SIGINT)              # the second
    code = process.wait(timeout=10)
    assert code == 130 and time.monotonic() - started < 5
    assert "interrupted again: ending now" in process.stderr.read()


@pytest.mark.parametrize("name, fragment", [
    ("random:1in:waviness=1_0", "is neither the seed"),
    ("random:1in:waviness=2:waviness=1", "given twice"),
    ("random:1in:length=300m:length=200m", "given twice"),
])
def test_a_parametric_course_with_a_repeated_key_or_a_1_0_number_is_refused(name, fragment):
    """Repeated keys were silently taken (the last won) and '1_0' was read as 10."""
    from ridsim_sym.components import course
    from ridsim_sym.errors import InputError
    with pytest.raises(InputError, match=fragment):
        course(name)


@pytest.mark.parametrize("name", ["run__1.csv", "a-.csv", "my  course.csv", "_x.csv"])
def test_course_files_named_as_users_name_them_run_on_the_vm(capsys, tmp_path, monkeypatch,
                                                             name):
    """On CasADi's VM such names were an internal error ('Function name is not valid': the
    course's name went into the graphs' function names with consecutive underscores)."""
    monkeypatch.setenv("RIDSIM_COMPILE", "0")
    x = np.linspace(0.0, 10.0, 21)
    (tmp_path / name).write_text("x,y\n" + "\n".join(f"{a:g},{0.05 * np.sin(a):g}" for a in x))
    code, _, err = run_cli(capsys, "simulate", "examples/two-axle.toml", "--course",
                           str(tmp_path / name), "--speed", "10", "--t-end", "0.3", "--out",
                           str(tmp_path / "r.h5"))
    assert code == 0, err


def test_a_set_out_of_range_is_refused_before_the_model_is_compiled(capsys, monkeypatch,
                                                                     tmp_path):
    """On a cold cache the refusal comes before the model's compile (no announcement, no model
    library: only the small contact kernels the assembly calls are built)."""
    from ridsim_sym import pipeline
    from ridsim_sym.core.compile import forget_loaded
    cold = tmp_path / "cold"
    monkeypatch.setenv("RIDSIM_CACHE", str(cold))
    monkeypatch.setattr(pipeline, "_VARIANTS", {})
    forget_loaded()
    code, _, err = run_cli(capsys, "simulate", "m113a1-B", "--set", "m_h=0",
                           "--out", str(tmp_path / "r.h5"))
    assert code == 2 and err.strip().splitlines() == [
        "ridsim: error: parameter m_h = 0 kg is outside its valid range [1, 1e+10]"]
    assert not list(cold.glob("ridsim_*.so"))          # the model's library was not built
