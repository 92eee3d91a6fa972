"""Derivatives of a run's outputs with respect to chosen parameters, by CasADi's automatic
differentiation through the static equilibrium and the IDAS integrator.

The run is the one `simulate` makes (settle, then integrate with outputs every dt_out), written
as one CasADi graph of the selected parameters P:
    q0(P)        static equilibrium: a Newton rootfinder, differentiated by the implicit
                 function theorem (dq0/dP = -R_q^-1 R_P)
    qdd0(P)      consistent accelerations M qdd = F at rest
    x(t_k; P)    IDAS; its derivative is IDAS's forward sensitivity system
    y(t_k; P)    the named outputs on the grid
and evaluated with its Jacobian dy/dP. The symbolic (SX) functions of the model are used, not
the compiled ones: CasADi generates the sensitivity equations from them. Parameters other than
P keep the values in p, so the set-up of the static solution (pipeline.equilibrium: the
zero-force c.g. height, the track's L0, the stops placed from static) is held at the nominal
case's: the derivative is that of a change of the part alone, on the same hull and track.
"""
from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

from ..errors import InputError


def output_sensitivities(model, p, names, outputs, t_end, q_guess, qd0=None, dt_out=1 / 150,
                         max_step=None, rtol=1e-8, atol=1e-10):
    """(t, {output: values on the grid}, {output: d values / d parameters (N x len(names))}).

    `model` a CompiledModel, `p` the full parameter vector (set-up included), `names` the
    parameters to differentiate by, `outputs` the output names, `q_guess` the static Newton's
    start (the nominal equilibrium); `qd0` initial velocities (default: at rest)."""
    model.install()
    equations = dataclasses.replace(model.equations, differentiable=True)
    all_names = list(model.parameters.names)
    for name in list(names) + list(outputs):
        pool = all_names if name in names else model.output_names
        if name not in pool:
            from ..core.parameters import unknown_name_message
            raise InputError(unknown_name_message("parameter" if pool is all_names else
                                                  "output", name, pool))
    n, k = model.n, len(names)
    count = max(1, int(round(t_end / dt_out)))
    grid = dt_out * np.arange(1, count + 1)

    P = ca.MX.sym("P", k)
    selected = [all_names.index(name) for name in names]
    pick = np.zeros((len(all_names), k))
    pick[selected, range(k)] = 1.0
    base = np.array(p, dtype=float)
    base[selected] = 0.0
    p_full = ca.DM(base) + ca.mtimes(ca.DM(pick), P)

    q_sym, p_sym = ca.MX.sym("q", n), ca.MX.sym("p", len(all_names))
    static = equations.static_function()
    residual = ca.Function("static", [q_sym, p_sym], [static(0.0, q_sym, p_sym)[0]])
    settle = ca.rootfinder("settle", "newton", residual, {"abstol": 1e-12, "max_iter": 100})
    q0 = settle(ca.DM(q_guess), p_full)

    dae = equations.dae_function()
    zeros = ca.DM.zeros(n)
    at_rest = -dae(0.0, ca.vertcat(q0, zeros), zeros, ca.vertcat(p_full, 0.0), ca.DM(0, 1))[1]
    M = equations.mass_function()(0.0, q0, p_full)
    qdd0 = ca.solve(M, at_rest)                                 # M qdd = F at t = 0

    options = {"abstol": atol, "reltol": rtol, "max_num_steps": 100000,
               "suppress_algebraic": True, "fsens_err_con": True}
    if max_step is not None:
        options["max_step_size"] = float(max_step)
    velocity = zeros if qd0 is None else ca.DM(qd0)
    if qd0 is not None:                                          # M qdd = F at that velocity
        qdd0 = ca.solve(M, -dae(0.0, ca.vertcat(q0, velocity), zeros, ca.vertcat(p_full, 0.0),
                                ca.DM(0, 1))[1])
    integrator = ca.integrator("sensitivity", "idas", dae, 0.0, grid, options)
    run = integrator(x0=ca.vertcat(q0, velocity), z0=qdd0, p=ca.vertcat(p_full, 0.0))
    X = ca.horzcat(ca.vertcat(q0, velocity), run["xf"])
    Z = ca.horzcat(qdd0, run["zf"])
    times = np.concatenate([[0.0], grid])
    rows = [model.output_names.index(name) for name in outputs]
    Y = equations.outputs_function().map(len(times))(
        ca.DM(times[None, :]), X[:n, :], X[n:, :], Z, ca.repmat(p_full, 1, len(times)))
    Y = Y[rows, :]
    traces = ca.vec(Y.T)                                        # output by output, in time
    evaluate = ca.Function("traces", [P], [traces, ca.jacobian(traces, P)])
    values, jacobian = (np.array(v) for v in evaluate(np.asarray(p, dtype=float)[selected]))
    N = len(times)
    signals = {name: values[i * N:(i + 1) * N, 0] for i, name in enumerate(outputs)}
    derivatives = {name: jacobian[i * N:(i + 1) * N, :] for i, name in enumerate(outputs)}
    return times, signals, derivatives
