"""HDF5 archive: round trip of a run with its modes, and survival of an interrupted write."""
import os
import signal
import subprocess
import sys
import textwrap

import h5py
import numpy as np
import pytest

from ridsim_sym.io import list_runs, read_run, write_run
from ridsim_sym.solvers import build, natural_modes, simulate, static_equilibrium
from models import quarter_car


@pytest.fixture(scope="module")
def run():
    model = build(quarter_car())
    p = model.p()
    settled = static_equilibrium(model, p)
    modes = natural_modes(model, p, settled.q)
    result = simulate(model, p, settled.q + [0.01, 0.0], 1.0)
    return result, modes


def test_round_trip_of_a_run_and_its_modes(tmp_path, run):
    result, modes = run
    path = tmp_path / "a.h5"
    spec = {"vehicle": "quarter", "nested": {"k": [1, 2]}}
    run_id = write_run(path, "r1", result, spec, {"seat_rms_g": 0.1, "vdv": None}, modes)
    back = read_run(path, run_id)
    for name in ("t", "q", "qd", "qdd"):
        np.testing.assert_array_equal(back[name], getattr(result, name))
    assert back["coordinate_names"] == result.coordinate_names
    assert back["attrs"]["vehicle_spec"] == spec
    assert back["attrs"]["parameters"] == result.parameters
    assert back["metrics"]["seat_rms_g"] == 0.1 and np.isnan(back["metrics"]["vdv"])
    np.testing.assert_array_equal(back["modes"]["f_hz"], modes.f_hz)
    np.testing.assert_array_equal(back["modes"]["shapes"], modes.shapes)
    assert back["modes"]["dominant"] == modes.dominant
    assert write_run(path, "r1", result) == "r1-2"            # never overwrites a run
    assert list_runs(path) == ["r1", "r1-2"]
    with h5py.File(path) as archive:
        assert archive.attrs["format_version"] == "1"


def test_exception_during_a_write_leaves_the_archive_as_it_was(tmp_path, run, monkeypatch):
    result, _ = run
    path = tmp_path / "b.h5"
    write_run(path, "kept", result)
    before = path.read_bytes()

    def broken(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(h5py.Group, "create_dataset", broken)
    with pytest.raises(KeyboardInterrupt):
        write_run(path, "lost", result)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert list_runs(path) == ["kept"]
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]


def test_archive_reads_after_a_process_is_killed_mid_write(tmp_path, run):
    result, _ = run
    path = tmp_path / "c.h5"
    write_run(path, "kept", result)
    script = textwrap.dedent(f"""
        import os, signal, h5py, numpy as np
        from ridsim_sym.io import write_run
        from ridsim_sym.solvers import Result
        calls = {{"n": 0}}
        original = h5py.Group.create_dataset
        def dying(self, *a, **k):
            calls["n"] += 1
            if calls["n"] == 3:
                os.kill(os.getpid(), signal.SIGKILL)
            return original(self, *a, **k)
        h5py.Group.create_dataset = dying
        r = Result(np.arange(3.0), np.zeros((3, 1)), np.zeros((3, 1)), np.zeros((3, 1)), ["x"],
                   {{}}, {{}})
        write_run({str(path)!r}, "killed", r)
    """)
    child = subprocess.run([sys.executable, "-c", script], capture_output=True)
    assert child.returncode == -signal.SIGKILL
    assert list_runs(path) == ["kept"]
    np.testing.assert_array_equal(read_run(path, "kept")["q"], result.q)
