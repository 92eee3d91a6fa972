"""Lagrange assembly: from energies and virtual work to M(t,q,p) qdd = F(t,q,qd,p).

    M = d2T/dqd2,   F = Q + dT/dq - dU/dq - (d2T/dqd dq) qd - d2T/dqd dt

The last term is non-zero for rheonomic coordinates (the hull moves forward at constant speed, so
body positions depend on t explicitly). The equations are exported as CasADi Functions with a
fixed signature; `compile` turns them into C.

Calls (`Model.call`: contact models, the track loop) stay lifted while the equations are formed:
their results are placeholder symbols Y. A function's output is the expression with Y replaced by
the calls; its Jacobian is formed by the chain rule,

    d e/d w = de/dw|_Y + sum_calls de/dY_c . D_c . dU_c/dw,

with D_c the call's own Jacobian (the outputs the expression uses by the inputs that depend on w),
evaluated together with its values: the one the component gives (the ray-based contacts chain
their formulas with each ray's analytic derivatives, components/wheels.py), else reverse sweeps
of the call's graph (the track loop). CasADi's own Jacobian of the inlined graph swept every
contact once per state instead (27 sweeps on the M113A1, about 25 residuals' cost); this one
costs about three.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, replace

import casadi as ca

from .model import Call, Model, Output, given_jacobian, inlinable, stacked


@dataclass
class Equations:
    """The assembled, still symbolic, equations of one model."""

    model: Model
    M: ca.SX
    F: ca.SX           # lifted: calls appear as their placeholder symbols
    Q: ca.SX
    energy: ca.SX
    # calls resolved by their differentiable twins (Model.resolve): for functions that CasADi
    # differentiates itself (solvers/sensitivity.py), not those the integrators run
    differentiable: bool = False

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
    def first_order(self) -> list[int]:
        return self.model.first_order

    @property
    def kinematics(self) -> ca.SX:
        """q' as an expression of (t, q, qd, qdd, p): qd, with each first-order state's rate in
        its place (Coordinate.first_order)."""
        if not self.first_order:
            return self.qd
        rates = self.model.rates
        return ca.vertcat(*[rates[c.name] if c.first_order else c.qd
                            for c in self.model.coordinates])

    @property
    def output_names(self) -> list[str]:
        return list(self.model.outputs)

    # -- calls: resolution and the chain-rule Jacobian ----------------------------------------
    def resolve(self, *exprs) -> list[ca.SX]:
        return self.model.resolve(*exprs, differentiable=self.differentiable)

    def jacobian(self, expr, wrt, *others, calls=None) -> list[ca.SX]:
        """[d expr/d wrt, *others], all resolved, the Jacobian by the chain rule through every
        call's own Jacobian (module docstring). `wrt` is a vector of the model's symbols, or of
        symbols that enter `calls` (the model's calls with some arguments changed)."""
        J = ca.jacobian(expr, wrt)
        placeholders, values = [], []
        for call in self.model.calls if calls is None else calls:
            Y = stacked(call.results)
            if not ca.depends_on(expr, Y):
                continue
            rows = [k for k, r in enumerate(call.results) if ca.depends_on(expr, ca.vec(r))]
            cols = [k for k, a in enumerate(call.args) if ca.depends_on(a, wrt)]
            if not cols:
                continue
            # a given Jacobian may run code CasADi cannot differentiate (a C kernel)
            given = None if self.differentiable else given_jacobian(call.function)
            if given is not None and set(rows) <= set(given[0]) and set(cols) <= set(given[1]):
                rows, cols, value_and_jacobian = given
            else:
                value_and_jacobian = call_jacobian(call.function, tuple(rows), tuple(cols))
            U = ca.vertcat(*[ca.vec(call.args[k]) for k in cols])
            result = value_and_jacobian.call(list(call.args))
            D_symbol = ca.SX.sym("D", result[-1].sparsity())
            # dY restricted to the rows whose Jacobian D holds (the others have dY = 0)
            selected = ca.vertcat(*[ca.vec(call.results[k]) for k in rows])
            J = J + ca.mtimes([ca.jacobian(expr, selected), D_symbol, ca.jacobian(U, wrt)])
            placeholders += [Y, D_symbol]
            values += [stacked(result[:-1]), result[-1]]
        exprs = [J, *others]
        if placeholders:
            exprs = ca.substitute(exprs, [ca.vec(p) for p in placeholders],
                                  [ca.vec(v) for v in values])
        return self.resolve(*exprs)

    def solve_mass(self, rhs) -> ca.SX:
        """M^-1 rhs. With first-order states, whose rows and columns of M are the identity's,
        the mechanical block alone is solved (the symbolic solve grows with the cube of its
        size) and their rows are rhs's own."""
        if not self.first_order:
            return ca.solve(self.M, rhs)
        mechanical = [k for k in range(self.q.numel()) if k not in self.first_order]
        solved = ca.SX(rhs)
        solved[mechanical, :] = ca.solve(self.M[mechanical, mechanical], rhs[mechanical, :])
        return solved

    # -- the functions the solvers use (all share the inputs t, q, qd, qdd, p) ---------------
    def dae_function(self) -> ca.Function:
        """Semi-explicit index-1 DAE for IDAS: x = [q; qd], z = qdd, p_dae = [p; t_offset].

        The integrator runs on a local clock; t_offset shifts it so one integrator object serves
        every segment of a run (segments keep what was computed when a later one fails).
        """
        residual, kinematics = self.resolve(ca.mtimes(self.M, self.qdd) - self.F,
                                            self.kinematics)
        return self._local_clock("dae", residual, self.qdd, kinematics)

    def dae_jacobian(self) -> ca.Function:
        """The Jacobian of `dae_function` in the signature CasADi looks for ("jac_dae"); IDAS
        takes it from the compiled library (jac_penalty 0). See `_local_clock_jacobian`."""
        return self._local_clock_jacobian(self.dae_function(), algebraic=True)

    def ode_function(self) -> ca.Function:
        """The same equations as an explicit ODE, x' = [qd; M^-1 F] (a first-order state's
        rate in its qd's place), in the DAE signature with no algebraic states (for CVODES and
        other ODE solvers)."""
        if not self.first_order:
            rhs, = self.resolve(ca.solve(self.M, self.F))
            return self._local_clock("ode", None, rhs)
        acceleration = self.solve_mass(self.F)
        kinematics = ca.substitute(self.kinematics, self.qdd, acceleration)
        rhs, kinematics = self.resolve(acceleration, kinematics)
        return self._local_clock("ode", None, rhs, kinematics)

    def ode_jacobian(self) -> ca.Function:
        return self._local_clock_jacobian(self.ode_function(), algebraic=False)

    def _local_clock(self, name, residual, qdd, kinematics=None):
        """A Function in CasADi's DAE signature (t_local, x, z, p_dae, u) -> (ode, alg, quad,
        zero): x = [q; qd], x' = [kinematics (default qd); qdd]; with `residual`, z = qdd is
        algebraic, else qdd is the expression."""
        t_local, t_offset = ca.SX.sym("t_local"), ca.SX.sym("t_offset")
        x = ca.vertcat(self.q, self.qd)
        empty = ca.SX(0, 1)
        z, alg = (self.qdd, residual) if residual is not None else (empty, empty)
        kinematics = self.qd if kinematics is None else kinematics
        ode, alg = ca.substitute([ca.vertcat(kinematics, qdd), alg], [self.t],
                                 [t_local + t_offset])
        return ca.Function(name, [t_local, x, z, ca.vertcat(self.p, t_offset), empty],
                           [ode, alg, empty, empty], ca.dyn_in(), ca.dyn_out())

    def _local_clock_jacobian(self, function, algebraic):
        """`jac_<name>` of a `_local_clock` Function: the blocks by state (x, z) by the chain
        rule, from r = M qdd - F: for the DAE dr/dx and dr/dz; for the ODE the acceleration's
        -M^-1 dr/dx at qdd = M^-1 F (implicit differentiation of M qdd = F). The time and
        parameter blocks are NaN: the integrators use only the state blocks (a Newton matrix),
        and NaN makes any other use fail loudly rather than take a wrong derivative (parameter
        sensitivities differentiate the symbolic equations: solvers/sensitivity.py)."""
        # CasADi's Jacobian signature: the inputs, then the outputs ("out_<name>"); one block
        # jac_<output>_<input> per pair, dense
        names_in = function.name_in() + [f"out_{name}" for name in function.name_out()]
        sparsities = ([function.sparsity_in(i) for i in range(function.n_in())]
                      + [function.sparsity_out(i) for i in range(function.n_out())])
        ins = [ca.SX.sym(name, sparsity) for name, sparsity in zip(names_in, sparsities)]
        t_local, x, z, p_dae = ins[:4]
        n = self.q.numel()
        residual = ca.mtimes(self.M, self.qdd) - self.F
        # the ODE's acceleration M^-1 F shares the calls' values with the Jacobian
        stacked_rows = (residual if not self.first_order
                        else ca.vertcat(residual, self.kinematics))
        J, *acceleration = self.jacobian(stacked_rows, ca.vertcat(self.q, self.qd, self.qdd),
                                         *([] if algebraic else [self.solve_mass(self.F)]))
        acceleration = self.qdd if algebraic else acceleration[0]
        d_x, d_z = J[:n, :2 * n], J[:n, 2 * n:]
        O, I = ca.SX, ca.SX.eye(n)
        if self.first_order:    # d kinematics / d[x, qdd]: first-order states' rates
            kinematic, kinematic_z = J[n:, :2 * n], J[n:, 2 * n:]
        else:
            kinematic, kinematic_z = ca.horzcat(O(n, n), I), O(n, n)     # d qd / dx
        if algebraic:           # ode = [kinematics(x, z); z], alg = residual(x, z)
            blocks = {"ode": {"x": ca.vertcat(kinematic, O(n, 2 * n)),
                              "z": ca.vertcat(kinematic_z, I)},
                      "alg": {"x": d_x, "z": d_z}}
        else:                   # ode = [kinematics(x, qdd(x)); qdd(x)]
            d_acceleration = -self.solve_mass(d_x)
            if self.first_order:
                kinematic = kinematic + ca.mtimes(kinematic_z, d_acceleration)
            blocks = {"ode": {"x": ca.vertcat(kinematic, d_acceleration),
                              "z": O(2 * n, 0)}}
        outputs, names_out = [], []
        for out in function.name_out():
            for wrt in function.name_in():
                shape = (function.numel_out(out), function.numel_in(wrt))
                block = blocks.get(out, {}).get(wrt)
                if block is None:
                    block = ca.SX.nan(*shape) if wrt in ("t", "p") else O(*shape)
                outputs.append(block)
                names_out.append(f"jac_{out}_{wrt}")
        outputs = ca.substitute(outputs, [self.qdd], [acceleration])
        symbols = ca.vertcat(self.t, self.q, self.qd, self.qdd if algebraic else ca.SX(0, 1),
                             self.p)
        values = ca.vertcat(t_local + p_dae[-1], x, z, p_dae[:-1])
        outputs = ca.substitute(outputs, [symbols], [values])
        return ca.Function(f"jac_{function.name()}", ins, outputs, names_in, names_out)

    def static_function(self) -> ca.Function:
        """Residual F(t, q, 0, p) of static equilibrium and its exact Jacobian dF/dq; a
        first-order state's row is its rate at rest (the state where it stops moving)."""
        F = self.F
        if self.first_order:
            F = ca.SX(F)
            for k in self.first_order:
                F[k] = self.kinematics[k]
        jacobian, residual = (self._at_rest(e) for e in self.jacobian(F, self.q, F))
        return ca.Function("static_residual", [self.t, self.q, self.p], [residual, jacobian],
                           ["t", "q", "p"], ["residual", "jacobian"])

    def mass_function(self) -> ca.Function:
        """M(t, q, p) alone: with the DAE residual at qdd = 0 (= -F) it gives an explicit ODE
        right-hand side qdd = M^-1 F for solvers that want one (the solve_ivp benchmark)."""
        return ca.Function("mass", [self.t, self.q, self.p], [self.M], ["t", "q", "p"], ["M"])

    def linear_function(self) -> ca.Function:
        """M, tangent stiffness K = -dF/dq and damping C = -dF/dqd at a state (t, q, qd)."""
        J, = self.jacobian(self.F, ca.vertcat(self.q, self.qd))
        n = self.q.numel()
        return ca.Function("linear", [self.t, self.q, self.qd, self.p],
                           [self.M, -J[:, :n], -J[:, n:]],
                           ["t", "q", "qd", "p"], ["M", "K", "C"])

    def rate_function(self) -> ca.Function:
        """The first-order states' rates by [q; qd; qdd] at a state (t, q, qd, qdd): the rows
        the linearisation's first-order system takes for them (solvers.linear)."""
        rates = ca.vertcat(*[self.kinematics[k] for k in self.first_order]) \
            if self.first_order else ca.SX(0, 1)
        G, = self.jacobian(rates, ca.vertcat(self.q, self.qd, self.qdd))
        return ca.Function("rates", [self.t, self.q, self.qd, self.qdd, self.p], [G],
                           ["t", "q", "qd", "qdd", "p"], ["G"])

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
            dforce, = self.jacobian(force, self.q)
            tangent = ca.mtimes(dforce, jac.T) / (ca.sumsqr(jac) + 1e-300)
            rate = ca.if_else(ca.fabs(delta) > 1e-12, force / delta, tangent)
            terms += rate * ca.mtimes(jac.T, jac)
        terms = self._at_rest(self.resolve(terms)[0])
        return ca.Function("secant", [self.t, self.q, self.p], [terms], ["t", "q", "p"], ["K"])

    def input_function(self) -> ca.Function:
        """The linearisation's input and output matrices at a state (t, q, qd, qdd): with u the
        model's inputs (CallInput) and u' their rates, F_u = dF/d[u; u'] and Y_u = dY/d[u; u']
        at u = u' = 0, Y_x = dY/d[q; qd; qdd] for the named outputs Y, the abscissa of
        each input's call argument (where the input acts: a contact's centre), and R_u, the
        first-order states' rates by [u; u'] (a controller's terrain look-ups: Model.echoes)."""
        inputs = self.model.inputs
        u = ca.SX.sym("u", len(inputs))
        u_rate = ca.SX.sym("u_rate", len(inputs))
        calls = list(self.model.calls)
        index = {entry.name: k for k, entry in enumerate(inputs)}
        for k, entry in [*enumerate(inputs),
                         *((index[e.name], e) for e in self.model.echoes)]:
            call = calls[entry.call]
            args = list(call.args)
            for position, value in ((entry.arg, u[k]), (entry.rate_arg, u_rate[k])):
                shift = ca.SX.zeros(args[position].shape)
                shift[entry.index] = entry.sign * value
                args[position] = args[position] + shift
            calls[entry.call] = Call(call.function, tuple(args), call.results)
        outputs = ca.vertcat(*[o.expr for o in self.model.outputs.values()])
        rates = ca.vertcat(*[self.kinematics[k] for k in self.first_order]) \
            if self.first_order else ca.SX(0, 1)
        n, n_y = self.F.numel(), outputs.numel()
        by_input, = self.jacobian(ca.vertcat(self.F, outputs, rates), ca.vertcat(u, u_rate),
                                  calls=calls)
        by_input = ca.substitute(by_input, ca.vertcat(u, u_rate), ca.DM.zeros(2 * len(inputs)))
        by_state, = self.jacobian(outputs, ca.vertcat(self.q, self.qd, self.qdd))
        where, = self.resolve(ca.vertcat(*[ca.SX(self.model.calls[e.call].args[e.arg])[0]
                                            for e in inputs]) if inputs else ca.SX(0, 1))
        return ca.Function("inputs", [self.t, self.q, self.qd, self.qdd, self.p],
                           [by_input[:n, :], by_input[n:n + n_y, :], by_state, where,
                            by_input[n + n_y:, :]],
                           ["t", "q", "qd", "qdd", "p"], ["F_u", "Y_u", "Y_x", "x", "R_u"])

    def with_input_positions(self) -> "Equations":
        """These equations with one more output per input (CallInput): `<name>_x`, the
        abscissa where it acts (its call argument's first component: a contact's centre), for
        a program that gives the terrain under each contact while the model runs (an FMU with
        its terrain as inputs). The model itself is not changed."""
        model = copy.copy(self.model)
        model.outputs = dict(self.model.outputs)
        for entry in self.model.inputs:
            name = f"{entry.name}_x"
            where = ca.SX(self.model.calls[entry.call].args[entry.arg])[0]
            model.outputs[name] = Output(name, where, "m",
                                         f"the abscissa where input {entry.name} acts")
        return replace(self, model=model)

    def outputs_function(self, names=None, name=None) -> ca.Function:
        """The named outputs (all of them, or `names`, in that order) at (t, q, qd, qdd, p);
        `name`: the Function's (default "outputs", or "outputs_subset" for `names`)."""
        chosen = (list(self.model.outputs.values()) if names is None
                  else [self.model.outputs[name] for name in names])
        exprs = [o.expr for o in chosen]
        values, = self.resolve(ca.vertcat(*exprs) if exprs else ca.SX(0, 1))
        return ca.Function(name or ("outputs" if names is None else "outputs_subset"),
                           [self.t, self.q, self.qd, self.qdd, self.p], [values],
                           ["t", "q", "qd", "qdd", "p"], ["y"])

    def energy_function(self) -> ca.Function:
        """T + U + stored elastic energy of elements that declare it (conservation checks)."""
        energy, = self.resolve(self.energy)
        return ca.Function("energy", [self.t, self.q, self.qd, self.p], [energy],
                           ["t", "q", "qd", "p"], ["E"])

    def _at_rest(self, expr):
        """expr at qd = qdd = 0 (resolved first: the calls' arguments hold velocities)."""
        return ca.substitute(ca.substitute(expr, self.qd, ca.DM.zeros(self.qd.shape)),
                             self.qdd, ca.DM.zeros(self.qdd.shape))


_CALL_JACOBIANS: dict = {}


def call_jacobian(function: ca.Function, rows: tuple, cols: tuple) -> ca.Function:
    """args -> (every output of `function`, d(outputs `rows`)/d(inputs `cols`)): values and
    Jacobian of one call in one never-inlined Function (generated once, shared by every call
    site)."""
    key = (function.name(), rows, cols)
    if key not in _CALL_JACOBIANS:
        args = function.sx_in()
        outputs = inlinable(function)(*args)               # inlined: differentiate the graph
        outputs = outputs if isinstance(outputs, (list, tuple)) else [outputs]
        selected = ca.vertcat(*[ca.vec(outputs[k]) for k in rows])
        inputs = ca.vertcat(*[ca.vec(args[k]) for k in cols])
        name = f"{function.name()}_jac_{'_'.join(map(str, rows))}_by_{'_'.join(map(str, cols))}"
        # reverse sweeps, one per selected output: measured on the M113A1's contacts (2
        # outputs by 4 inputs) and track loop (15 by 14), 10 and 40 % cheaper than forward
        jacobian = ca.jacobian(selected, inputs, {"allow_forward": False})
        _CALL_JACOBIANS[key] = ca.Function(name, args, [*outputs, jacobian],
                                           {"never_inline": True})
    return _CALL_JACOBIANS[key]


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
    for k in model.first_order:
        name = model.coordinates[k].name
        if name not in model.rates:
            raise ValueError(f"first-order state {name!r} has no rate (Model.rate)")
        if not (ca.SX(M[k, :]).is_zero() and ca.SX(F[k]).is_zero()):
            raise ValueError(f"first-order state {name!r} enters a position or an energy: it "
                             "may enter forces and outputs only")
        # its "acceleration" is 0 (its velocity slot is unused): a unit row keeps M invertible
        M[k, k] = 1
    return Equations(model, M, F, Q, T + U + stored)
