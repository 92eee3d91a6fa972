"""Archives and exports a CF reader takes (issue 33): one units string per variable (the
per-coordinate units of q, qd, qdd as labelled coordinates), long names, Conventions, string
labels, named mode dimensions, and the run's provenance in xarray, netCDF and CSV.

No CF checker runs here: cfchecker and compliance-checker need the UDUNITS-2 C library, which
this machine lacks; these tests check the rules they would."""
import json
import re

import numpy as np
import pytest

from ridsim_sym.cli import main
from test_vehicle_files import SMALL

xarray = pytest.importorskip("xarray")
pytest.importorskip("h5netcdf")
UNIT = re.compile(r"^(1|[A-Za-z]+(\^-?[0-9.]+)?([ /][A-Za-z]+(\^-?[0-9.]+)?)*)$")


@pytest.fixture(scope="module")
def archive(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cf")
    vehicle = folder / "v.toml"
    vehicle.write_text(SMALL)
    path = folder / "runs.h5"
    assert main(["simulate", str(vehicle), "--course", "triangle-bump", "--speed", "20",
                 "--out", str(path), "-q"]) == 0
    return path


def check_cf(dataset):
    assert dataset.attrs["Conventions"] == "CF-1.10"
    for name, variable in {**dataset.data_vars, **dataset.coords}.items():
        for key, value in variable.attrs.items():
            assert isinstance(value, (str, int, float, np.integer, np.floating)), (name, key)
        assert "long_name" in variable.attrs, name
        if "units_by_coordinate" in variable.attrs:
            assert variable.attrs["units_by_coordinate"] in dataset.coords
            assert "units" not in variable.attrs
        elif variable.dtype.kind in "fi" and name not in ("coordinate",):
            assert UNIT.match(variable.attrs["units"]), (name, variable.attrs["units"])
    for name in ("q_units", "qd_units", "qdd_units"):
        assert all(UNIT.match(str(u)) for u in dataset[name].values)


def test_a_run_in_xarray_is_cf_with_its_provenance(archive):
    from ridsim_sym.io import read_result
    dataset = read_result(archive).to_xarray()
    check_cf(dataset)
    attrs = dataset.attrs
    assert attrs["source"].startswith("ridsim_sym ") and attrs["vehicle"] == "two-axle"
    assert attrs["speed_kmh"] == 20.0 and json.loads(attrs["course"])["name"] == "triangle-bump"
    assert "seat_peak_g" in json.loads(attrs["metrics"])
    assert len(json.loads(attrs["natural_frequencies_hz"])) == 4
    assert attrs["history"].startswith("ridsim simulate")
    assert list(dataset["coordinate"].values) == ["y_h", "theta_h", "y_w1", "y_w2"]
    assert list(dataset["q_units"].values) == ["m", "rad", "m", "m"]


def test_the_netcdf_export_opens_per_group_and_as_a_tree(archive, tmp_path):
    from ridsim_sym.io import list_runs
    netcdf = tmp_path / "runs.nc"
    assert main(["export", str(archive), "--netcdf", str(netcdf), "-q"]) == 0
    run = list_runs(archive)[0]
    check_cf(xarray.open_dataset(netcdf, group=run, engine="h5netcdf"))
    if hasattr(xarray, "open_datatree"):
        tree = xarray.open_datatree(netcdf, engine="h5netcdf")
        assert run in tree.children and "seat_acc_y" in tree[run].dataset


def test_the_archives_modes_open_with_named_dimensions(archive):
    from ridsim_sym.io import list_runs
    modes = xarray.open_dataset(archive, group=f"runs/{list_runs(archive)[0]}/modes",
                                engine="h5netcdf")
    assert not [d for d in modes.dims if str(d).startswith("phony_dim")], modes.dims
    assert modes["f_hz"].dims == ("mode",) and modes["damped_f_hz"].dims == ("pole",)
    assert modes["shapes"].dims[1] == "mode"


def test_the_csv_export_carries_the_provenance_above_its_columns(archive, tmp_path):
    assert main(["export", str(archive), "--csv", str(tmp_path / "csv"), "-q"]) == 0
    (path,) = (tmp_path / "csv").glob("*.csv")
    lines = path.read_text().splitlines()
    header = [line for line in lines if line.startswith("# ")]
    assert header[0].startswith("# source: ridsim_sym ")
    assert any(line.startswith("# vehicle: two-axle") for line in header)
    assert any(line.startswith("# speed_kmh: 20") for line in header)
    assert lines[len(header)].startswith("t,")
