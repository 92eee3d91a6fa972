"""Time integration with CasADi-wrapped SUNDIALS IDAS.

The run is split into segments of equal length integrated by one reused IDAS integrator on a
local clock (the DAE takes a time offset). Splitting keeps what was computed when a later
segment fails, and lets the error name where it failed. The maximum step is bounded by the
caller (terrain feature length over speed): started at equilibrium on flat ground, a
variable-step solver would otherwise step straight over a short obstacle.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..core.parameters import unknown_name_message
from ..errors import InputError, SolveError

STAT_KEYS = ("nsteps", "nfevals", "nlinsetups", "netfails", "nniters", "nncfails")


@dataclass
class Result:
    """A simulated run: time grid, coordinates, velocities, accelerations and named outputs."""

    t: np.ndarray
    q: np.ndarray                    # (len(t), n)
    qd: np.ndarray
    qdd: np.ndarray
    coordinate_names: list[str]
    outputs: dict[str, np.ndarray]
    parameters: dict[str, float]
    stats: dict = field(default_factory=dict)
    wall_s: float = 0.0
    status: str = "ok"
    message: str = ""

    def __getitem__(self, name) -> np.ndarray:
        """A coordinate (`y_h`), its velocity (`y_h_d`) or acceleration (`y_h_dd`), or an output."""
        if name in self.outputs:
            return self.outputs[name]
        for suffix, array in (("_dd", self.qdd), ("_d", self.qd), ("", self.q)):
            base = name[: len(name) - len(suffix)] if suffix else name
            if name.endswith(suffix) and base in self.coordinate_names:
                return array[:, self.coordinate_names.index(base)]
        known = list(self.outputs) + self.coordinate_names
        raise KeyError(unknown_name_message("output or coordinate", name, known))


def simulate(model, p, q0, t_end, qd0=None, dt_out=1 / 150, max_step=None, rtol=1e-6,
             atol=1e-8, segment_s=0.5, progress=None) -> Result:
    """Integrate from (q0, qd0) at t = 0 to t_end; outputs every dt_out (150 Hz as the field data).
    `progress(t_done, t_end)`, when given, is called after every segment."""
    if not (t_end > 0 and np.isfinite(t_end)):
        raise InputError(f"t_end must be a positive number of seconds, got {t_end}")
    n = model.n
    p = np.asarray(p, dtype=float)
    q0 = np.asarray(q0, dtype=float)
    qd0 = np.zeros(n) if qd0 is None else np.asarray(qd0, dtype=float)
    n_total = max(1, int(round(t_end / dt_out)))
    per_segment = max(1, int(round(segment_s / dt_out)))
    # The algebraic states are the accelerations qdd: they jump wherever a contact force does
    # (every vertex of a piecewise-linear terrain), so they are kept out of IDAS's error test;
    # with them in it IDAS stalls at the first facet of a half-round obstacle (IDA_TOO_MUCH_WORK).
    options = {"abstol": atol, "reltol": rtol, "max_num_steps": 100000,
               "suppress_algebraic": True}
    if max_step is not None:
        options["max_step_size"] = float(max_step)

    x = np.concatenate([q0, qd0])
    z = _consistent_acceleration(model, 0.0, q0, qd0, p)
    xs, zs, stats = [x[:, None]], [z[:, None]], dict.fromkeys(STAT_KEYS, 0)
    start, done, segments, status, message = time.perf_counter(), 0, 0, "ok", ""
    while done < n_total:
        k = min(per_segment, n_total - done)
        t_offset = done * dt_out
        integrator = model.integrator(k, dt_out, options)
        try:
            out = integrator(x0=x, z0=z, p=np.concatenate([p, [t_offset]]))
        except RuntimeError as error:
            status = "failed"
            message = (f"IDAS failed between t = {t_offset:.4f} s and {t_offset + k * dt_out:.4f} s "
                       f"(state at {t_offset:.4f} s: "
                       + ", ".join(f"{name}={value:.4g}" for name, value in
                                   zip(model.coordinate_names, x[:n]))
                       + f"): {_first_line(error)}")
            break
        x_seg, z_seg = np.array(out["xf"]), np.array(out["zf"])
        xs.append(x_seg)
        zs.append(z_seg)
        for key in STAT_KEYS:
            stats[key] += int(integrator.stats().get(key, 0))
        x, z = x_seg[:, -1], z_seg[:, -1]
        done += k
        segments += 1
        if progress is not None:
            progress(done * dt_out, n_total * dt_out)
    wall = time.perf_counter() - start
    X, Z = np.hstack(xs), np.hstack(zs)
    t = dt_out * np.arange(X.shape[1])
    stats.update(segments=segments, rtol=rtol, atol=atol,
                 max_step_s=max_step, dt_out_s=dt_out)
    result = Result(t, X[:n].T, X[n:].T, Z.T, list(model.coordinate_names),
                    evaluate_outputs(model, t, X[:n], X[n:], Z, p),
                    model.parameters.as_dict(p), stats, wall, status, message)
    if status != "ok":
        raise SolveError(message, partial=result)
    return result


def evaluate_outputs(model, t, q, qd, qdd, p) -> dict[str, np.ndarray]:
    """All named outputs on the grid, evaluated in one vectorised call."""
    names = model.output_names
    if not names:
        return {}
    mapped = model.functions["outputs"].map(len(t))
    y = np.array(mapped(t[None, :], q, qd, qdd, np.repeat(p[:, None], len(t), axis=1)))
    return {name: y[i] for i, name in enumerate(names)}


def _consistent_acceleration(model, t, q, qd, p):
    """qdd from M qdd = F at the initial state (IDAS then starts from a consistent point)."""
    dae = model.functions["dae"]
    zeros = np.zeros(model.n)
    residual_at_zero = np.array(dae(t, np.concatenate([q, qd]), zeros, np.concatenate([p, [0.0]]),
                                    ca.DM(0, 1))[1]).ravel()  # = -F
    M = np.array(model.functions["linear"](t, q, qd, p)[0])
    return np.linalg.solve(M, -residual_at_zero)


def _first_line(error) -> str:
    lines = [line for line in str(error).splitlines() if line.strip()]
    return lines[-1].strip()[:300] if lines else type(error).__name__
