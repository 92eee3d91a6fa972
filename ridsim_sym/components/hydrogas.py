"""Hydrogas suspension unit (thesis sec 5.5, Figs 5.40-5.42).

Gas spring: a nitrogen charge of volume V compressed polytropically by a piston of area A,
    F_gas(x) = F_s (V_s / (V_s - A (x - x_s)))^n ,  n = 1.0 (isothermal) ... 1.4 (adiabatic),
where x is the unit's compression from the zero-force configuration, x_s its static compression
and F_s its static force; so the curve passes through the static point (eqs 5.52-5.53) and
stiffens progressively towards the bump stop. Damping: orifice flow, F = c_o v |v| plus a bleed
c_b v. Stiff rubber stops at the ends of the piston travel (stroke measured from static).
The figures' curves are not in the text: A, V_s and the damping are named estimates that the
vehicle layer sizes (static rate equal to the torsion bar it replaces, by default).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .forces import bump_stop

MIN_VOLUME_FRACTION = 0.05     # the volume never falls below 5 % of static: finite force always


@dataclass
class HydrogasLaw:
    static_force: float          # N, eq 5.52
    static_compression: float    # m, eq 5.53
    area: float                  # m^2, piston area
    static_volume: float         # m^3, gas volume at static
    n: float = 1.0               # polytropic exponent
    orifice: float = 2.0e4       # N s^2/m^2
    bleed: float = 2.0e3         # N s/m
    jounce_stroke: float = 0.09  # m of compression from static to the stop
    rebound_stroke: float = 0.09 # m of extension from static to the stop
    stop_rate: float = 5.0e6     # N/m

    def gas_force(self, x, F_s, x_s, A, V_s, n):
        volume = ca.fmax(V_s - A * (x - x_s), MIN_VOLUME_FRACTION * V_s)
        return F_s * (V_s / volume) ** n

    def declare(self, model, prefix, deflection, unit="m", doc="hydrogas unit"):
        p = lambda name, value, u, lo, hi, d: model.parameter(f"{prefix}_{name}", value, u, lo,
                                                             hi, f"{doc}: {d}")
        F_s = p("static_force", self.static_force, "N", 0.0, 1e7, "static force (eq 5.52)")
        x_s = p("static_compression", self.static_compression, "m", -1.0, 1.0,
                "static compression (eq 5.53)")
        A = p("area", self.area, "m^2", 1e-5, 1.0, "piston area")
        V_s = p("static_volume", self.static_volume, "m^3", 1e-7, 1.0, "gas volume at static")
        n = p("n", self.n, "-", 1.0, 1.4, "polytropic exponent")
        c_o = p("orifice", self.orifice, "N s^2/m^2", 0.0, 1e8, "orifice damping coefficient")
        c_b = p("bleed", self.bleed, "N s/m", 0.0, 1e7, "bleed damping")
        jounce = p("jounce_stroke", self.jounce_stroke, "m", 0.0, 1.0, "compression to stop")
        rebound = p("rebound_stroke", self.rebound_stroke, "m", 0.0, 1.0, "extension to stop")
        k_stop = p("stop_rate", self.stop_rate, "N/m", 0.0, 1e10, "bump stop rate")
        x = deflection
        v = model.velocity(x)
        elastic = (self.gas_force(x, F_s, x_s, A, V_s, n)
                   + bump_stop(x - x_s, jounce, k_stop) - bump_stop(x_s - x, rebound, k_stop))
        damping = c_o * v * ca.fabs(v) + c_b * v
        model.element(prefix, x, elastic, damping)
        model.output(f"{prefix}_deflection", x, "m", f"{doc}: compression")
        model.output(f"{prefix}_force", elastic + damping, "N", f"{doc}: force")
