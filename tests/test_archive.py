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
        assert archive.attrs["format_version"] == "2"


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


def _write_one(path, run_id):
    import numpy as np
    from ridsim_sym.io import write_run
    from ridsim_sym.solvers import Result
    r = Result(np.arange(200.0), np.ones((200, 3)), np.zeros((200, 3)), np.zeros((200, 3)),
               ["a", "b", "c"], {}, {})
    write_run(path, run_id, r)


def run_in_processes(target, arguments, timeout=180) -> list:
    """One spawned process per argument tuple, all started at once; their exit codes."""
    import multiprocessing
    context = multiprocessing.get_context("spawn")
    processes = [context.Process(target=target, args=args) for args in arguments]
    for process in processes:
        process.start()
    for process in processes:
        process.join(timeout)
    return [process.exitcode for process in processes]


def test_concurrent_writers_keep_every_run(tmp_path):
    """Six processes add a run to one archive at once: each takes its turn at the copy-modify-
    rename, so none is dropped (without the lock the last rename won)."""
    path = tmp_path / "shared.h5"
    assert run_in_processes(_write_one, [(str(path), f"run{k}") for k in range(6)], 120) == [0] * 6
    assert list_runs(path) == [f"run{k}" for k in range(6)]


def test_a_run_that_cannot_be_written_is_kept_beside_the_target(tmp_path, run):
    from ridsim_sym.errors import OutputError
    result, _ = run
    target = tmp_path / "notes.h5"
    target.write_text("not an archive")
    with pytest.raises(OutputError, match="what was computed is in") as raised:
        write_run(target, "precious", result)
    kept = str(raised.value).rsplit(" ", 1)[-1]
    assert os.path.dirname(kept) == str(tmp_path) and kept.endswith(".h5")
    np.testing.assert_array_equal(read_run(kept, "precious")["q"], result.q)
    assert target.read_text() == "not an archive"


def test_a_garbled_archive_is_named_as_damaged(tmp_path, run):
    from ridsim_sym.errors import InputError
    result, _ = run
    path = tmp_path / "d.h5"
    write_run(path, "r", result)
    with h5py.File(path, "r") as archive:
        dataset = archive["runs/r/q"]
        assert dataset.fletcher32
        chunk = dataset.id.get_chunk_info(0)
    data = bytearray(path.read_bytes())
    middle = chunk.byte_offset + chunk.size // 2
    data[middle:middle + 8] = bytes(255 - b for b in data[middle:middle + 8])
    path.write_bytes(bytes(data))
    with pytest.raises(InputError, match="is damaged"):
        read_run(path, "r")


def test_format_2_describes_every_data_set_and_records_where_it_came_from(tmp_path, run):
    """Units and a description on every data set, t the dimension scale of every series and
    coordinate_names of the coordinate axis, the static equilibrium, the provenance."""
    import dataclasses

    from ridsim_sym.io.archive import FORMAT_VERSION, safe_id
    result, modes = run
    result = dataclasses.replace(result, outputs={"sprung_acc": result.qdd[:, 0]}, described={
        **result.described, "sprung_acc": ("m/s^2", "sprung mass acceleration")})
    path = tmp_path / "v2.h5"
    run_id = write_run(path, "examples/two axle.toml_run", result, modes=modes,
                       q_static=result.q[0])
    assert run_id == "examples_two_axle.toml_run" and safe_id("../../x") == "x"
    with h5py.File(path) as archive:
        assert archive.attrs["format_version"] == FORMAT_VERSION == "2"
        assert {"versions", "git_describe", "command", "created"} <= set(archive.attrs)
        group = archive["runs"][run_id]
        described = []
        group.visititems(lambda name, obj: described.append(name)
                         if isinstance(obj, h5py.Dataset) and not
                         {"units", "description"} <= set(obj.attrs) else None)
        assert described == []
        assert list(group["q"].attrs["units"]) == ["m", "m"]
        assert group["qdd"].attrs["units"][0] == "m/s^2"
        assert group["outputs"]["sprung_acc"].attrs["units"] == "m/s^2"
        assert group["t"].is_scale and group["q"].dims[0][0] == group["t"]
        assert group["q"].dims[1][0] == group["coordinate_names"]
        for dataset in group["outputs"].values():
            assert dataset.dims[0][0] == group["t"]
        np.testing.assert_array_equal(group["q_static"][()], result.q[0])
    back = read_run(path, run_id)                                    # the reader is unchanged
    np.testing.assert_array_equal(back["q"], result.q)


def test_a_run_opens_in_xarray_with_named_dimensions_and_units(tmp_path, run):
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    result, _ = run
    path = tmp_path / "x.h5"
    run_id = write_run(path, "r", result)
    dataset = xr.open_dataset(path, group=f"runs/{run_id}", engine="h5netcdf")
    assert dataset["q"].dims == ("t", "coordinate_names") and dataset.sizes["t"] == result.t.size
    np.testing.assert_array_equal(dataset["q"].values, result.q)
    outputs = xr.open_dataset(path, group=f"runs/{run_id}/outputs", engine="h5netcdf")
    assert all(outputs[name].dims == ("t",) for name in outputs.data_vars)


def test_a_run_as_a_dataframe_an_xarray_dataset_and_exported_files(tmp_path, run, capsys,
                                                                  monkeypatch):
    import csv
    import sys

    from ridsim_sym.cli import main
    from ridsim_sym.errors import InputError
    from ridsim_sym.io import open_run, read_result
    pytest.importorskip("xarray")
    result, _ = run
    path = tmp_path / "e.h5"
    run_id = write_run(path, "r", result)
    back = read_result(path, run_id)
    frame = back.to_dataframe()
    np.testing.assert_array_equal(frame["y_s"].to_numpy(), result.q[:, 0])
    np.testing.assert_array_equal(frame.index.to_numpy(), result.t)
    assert frame.attrs["units"]["y_u_dd"] == "m/s^2"
    dataset = open_run(path, run_id)
    assert dataset["qd"].dims == ("t", "coordinate") and list(dataset["qd_units"].values) == [
        "m/s", "m/s"]
    assert main(["export", str(path), "--csv", str(tmp_path / "csv")]) == 0
    with open(tmp_path / "csv" / f"{run_id}.csv") as handle:
        rows = list(csv.reader(line for line in handle if not line.startswith("#")))
    assert rows[0][:3] == ["t", "y_s", "y_u"] and rows[1][:3] == ["s", "m", "m"]
    assert len(rows) == 2 + result.t.size and float(rows[-1][1]) == pytest.approx(result.q[-1, 0])
    netcdf = tmp_path / "e.nc"
    assert main(["export", str(path), "--netcdf", str(netcdf), "--run", run_id]) == 0
    import xarray
    np.testing.assert_array_equal(xarray.open_dataset(netcdf, group=run_id,
                                                      engine="h5netcdf")["q"].values, result.q)
    assert main(["export", str(path), "--csv", str(tmp_path / "c2"), "--run", "nope"]) == 2
    capsys.readouterr()
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(InputError, match=r"pip install 'ridsim_sym\[xarray\]'"):
        back.to_dataframe()


def test_parameters_form_a_table_with_units_defaults_and_ranges(tmp_path, run):
    """Issue 16: every parameter with its value, unit, default, range and meaning, read back as
    rows, into a Result, and in xarray as a table indexed by name."""
    from ridsim_sym.io import read_parameter_table, read_result
    result, _ = run
    path = tmp_path / "p.h5"
    run_id = write_run(path, "r", result)
    rows = read_parameter_table(path, run_id)
    assert [r["name"] for r in rows] == list(result.parameters)
    for row in rows:
        info = result.parameter_info[row["name"]]
        assert row["value"] == result.parameters[row["name"]]
        assert (row["unit"], row["default"], row["lower"], row["upper"], row["description"]) == (
            info["unit"], info["default"], info["lower"], info["upper"], info["description"])
    assert read_result(path, run_id).parameter_info == result.parameter_info
    assert any(r["unit"] == "N/m" for r in rows)              # the quarter car's spring rate
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    table = xr.open_dataset(path, group=f"runs/{run_id}/parameter_table", engine="h5netcdf")
    first = rows[0]["name"]
    assert table["value"].sel(name=first).item() == result.parameters[first]
