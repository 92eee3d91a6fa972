"""The plain record of one run, as the integrator produces it and the archive reads it back: the
series and their units, with the flat, pandas and xarray views. It lives in `io` so that reading
an archive needs no solver; solvers.Result builds on it (and adds the figure)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..core.parameters import unknown_name_message
from ..errors import InputError


@dataclass
class RunResult:
    """A run: time grid, coordinates, velocities, accelerations and named outputs, with what
    the archive records of it (units, descriptions, parameters, solver statistics, status)."""

    t: np.ndarray
    q: np.ndarray                    # (len(t), n)
    qd: np.ndarray
    qdd: np.ndarray
    coordinate_names: list[str]
    outputs: dict[str, np.ndarray]
    parameters: dict[str, float]
    stats: dict = field(default_factory=dict)
    wall_s: float = 0.0
    status: str = "ok"
    message: str = ""
    # name -> (unit, description) of every coordinate and output: what the archive records
    described: dict = field(default_factory=dict)
    # name -> {unit, default, lower, upper, description} of every parameter (its value is in
    # `parameters`): the archive's parameter table
    parameter_info: dict = field(default_factory=dict)
    # where the run comes from (library and versions, command, vehicle, course, speed, solver,
    # metrics, modes): what io.read_result finds in the archive, for the exports to carry
    provenance: dict = field(default_factory=dict)

    # the series by coordinate: (attribute, unit suffix on the coordinate's unit, description)
    SERIES = (("q", "", "generalised coordinates"), ("qd", "/s", "velocities"),
              ("qdd", "/s^2", "accelerations"))

    def columns(self) -> dict:
        """{name: (values, unit)}: t, every coordinate, its velocity (`_d`) and acceleration
        (`_dd`), every output, in that order (the flat view a table or a CSV wants)."""
        unit = lambda name: self.described.get(name, ("-", ""))[0]
        table = {"t": (self.t, "s")}
        for k, name in enumerate(self.coordinate_names):
            table[name] = (self.q[:, k], unit(name))
        for suffix, array, rate in (("_d", self.qd, "/s"), ("_dd", self.qdd, "/s^2")):
            for k, name in enumerate(self.coordinate_names):
                table[name + suffix] = (array[:, k], unit(name) + rate)
        for name, values in self.outputs.items():
            table[name] = (values, unit(name))
        return table

    def to_dataframe(self):
        """A pandas DataFrame indexed by t (s), one column per coordinate, velocity,
        acceleration and output; the units in `.attrs["units"]` (the xarray extra)."""
        pandas = _optional("pandas")
        table = self.columns()
        frame = pandas.DataFrame({k: v for k, (v, _) in table.items() if k != "t"},
                                 index=pandas.Index(self.t, name="t"))
        frame.attrs["units"] = {k: u for k, (_, u) in table.items()}
        return frame

    def to_xarray(self):
        """An xarray Dataset following the CF conventions (CF-1.10; the xarray extra): every
        output on t with one `units` string (UDUNITS' spelling: "1" for dimensionless) and its
        `long_name`; q, qd, qdd on (t, coordinate), whose units differ by column, with those
        units in the labelled coordinates q_units, qd_units, qdd_units; string labels; the
        run's provenance as global attributes (dicts and lists as JSON)."""
        import json
        xarray = _optional("xarray")
        names = [str(n) for n in self.coordinate_names]
        units = [self.described.get(n, ("-", ""))[0] for n in names]
        coords = {"t": ("t", self.t, {"units": "s", "long_name": "time from the start of the run",
                                      "axis": "T"}),
                  "coordinate": ("coordinate", names,
                                 {"long_name": "generalised coordinate (thesis symbol)"})}
        data = {}
        for name, rate, text in self.SERIES:
            coords[f"{name}_units"] = ("coordinate", [cf_units(f"{u}{rate}") for u in units],
                                       {"long_name": f"units of {name}, by coordinate"})
            data[name] = (("t", "coordinate"), getattr(self, name),
                          {"long_name": text, "units_by_coordinate": f"{name}_units"})
        for name, values in self.outputs.items():
            unit, text = self.described.get(name, ("-", ""))
            data[name] = (("t",), values, {"units": cf_units(unit), "long_name": text or name})
        attrs = {"Conventions": "CF-1.10", "title": "ridsim_sym run",
                 "status": self.status, "message": self.message}
        for key, value in self.provenance.items():
            attrs[key] = value if isinstance(value, (str, int, float)) else json.dumps(value)
        return xarray.Dataset(data, coords=coords, attrs=attrs)

    def __getitem__(self, name) -> np.ndarray:
        """A coordinate (`y_h`), its velocity (`y_h_d`) or acceleration (`y_h_dd`), or an output."""
        if name in self.outputs:
            return self.outputs[name]
        for suffix, array in (("_dd", self.qdd), ("_d", self.qd), ("", self.q)):
            base = name[: len(name) - len(suffix)] if suffix else name
            if name.endswith(suffix) and base in self.coordinate_names:
                return array[:, self.coordinate_names.index(base)]
        known = list(self.outputs) + self.coordinate_names
        raise KeyError(unknown_name_message("output or coordinate", name, known))


def _optional(module: str):
    """An optional dependency of the table views, or one clear line saying how to get it."""
    import importlib
    try:
        return importlib.import_module(module)
    except ImportError:
        raise InputError(f"this needs {module}: pip install 'ridsim_sym[xarray]'") from None


def cf_units(unit: str) -> str:
    """A unit as UDUNITS (and so CF) spells it: "1" for a dimensionless "-"."""
    return "1" if unit in ("-", "") else unit
