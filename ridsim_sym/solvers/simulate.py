"""Time integration with SUNDIALS (CVODE, CVODES or IDAS: solvers/integrators.py).

CVODE runs a whole run in one call and, when it fails, gives the output points it reached;
CasADi's integrators, which give nothing from a failed call, run segments of equal length.
Either way a failure keeps what was computed and the error names where it failed; where CVODE
gives up, CasADi's CVODES takes over from the last output point reached for one segment
(FALLBACK).
The maximum step is bounded by the caller (terrain feature length over speed): started at
equilibrium on flat ground, a variable-step solver would otherwise step straight over a short
obstacle.
"""
from __future__ import annotations

import time

import numpy as np

from ..errors import InputError, SolveError
from ..io.result import RunResult
from .buffers import over_columns
from .integrators import DEFAULT, STAT_KEYS, derivatives, solver_output
from .integrators import integrator as make_integrator


class Result(RunResult):
    """A simulated run (io.result.RunResult's record) with its ride-trace figure."""

    def plot(self, path=None, title="", cutoff=25.0):
        """The ride traces (plot.ride_traces): seat, hull c.g. and pitch accelerations, raw and
        low-passed; the Figure (or, with `path`, the file written)."""
        from ..plot.figures import ride_traces
        return ride_traces(self, path, title, cutoff)


# Where the default integrator gives up, this one runs one segment from the last output point
# reached, and the run's stats count such segments (fallback_segments): scikit-sundae's
# CVODE, which keeps its Jacobian longer, can stall where CasADi's CVODES passes (m113a1-B on
# random:3.5in:2 at 9.45 km/h, t = 2.44 s; the 3 s run takes 0.19 s on CVODES, 1.8 s so).
FALLBACK = {"cvode": "cvodes"}


def simulate(model, p, q0, t_end, qd0=None, dt_out=1 / 150, max_step=None, rtol=1e-6,
             atol=1e-8, segment_s=0.5, progress=None, integrator=DEFAULT, outputs=None) -> Result:
    """Integrate from (q0, qd0) at t = 0 to t_end; outputs every dt_out (150 Hz as the field data).
    `progress(t_done, t_end)`, when given, is called every segment_s of simulated time.
    `integrator`: one of solvers.integrators.INTEGRATORS. `outputs`: the named outputs the
    result keeps (default all; a limit search's runs keep what their metrics read)."""
    if not (t_end > 0 and np.isfinite(t_end)):
        raise InputError(f"t_end must be a positive number of seconds, got {t_end}")
    n = model.n
    p = np.asarray(p, dtype=float)
    q0 = np.asarray(q0, dtype=float)
    qd0 = np.zeros(n) if qd0 is None else np.asarray(qd0, dtype=float)
    n_total = max(1, int(round(t_end / dt_out)))
    per_segment = max(1, int(round(segment_s / dt_out)))
    options = {"rtol": rtol, "atol": atol, "max_step": max_step}
    fallback = FALLBACK.get(integrator)
    solvers = {integrator: make_integrator(integrator, model, p, options)}
    x = np.concatenate([q0, qd0])
    xs, stats = [x[:, None]], dict.fromkeys(STAT_KEYS, 0)
    start, done, segments, status, message = time.perf_counter(), 0, 0, "ok", ""
    fallback_segments, fallback_until = 0, 0      # the fallback runs up to output fallback_until
    printed = []                                  # what SUNDIALS printed (solver_output)
    while done < n_total:
        name = fallback if done < fallback_until else integrator
        if name not in solvers:
            solvers[name] = make_integrator(name, model, p, options)
        solver = solvers[name]
        # an integrator that keeps what it reached runs the rest in one go (integrators.py,
        # keeps_partial), telling a progress bar from inside
        whole = solver.keeps_partial and name == integrator
        if whole and progress is not None:
            solver.report_progress(lambda t: progress(min(t, n_total * dt_out),
                                                      n_total * dt_out), segment_s)
        k = min(n_total - done, fallback_until - done if name != integrator
                else n_total if whole else per_segment)
        t_offset = done * dt_out
        try:
            with solver_output(printed):
                x_seg, segment_stats = solver.advance(x, t_offset, k, dt_out)
        except SolveError as error:
            x_seg, segment_stats = error.partial or (np.zeros((x.size, 0)), None)
            reached = done + x_seg.shape[1]
            if name == integrator and fallback is not None:
                # the fallback takes over from the last output point reached, for one segment
                fallback_until = min(n_total, reached + per_segment)
                fallback_segments += 1
            else:
                failed_at = reached * dt_out
                last = x_seg[:, -1] if x_seg.shape[1] else x
                said = [line for line in printed if "WARNING" not in line]
                tried = " then ".join([integrator] + ([fallback] if fallback else []))
                status = "failed"
                message = (f"{tried} failed between t = {failed_at:.4f} s and "
                           f"{t_offset + k * dt_out:.4f} s (state at {failed_at:.4f} s: "
                           + ", ".join(f"{coordinate}={value:.4g}" for coordinate, value in
                                       zip(model.coordinate_names, last[:n]))
                           + f"): {error}" + (f" [SUNDIALS: {said[-1].strip()}]" if said else ""))
        xs.append(x_seg)
        if segment_stats is not None:
            for key in STAT_KEYS:
                stats[key] = (None if stats[key] is None or segment_stats[key] is None
                              else stats[key] + segment_stats[key])
        if x_seg.shape[1]:
            x = x_seg[:, -1]
        done += x_seg.shape[1]
        segments += 1
        if status != "ok":
            break
        if progress is not None:
            progress(done * dt_out, n_total * dt_out)
    wall = time.perf_counter() - start
    X = np.hstack(xs)
    t = dt_out * np.arange(X.shape[1])
    rates = derivatives(model, t, X, p)
    Z, qd = rates[n:], X[n:].copy()
    first = model.equations.first_order
    qd[first] = rates[first]              # a first-order state's velocity slot: its rate
    stats.update(segments=segments, rtol=rtol, atol=atol, integrator=integrator,
                 max_step_s=max_step, dt_out_s=dt_out,
                 solver_warnings=sum("WARNING" in line for line in printed),
                 fallback_segments=fallback_segments)
    result = Result(t, X[:n].T, qd.T, Z.T, list(model.coordinate_names),
                    evaluate_outputs(model, t, X[:n], X[n:], Z, p, outputs),
                    model.parameters.as_dict(p), stats, wall, status, message,
                    described(model), parameter_info(model))
    if status != "ok":
        raise SolveError(message, partial=result)
    return result


def described(model) -> dict:
    """{name: (unit, description)} of the model's coordinates and named outputs."""
    declared = model.equations.model
    entries = {c.name: (c.unit, c.doc or f"coordinate {c.name}") for c in declared.coordinates}
    entries.update({o.name: (o.unit, o.doc) for o in declared.outputs.values()})
    return entries


def parameter_info(model) -> dict:
    """{name: {unit, default, lower, upper, description}} of the model's parameters."""
    return {p.name: {"unit": p.unit, "default": p.default, "lower": p.lower, "upper": p.upper,
                     "description": p.doc} for p in model.parameters}


def evaluate_outputs(model, t, q, qd, qdd, p, names=None) -> dict[str, np.ndarray]:
    """The named outputs on the grid (all, or `names`: model.outputs_subset), by buffer calls
    (buffers.over_columns: 2-6x CasADi's map of the same function over a run's grid)."""
    function = (model.functions["outputs"] if names is None
                else model.outputs_subset(tuple(names)))
    names = model.output_names if names is None else list(names)
    if not names:
        return {}
    y = over_columns(function, [np.reshape(t, (1, -1)), q, qd, qdd, p],
                     library=model.build_info.get("library"))[0]
    return {name: y[i] for i, name in enumerate(names)}
