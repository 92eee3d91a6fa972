"""Wheel-terrain contact models.

Point contact (thesis App. I, eqs I.1-I.3): a vertical spring and dashpot under the wheel centre.
Penetration delta = Y_p(X_w) - (Y_w - R_w); as a force element along delta its virtual work gives
the vertical force K delta + C delta' and the fore-aft component F_y tan(gamma) normal to the
local terrain, and delta' contains V tan(gamma) (eq I.3) because X_w moves with the hull. The
contact cannot pull: the force is max(0, .) and zero out of contact.
"""
from __future__ import annotations

import casadi as ca

from ..core import Model
from .terrain import Profile


class PointContactWheel:
    def __init__(self, model: Model, name: str, center, radius: float, stiffness: float,
                 damping: float, terrain: Profile):
        self.K = model.parameter(f"K_{name}", stiffness, "N/m", 0.0, 1e10,
                                 f"{name}: point-contact vertical stiffness")
        self.C = model.parameter(f"C_{name}", damping, "N s/m", 0.0, 1e8,
                                 f"{name}: point-contact damping")
        self.R = model.parameter(f"R_{name}", radius, "m", 0.01, 5.0, f"{name}: wheel radius")
        delta = terrain.height(center[0]) - (center[1] - self.R)              # eq I.2
        delta_dot = model.velocity(delta)                                     # eq I.3
        # delta = 0 counts as contact (zero force, stiffness K): the zero-force configuration has
        # every wheel just touching, and Newton needs the contact's stiffness there.
        in_contact = delta >= 0
        elastic = ca.if_else(in_contact, self.K * delta, 0)
        force = ca.if_else(in_contact, ca.fmax(self.K * delta + self.C * delta_dot, 0), 0)
        model.element(f"contact_{name}", delta, elastic, force - elastic,
                      energy=ca.if_else(in_contact, 0.5 * self.K * delta ** 2, 0))
        model.output(f"{name}_force", force, "N", f"{name}: net footprint force")
