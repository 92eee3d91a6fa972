"""Force laws shared by every suspension component.

Each law is a symbolic expression of a deflection (or rate) and named parameters, so studies
can scale a table or change a gain without recompiling.

* `Table`: a look-up table (force against deflection or velocity), linear interpolation. Beyond
  its ends the table is **extrapolated linearly with its end segments' slopes** (CasADi's linear
  interpolant does so), or clamped to its end values with `beyond="clamp"`; asymmetric tables
  (different compression and extension branches) are simply tables whose x spans both signs.
* `bump_stop`: one-sided linear stop beyond a clearance (thesis eq 5.32, II.34).
* `smooth_friction`: Coulomb friction F0 sign(v), smoothed as F0 tanh(v / v_s) so the force is
  continuous and differentiable (the integrator's Newton iteration needs a Jacobian); v_s is a
  named parameter (default 0.01 m/s or rad/s): below it the element behaves as a stiff viscous
  damper of rate F0 / v_s.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import InputError


@dataclass
class Table:
    name: str
    x: np.ndarray
    y: np.ndarray
    beyond: str = "extrapolate"      # or "clamp"
    source: str = ""                 # where the numbers came from (estimates say so)

    def __post_init__(self):
        self.x, self.y = validated_points(f"table {self.name}", self.x, self.y)
        if self.beyond not in ("extrapolate", "clamp"):
            raise InputError(f"table {self.name}: beyond must be 'extrapolate' or 'clamp'")
        self._function = ca.interpolant(f"table_{identifier(self.name)}", "linear",
                                        [self.x], self.y)

    def __call__(self, x):
        if self.beyond == "clamp":
            x = ca.fmin(ca.fmax(x, self.x[0]), self.x[-1])
        return self._function(x)

    def spec(self):
        return {"name": self.name, "x": self.x.tolist(), "y": self.y.tolist(),
                "beyond": self.beyond, "source": self.source}


def validated_points(label, x, y):
    """(x, y) as float arrays: at least two, equal counts, finite, x strictly increasing."""
    x, y = np.asarray(x, dtype=float).ravel(), np.asarray(y, dtype=float).ravel()
    if x.size < 2 or x.size != y.size:
        raise InputError(f"{label}: needs at least two (x, y) points of equal count")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise InputError(f"{label}: non-finite values")
    if np.any(np.diff(x) <= 0):
        bad = int(np.argmax(np.diff(x) <= 0)) + 1
        raise InputError(f"{label}: x must increase strictly (point {bad + 1}: x = {x[bad]:g})")
    return x, y


def bump_stop(deflection, clearance, rate):
    """Force of a linear stop engaged when `deflection` exceeds `clearance` (0 before)."""
    return rate * ca.fmax(deflection - clearance, 0)


def smooth_friction(rate, level, smoothing):
    """Coulomb friction of magnitude `level`, smoothed by tanh over `smoothing` (see module doc)."""
    return level * ca.tanh(rate / smoothing)


def identifier(name: str) -> str:
    """`name` as a part of a CasADi Function name (and a C identifier): letters and digits
    with single underscores between them, none at either end (CasADi refuses consecutive
    underscores: a course file 'run__1.csv' or 'a-.csv' failed on the VM with 'Function name
    is not valid'); 'name' for one with no letter or digit. Tables and courses share it."""
    words = "".join(ch if ch.isascii() and ch.isalnum() else " " for ch in name).split()
    return "_".join(words) or "name"
