"""Two Ctrl-Cs to a real two-worker job (issue 39): a sweep, an NRMM job and a band study each
exit within 5 s of the second, leave their archive consistent, and resume to the result an
uninterrupted job gives (every case once; the same numbers, wall times aside)."""
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from ridsim_sym.io.archive import read_study
from test_study import STUDY, recorded_cases, study_file

pytestmark = pytest.mark.skipif(os.name != "posix", reason="POSIX signals")


def rows_of(path):
    return [{k: v for k, v in row.items() if k != "wall_s"} for row in read_study(path)["rows"]]


def interrupted_then_resumed(command, archive, env=None):
    """Run `command` (which writes `archive`), send SIGINT twice once a batch is recorded, check
    the exit, then run it again to the end; returns the seconds from the second SIGINT to the
    exit."""
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, env=env)
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.05)
        try:
            if archive.exists() and recorded_cases(archive):
                break
        except Exception:                  # between the copy and the rename: read again
            continue
    assert process.poll() is None, "the job ended before it could be interrupted"
    process.send_signal(signal.SIGINT)
    time.sleep(0.3)
    second = time.monotonic()
    process.send_signal(signal.SIGINT)
    code = process.wait(timeout=30)
    took = time.monotonic() - second
    # 130; or, when the second arrives as the interpreter's last teardown has given the signal
    # back to the system, ended by SIGINT itself (the shell's 130 too)
    assert code in (130, -signal.SIGINT), process.stderr.read()
    finished = subprocess.run(command, capture_output=True, text=True, timeout=600, env=env)
    assert finished.returncode == 0, finished.stderr
    return took


def test_a_sweep_on_two_workers_stops_at_the_second_ctrl_c_and_resumes_exactly(tmp_path):
    text = STUDY.replace("speed_kmh = [10.0, 20.0]", "speed_kmh = [8.0, 10.0, 12.0, 14.0]")
    text = text.replace("t_end = 1.5", "t_end = 4.0")
    path = study_file(tmp_path, text)
    command = [sys.executable, "-m", "ridsim_sym", "sweep", str(path), "--workers", "2",
               "--out", str(tmp_path / "{}.h5"), "-q"]
    reference = [c.replace("{}", "whole") for c in command]
    assert subprocess.run(reference, capture_output=True, timeout=600).returncode == 0
    cut = [c.replace("{}", "cut") for c in command]
    took = interrupted_then_resumed(cut, tmp_path / "cut.h5")
    assert took < 5.0
    assert rows_of(tmp_path / "cut.h5") == rows_of(tmp_path / "whole.h5")
    assert not list(tmp_path.glob(".cut.h5.*"))        # no scratch copy, no lock left


def test_an_nrmm_job_on_two_workers_stops_at_the_second_ctrl_c_and_resumes_exactly(tmp_path):
    from pathlib import Path
    vehicle = Path(__file__).resolve().parents[1] / "examples" / "two-axle.toml"
    command = [sys.executable, "-m", "ridsim_sym", "nrmm", str(vehicle), "--rms", "1,2",
               "--heights", "6,10", "--seeds", "2", "--workers", "2", "--out",
               str(tmp_path / "{}.h5"), "--json", "-q"]
    whole = subprocess.run([c.replace("{}", "whole") for c in command], capture_output=True,
                           text=True, timeout=600)
    assert whole.returncode == 0, whole.stderr
    cut = [c.replace("{}", "cut") for c in command]
    took = interrupted_then_resumed(cut, tmp_path / "cut.h5")
    assert took < 5.0
    again = subprocess.run(cut, capture_output=True, text=True, timeout=600)
    curves = lambda out: {k: json.loads(out)[k] for k in ("ride", "shock")}
    assert curves(again.stdout) == curves(whole.stdout)
    assert rows_of(tmp_path / "cut.h5") == rows_of(tmp_path / "whole.h5")


BANDS = """
import sys
from ridsim_sym import bands, validate
from ridsim_sym.cli import main

if __name__ == "__main__":       # the pool's workers import this file again: not the job
    vehicle = sys.argv[1]
    validate.run = lambda *a, **k: {"rows": [], "predictions": [], "model_ii_comparison": [],
                                    "archive": sys.argv[2], "report": sys.argv[2] + ".md"}
    validate.band_conditions = lambda: [{"vehicle": vehicle, "course": "triangle-bump",
                                         "speed_kmh": s, "t_end": 3.0, "label": f"bump {s:g}"}
                                        for s in (10.0, 15.0, 20.0, 25.0)]
    whole = bands.run_bands         # not the M113A1's frequencies, nor its model forms
    bands.run_bands = lambda *a, **k: whole(*a, **dict(k, frequency_sets=None,
                                                        forms=(("III", "point", None),)))
    sys.exit(main(["validate", "--bands", "--samples", "16", "--workers", "2", "--out",
                   sys.argv[2], "--json", "-q"]))
"""


def test_a_band_study_on_two_workers_stops_at_the_second_ctrl_c_and_resumes_exactly(tmp_path):
    """validate --bands over a small vehicle's conditions (validate's own tables stubbed)."""
    from test_bands import ESTIMATES
    from test_vehicle_files import SMALL
    vehicle = tmp_path / "small.toml"
    vehicle.write_text((SMALL.split("[[estimates]]")[0] + ESTIMATES).replace(
        "models.I]", "models.III]").replace("models.I.", "models.III.").replace('default_model = "I"', 'default_model = "III"'))
    script = tmp_path / "bands.py"
    script.write_text(BANDS)
    for name in ("whole", "cut"):
        (tmp_path / name).mkdir()
    whole = subprocess.run([sys.executable, str(script), str(vehicle),
                            str(tmp_path / "whole" / "v.h5")], capture_output=True, text=True,
                           timeout=600)
    assert whole.returncode == 0, whole.stderr
    cut = [sys.executable, str(script), str(vehicle), str(tmp_path / "cut" / "v.h5")]
    took = interrupted_then_resumed(cut, tmp_path / "cut" / "bands_small.h5")
    assert took < 5.0
    assert rows_of(tmp_path / "cut" / "bands_small.h5") == rows_of(
        tmp_path / "whole" / "bands_small.h5")
