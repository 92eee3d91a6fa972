"""Hydrogas suspension unit (thesis sec 5.5, Figs 5.40-5.42).

Gas spring: a nitrogen charge compressed polytropically by the piston,
    F_gas(x) = F_s (h / (h - (x - x_s)))^n ,   h = n F_s / k_s ,
where x is the unit's compression from the zero-force configuration, x_s its static compression,
F_s its static force and k_s its rate at static; h is the height of the gas column (volume over
piston area) at static, which is all of the piston and charge that the force depends on. So the
curve passes through the static point (eqs 5.52-5.53), has the static rate k_s, and stiffens
progressively as the piston nears the jounce stop ("the spring force increases rapidly as the
bump stop is approached", Fig 5.41 text); n = 1.0 (isothermal), as the thesis takes it.
Damping: a force-velocity table (Fig 5.42 is a figure only; the vehicle file names its estimate).
Stops: stiff rubber stops at the ends of the piston travel, the jounce one `jounce_stroke` beyond
static, the rebound one at `rebound_limit` of compression (0: the zero-force length).

F_s, x_s and k_s are set by the static solution from the torsion bar the unit replaces
(TrailingArmStation; the references of vehicles.layout): eq 5.52's static force is the torsion
bar's static moment over the unit's lever, eq 5.53's static compression the unit's shortening
from the zero-force to the static arm angle (exactly, where the thesis takes the small-angle
form), and k_s = rate_ratio x the bar's rate seen at the unit.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .forces import Table, bump_stop

MIN_GAS_FRACTION = 0.05     # the gas column never falls below 5 % of static: finite force always


@dataclass
class HydrogasLaw:
    damper: Table | None = None
    rate_ratio: float = 1.0      # static rate over the rate of the torsion bar it replaces
    n: float = 1.0               # polytropic exponent
    jounce_stroke: float = 0.09  # m of compression from static to the jounce stop
    rebound_limit: float = 0.0   # m of compression at which the rebound stop engages
    stop_rate: float = 5.0e6     # N/m
    # set by the static solution (references); these values only keep the force finite before
    static_force: float = 1.0e4      # N, eq 5.52
    static_compression: float = 0.0  # m, eq 5.53
    equivalent_rate: float = 2.0e5   # N/m, rate of the replaced torsion bar at the unit

    @staticmethod
    def gas_force(x, F_s, x_s, k_s, n):
        height = n * F_s / k_s
        gas = ca.fmax(height - (x - x_s), MIN_GAS_FRACTION * height)
        return F_s * (height / gas) ** n

    def declare(self, model, prefix, deflection, unit="m", doc="hydrogas unit", gain=1.0,
                ends=None):
        """Declare the unit's force on `deflection` (its compression), times `gain`. (`ends`,
        which a UnitLaw's semi-active damper senses, has no use here: no hydrogas valve is
        controlled.)"""
        def p(name, value, u, lo, hi, d):
            return model.parameter(f"{prefix}_{name}", value, u, lo, hi, f"{doc}: {d}")
        F_s = p("static_force", self.static_force, "N", 1.0, 1e7, "static force (eq 5.52)")
        x_s = p("static_compression", self.static_compression, "m", -1.0, 1.0,
                "static compression (eq 5.53)")
        k_eq = p("equivalent_rate", self.equivalent_rate, "N/m", 1.0, 1e9,
                 "rate of the replaced torsion bar seen at the unit")
        ratio = p("rate_ratio", self.rate_ratio, "-", 0.01, 100.0, "static rate / equivalent_rate")
        n = p("n", self.n, "-", 1.0, 1.4, "polytropic exponent")
        jounce = p("jounce_stroke", self.jounce_stroke, "m", 0.0, 1.0, "compression from static "
                   "to the jounce stop")
        rebound = p("rebound_limit", self.rebound_limit, "m", -1.0, 1.0,
                    "compression at which the rebound stop engages")
        k_stop = p("stop_rate", self.stop_rate, "N/m", 0.0, 1e10, "stop rate")
        x = deflection
        v = model.velocity(x)
        elastic = (self.gas_force(x, F_s, x_s, ratio * k_eq, n)
                   + bump_stop(x - x_s, jounce, k_stop) - bump_stop(-x, -rebound, k_stop))
        damping = 0
        if self.damper is not None:
            scale = p("damper_scale", 1.0, "-", 0.0, 100.0, f"scale of damper table "
                      f"{self.damper.name}")
            damping = scale * self.damper(v)
        model.element(prefix, x, gain * elastic, gain * damping)
        model.output(f"{prefix}_deflection", x, "m", f"{doc}: compression")
        model.output(f"{prefix}_force", gain * (elastic + damping), "N", f"{doc}: force")
        return elastic
