"""Lagrange assembly: from energies and virtual work to M(t,q,p) qdd = F(t,q,qd,p).

    M = d2T/dqd2,   F = Q + dT/dq - dU/dq - (d2T/dqd dq) qd - d2T/dqd dt

The last term is non-zero for rheonomic coordinates (the hull moves forward at constant speed, so
body positions depend on t explicitly). The equations are exported as CasADi Functions with a
fixed signature; `compile` turns them into C.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .model import Model


@dataclass
class Equations:
    """The assembled, still symbolic, equations of one model."""

    model: Model
    M: ca.SX
    F: ca.SX
    Q: ca.SX
    energy: ca.SX

    @property
    def q(self):
        return self.model.q

    @property
    def qd(self):
        return self.model.qd

    @property
    def qdd(self):
        return self.model.qdd

    @property
    def t(self):
        return self.model.time

    @property
    def p(self):
        return self.model.parameters.symbols

    @property
    def coordinate_names(self) -> list[str]:
        return self.model.coordinate_names

    @property
    def output_names(self) -> list[str]:
        return list(self.model.outputs)

    # -- the functions the solvers use (all share the inputs t, q, qd, qdd, p) ---------------
    def dae_function(self) -> ca.Function:
        """Semi-explicit index-1 DAE for IDAS: x = [q; qd], z = qdd, p_dae = [p; t_offset].

        The integrator runs on a local clock; t_offset shifts it so one integrator object serves
        every segment of a run (segments keep what was computed when a later one fails).
        """
        t_local, t_offset = ca.SX.sym("t_local"), ca.SX.sym("t_offset")
        x = ca.vertcat(self.q, self.qd)
        residual = ca.mtimes(self.M, self.qdd) - self.F
        residual = ca.substitute(residual, self.t, t_local + t_offset)
        empty = ca.SX(0, 1)
        return ca.Function("dae", [t_local, x, self.qdd, ca.vertcat(self.p, t_offset), empty],
                           [ca.vertcat(self.qd, self.qdd), residual, empty, empty], ca.dyn_in(),
                           ca.dyn_out())

    def static_function(self) -> ca.Function:
        """Residual F(t, q, 0, p) of static equilibrium and its exact Jacobian dF/dq."""
        at_rest = self._at_rest(self.F)
        return ca.Function("static_residual", [self.t, self.q, self.p],
                           [at_rest, ca.jacobian(at_rest, self.q)],
                           ["t", "q", "p"], ["residual", "jacobian"])

    def mass_function(self) -> ca.Function:
        """M(t, q, p) alone: with the DAE residual at qdd = 0 (= -F) it gives an explicit ODE
        right-hand side qdd = M^-1 F for solvers that want one (the solve_ivp benchmark)."""
        return ca.Function("mass", [self.t, self.q, self.p], [self.M], ["t", "q", "p"], ["M"])

    def linear_function(self) -> ca.Function:
        """M, tangent stiffness K = -dF/dq and damping C = -dF/dqd at a state (t, q, qd)."""
        return ca.Function("linear", [self.t, self.q, self.qd, self.p],
                           [self.M, -ca.jacobian(self.F, self.q), -ca.jacobian(self.F, self.qd)],
                           ["t", "q", "qd", "p"], ["M", "K", "C"])

    def secant_function(self) -> ca.Function:
        """Thesis's iterative-stiffness matrix (eqs 2.80-2.83): sum_e (f_e/delta_e) J_e^T J_e.

        Each element's elastic force at its deflection divided by that deflection; an element at
        zero deflection (or unloaded) contributes its tangent rate df/d(delta) instead.
        """
        terms = ca.SX.zeros(self.q.numel(), self.q.numel())
        for element in self.model.force_elements:
            if not element.in_secant:
                continue
            delta, force = element.deflection, element.elastic_force
            jac = ca.jacobian(delta, self.q)
            # f = f(delta(q)) so df/dq = f'(delta) J: project to get the tangent rate f'.
            tangent = ca.mtimes(ca.jacobian(force, self.q), jac.T) / (ca.sumsqr(jac) + 1e-300)
            rate = ca.if_else(ca.fabs(delta) > 1e-12, force / delta, tangent)
            terms += rate * ca.mtimes(jac.T, jac)
        return ca.Function("secant", [self.t, self.q, self.p], [self._at_rest(terms)],
                           ["t", "q", "p"], ["K"])

    def outputs_function(self) -> ca.Function:
        exprs = [o.expr for o in self.model.outputs.values()]
        stacked = ca.vertcat(*exprs) if exprs else ca.SX(0, 1)
        return ca.Function("outputs", [self.t, self.q, self.qd, self.qdd, self.p], [stacked],
                           ["t", "q", "qd", "qdd", "p"], ["y"])

    def energy_function(self) -> ca.Function:
        """T + U + stored elastic energy of elements that declare it (conservation checks)."""
        return ca.Function("energy", [self.t, self.q, self.qd, self.p], [self.energy],
                           ["t", "q", "qd", "p"], ["E"])

    def _at_rest(self, expr):
        return ca.substitute(ca.substitute(expr, self.qd, ca.DM.zeros(self.qd.shape)),
                             self.qdd, ca.DM.zeros(self.qdd.shape))


def assemble(model: Model) -> Equations:
    """Form the Lagrangian equations of motion of everything declared in `model`."""
    q, qd, t = model.q, model.qd, model.time
    if q.numel() == 0:
        raise ValueError(f"model {model.name!r} has no coordinates")
    T, U = model.kinetic_energy, model.potential_energy

    Q = ca.SX.zeros(q.numel())
    for _name, r, f in model.virtual_work:
        Q += ca.mtimes(ca.jacobian(r, q).T, f)
    stored = ca.SX(0)
    for element in model.force_elements:
        if element.applies_force:
            Q -= ca.jacobian(element.deflection, q).T * element.force
        if element.energy is not None:
            stored += element.energy

    dT_dqd = ca.gradient(T, qd)
    M = ca.jacobian(dT_dqd, qd)
    F = (Q + ca.gradient(T, q) - ca.gradient(U, q) - ca.mtimes(ca.jacobian(dT_dqd, q), qd)
         - ca.jacobian(dT_dqd, t))
    if ca.depends_on(M, qd):
        raise ValueError("kinetic energy is not quadratic in the velocities")
    return Equations(model, M, F, Q, T + U + stored)
