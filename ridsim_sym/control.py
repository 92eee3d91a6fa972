"""`ridsim control design`: a linear-quadratic regulator for a vehicle's active actuators,
designed on the exact linearisation of the same compiled model the runs integrate
(components/active.py).

The plant is the vehicle with its actuators and no feedback, linearised at its static
equilibrium on flat ground (solvers.linear: x' = A x + B_u u, the actuators' demands u as
inputs; B_u is the actuators' rates by their demands, 2 pi f_b on each actuator's row). The
regulator minimises

    J = integral of (a/a_0)^2 + sum (d_i/d_0)^2 + sum (f_i/f_0)^2 + sum (u_i/f_0)^2 dt

over the seat's vertical acceleration a, each actuator's unit deflection (its suspension
travel) d_i and force f_i (its state) and demand u_i: Bryson's rule, each term divided by what
is acceptable of it (`seat_acc`, `travel`, `actuator`). With y = C x for the weighted
outputs (the seat's acceleration has no feedthrough from u: the actuators' forces are
states), Q = C^T W C and R = I / f_0^2, and K = R^-1 B_u^T P with P the stabilising solution of
the continuous algebraic Riccati equation (scipy.linalg.solve_continuous_are). The gain file
names K's states and actuators, and carries the terrain reference S = -A^-1 B_z (the
configuration the vehicle rests in on the elevations z under its contacts: the feedback acts
on the departure from it, components/active.py); a MODEL's `control = { gain = FILE }` closes
the loop, whose linearisation is then A - B_u K (tests/test_active.py holds the poles to it).
"""
from __future__ import annotations

import json
from pathlib import Path

import casadi as ca
import numpy as np
import scipy.linalg

from . import pipeline
from .errors import InputError

GAIN_SUFFIXES = (".npz", ".toml", ".mat")


def plant(case):
    """(StateSpace, B_u, actuator names) of the case's model at its static equilibrium."""
    equations = case.model.equations
    declared = equations.model
    actuators = list(declared.demands)
    if not actuators:
        raise InputError(f"{case.vehicle.name}: no active actuators (a law's `active` table) "
                         "to design a control for")
    if any(name.startswith("control_") for name in case.model.parameters.names):
        raise InputError(f"{case.vehicle.name}: this MODEL has a control already: design on "
                         "the vehicle without its `control` table")
    from .solvers.linear import linearize
    settled_q = pipeline.equilibrium(case).q        # once: the set-up is the costly part
    space = linearize(case.model, case.p, settled_q)
    demands = ca.vertcat(*[declared.demands[name] for name in actuators])
    rates = ca.vertcat(*[equations.kinematics[k] for k in equations.first_order])
    jacobian, = equations.jacobian(rates, demands)
    by_demand = ca.Function("by_demand", [equations.t, equations.q, equations.qd,
                                          equations.qdd, equations.p], [jacobian])
    zeros = np.zeros(case.model.n)
    G = np.array(by_demand(0.0, settled_q, zeros, zeros, case.p))
    B_u = np.zeros((len(space.states), len(actuators)))
    for row, k in enumerate(equations.first_order):
        B_u[space.states.index(case.model.coordinate_names[k])] = G[row]
    return space, B_u, actuators


def design_lqr(case, seat_acc=1.0, travel=0.05, actuator=None) -> dict:
    """The LQR gain of the module docstring; `actuator` defaults to the smallest force limit."""
    space, B_u, actuators = plant(case)
    names = case.model.parameters.names
    limits = [case.p[names.index(f"{a[:-len('_actuator')]}_act_force_limit")] for a in actuators]
    actuator = float(min(limits)) if actuator is None else float(actuator)
    for label, value in (("--seat-acc", seat_acc), ("--travel", travel),
                         ("--actuator", actuator)):
        if not (np.isfinite(value) and value > 0):
            raise InputError(f"{label} must be a positive acceptable rms, got {value}")
    rows, weights = [], []
    if "seat_acc_y" in space.outputs:
        rows.append(space.C[space.outputs.index("seat_acc_y")])
        weights.append(1 / seat_acc ** 2)
    for name in actuators:
        unit = name[:-len("_actuator")]
        rows.append(space.C[space.outputs.index(f"{unit}_deflection")])
        weights.append(1 / travel ** 2)
        force = np.zeros(len(space.states))
        force[space.states.index(name)] = 1.0
        rows.append(force)
        weights.append(1 / actuator ** 2)
    C = np.array(rows)
    Q = C.T @ np.diag(weights) @ C
    R = np.eye(len(actuators)) / actuator ** 2
    try:
        P = scipy.linalg.solve_continuous_are(space.A, B_u, Q, R)
    except (np.linalg.LinAlgError, ValueError) as error:
        raise InputError(f"{case.vehicle.name}: no stabilising LQR solution ({error})") \
            from None
    K = np.linalg.solve(R, B_u.T @ P)
    open_poles = np.linalg.eigvals(space.A)
    closed_poles = np.linalg.eigvals(space.A - B_u @ K)
    # the terrain reference: the configuration the vehicle rests in on the elevations under
    # its contacts, x = -A^-1 B_z z (components/active.py)
    contacts = len(space.input_x)
    S = -np.linalg.solve(space.A, space.B[:, :contacts])
    return {"K": K, "states": list(space.states), "actuators": actuators,
            "S": S, "terrain": list(space.inputs[:contacts]),
            "weights": {"seat_acc_m_s2": seat_acc, "travel_m": travel, "actuator_n": actuator},
            "open_loop_poles": open_poles, "closed_loop_poles": closed_poles,
            "A": space.A, "B": B_u}


def write_gain(gain: dict, path, force=False, provenance: dict | None = None):
    """The gain file: K, states, actuators (what components.active.read_gain reads), the
    design's weights and poles, and where it came from; .npz, .mat or .toml (text)."""
    from .io.files import written
    path = Path(path)
    check_gain_target(path, force)
    extra = {"weights": json.dumps(gain["weights"]), "provenance": json.dumps(provenance or {})}
    with written(path) as scratch:
        if path.suffix == ".npz":
            np.savez(scratch, K=gain["K"], states=np.array(gain["states"]),
                     actuators=np.array(gain["actuators"]), S=gain["S"],
                     terrain=np.array(gain["terrain"]), **extra)
        elif path.suffix == ".mat":
            import scipy.io
            text = lambda names: np.array(names, dtype=object)
            scipy.io.savemat(scratch, {"K": gain["K"], "states": text(gain["states"]),
                                       "actuators": text(gain["actuators"]), "S": gain["S"],
                                       "terrain": text(gain["terrain"]), **extra})
        else:
            Path(scratch).write_text(_toml(gain, extra))
    return path


def check_gain_target(path, force=False):
    from .io.archive import check_writable
    path = Path(path)
    check_writable(path, "--out")
    if path.suffix not in GAIN_SUFFIXES:
        raise InputError(f"--out {path}: a gain file ends in {', '.join(GAIN_SUFFIXES)}")
    if path.exists() and not force:
        raise InputError(f"--out {path} exists: give --force to replace it")


def _toml(gain, extra) -> str:
    strings = lambda names: "[" + ", ".join(json.dumps(n) for n in names) + "]"
    matrix = lambda M: ",\n".join("  [" + ", ".join(repr(float(v)) for v in row) + "]"
                                  for row in M)
    return (f"# LQR gain written by `ridsim control design` (ridsim_sym/control.py): "
            f"u = -K (x - x_ref - S z), z the elevation under the terrain contacts\n"
            f"weights = {json.dumps(extra['weights'])}\n"
            f"provenance = {json.dumps(extra['provenance'])}\n"
            f"actuators = {strings(gain['actuators'])}\n"
            f"states = {strings(gain['states'])}\n"
            f"terrain = {strings(gain['terrain'])}\n"
            f"K = [\n{matrix(gain['K'])},\n]\n"
            f"S = [\n{matrix(gain['S'])},\n]\n")
