"""Wheel stations. MODEL I independent station (thesis eqs 2.1-2.10): the road wheel assembly
moves vertically relative to the hull, following it fore and aft; a suspension spring and damper
act on the relative displacement r = y_w - y_h - a sin(theta_h) (eq 2.7)."""
from __future__ import annotations

import casadi as ca

from ..core import Frame
from .hull import Hull


class VerticalStation:
    """Station i: wheel centre at (X_cg + a cos(th) - b_w sin(th), Y_w0 + y_w), eq 2.94."""

    def __init__(self, hull: Hull, index: int, a: float, wheel_y0: float, wheel_mass: float,
                 spring_rate: float, damping: float):
        model = hull.model
        i = index
        self.index = i
        self.m_w = model.parameter(f"m_w{i}", wheel_mass, "kg", 0.0, 1e5,
                                   f"road wheel assembly mass, station {i}")
        self.k_s = model.parameter(f"k_s{i}", spring_rate, "N/m", 0.0, 1e9,
                                   f"suspension spring rate, station {i}")
        self.c_s = model.parameter(f"c_s{i}", damping, "N s/m", 0.0, 1e7,
                                   f"suspension damping, station {i}")
        self.coordinate = model.coordinate(f"y_w{i}", "m", f"station {i}",
                                           f"road wheel {i} vertical displacement")
        b_w = wheel_y0 - hull.y_cg0            # wheel centre below the c.g. (zero-force)
        x_wheel = hull.point(a, b_w)[0]
        self.center = ca.vertcat(x_wheel, wheel_y0 + self.coordinate.q)
        model.body(f"wheel{i}", self.m_w, 0.0, Frame(self.center, 0))
        r = self.coordinate.q - hull.bounce.q - a * ca.sin(hull.pitch.q)      # eq 2.7
        r_dot = model.velocity(r)                                             # eq 2.8
        model.element(f"suspension{i}", r, self.k_s * r, self.c_s * r_dot,
                      energy=0.5 * self.k_s * r ** 2)
        model.output(f"suspension_deflection{i}", r, "m", f"suspension {i} compression")
