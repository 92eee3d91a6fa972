"""Named model parameters collected into one symbolic vector p.

Every numeric constant a study may vary is a CasADi symbol with a default, a unit and a valid
range. The compiled model takes p as an input, so a new value never recompiles.
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from ..errors import InputError


@dataclass(frozen=True)
class Parameter:
    name: str
    default: float
    unit: str
    lower: float
    upper: float
    doc: str
    symbol: ca.SX

    def check(self, value: float) -> float:
        value = float(value)
        if not math.isfinite(value):
            raise InputError(f"parameter {self.name}: value {value} is not finite")
        if not self.lower <= value <= self.upper:
            raise InputError(f"parameter {self.name} = {value:g} {self.unit} is outside its "
                             f"valid range [{self.lower:g}, {self.upper:g}]")
        return value


class ParameterSet:
    """An ordered set of parameters; its order fixes the layout of the vector p."""

    def __init__(self):
        self._items: dict[str, Parameter] = {}

    def add(self, name, default, unit="-", lower=-math.inf, upper=math.inf, doc="") -> ca.SX:
        if name in self._items:
            raise ValueError(f"parameter {name!r} declared twice")
        parameter = Parameter(name, float(default), unit, float(lower), float(upper), doc,
                              ca.SX.sym(name))
        parameter.check(default)
        self._items[name] = parameter
        return parameter.symbol

    def scale_default(self, name, factor):
        """The parameter's default times `factor` (a calibration's scale), range-checked."""
        parameter = self[name]
        self._items[name] = replace(parameter, default=parameter.check(parameter.default
                                                                       * factor))

    def set_default(self, name, value):
        """The parameter's default replaced by `value` (a design's), range-checked."""
        parameter = self[name]
        self._items[name] = replace(parameter, default=parameter.check(value))

    def __getitem__(self, name) -> Parameter:
        try:
            return self._items[name]
        except KeyError:
            raise InputError(unknown_name_message("parameter", name, self._items)) from None

    def __contains__(self, name):
        return name in self._items

    def __iter__(self):
        return iter(self._items.values())

    def __len__(self):
        return len(self._items)

    @property
    def names(self) -> list[str]:
        return list(self._items)

    @property
    def symbols(self) -> ca.SX:
        return ca.vertcat(*[p.symbol for p in self._items.values()]) if self._items \
            else ca.SX(0, 1)

    def values(self, overrides: dict[str, float] | None = None) -> np.ndarray:
        """The numeric vector p: defaults, replaced by `overrides` (checked against ranges)."""
        overrides = dict(overrides or {})
        for name in overrides:
            self[name]  # raises with a suggestion on a typo
        return np.array([p.check(overrides.get(p.name, p.default)) for p in self._items.values()])

    def as_dict(self, vector) -> dict[str, float]:
        return {name: float(v) for name, v in zip(self._items, np.asarray(vector).ravel())}


# Where a name of each kind can be looked up, for the one-line message
WHERE_LISTED = {"parameter": "`ridsim params VEHICLE` lists them"}
LIST_ALL_UP_TO = 12    # a short list of names (a file's models, its units) is given whole
LISTED_WHOLE = ("model", "unit", "run")


def unknown_name_message(kind: str, name: str, known) -> str:
    """'unknown parameter K_x (did you mean K_s?; `ridsim params VEHICLE` lists them)': one
    line for a user's typo; a short list of names is given whole ('unknown model IV (did
    you mean I?; the file has I, II, III)')."""
    known = list(known)
    close = difflib.get_close_matches(str(name), known, n=3)
    notes = [f"did you mean {', '.join(close)}?"] if close else []
    if kind in WHERE_LISTED:
        notes.append(WHERE_LISTED[kind])
    elif kind in LISTED_WHOLE and 0 < len(known) <= LIST_ALL_UP_TO:
        notes.append(f"there are {', '.join(map(str, known))}")
    return f"unknown {kind} {name!r}" + (f" ({'; '.join(notes)})" if notes else "")
