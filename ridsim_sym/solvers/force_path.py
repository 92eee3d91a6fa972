"""The force path of a run: which force element moves the hull, and how much of the seat's
acceleration each one makes (issue: too harsh at speed).

Every force of the assembled model enters the equations as a generalised force: an element of
deflection d and force f as Q_e = -f grad_q d (a unit split into its spring, stops, damper and
friction when it declares them, ForceElement.parts), a force f at a point r (a contact, the
track at a wheel, a hull contact) as Q_w = (dr/dq)^T f, gravity as -grad_q U. The equations of
motion M(q) qdd = sum_c Q_c + (velocity terms) are linear in the Q_c, so

    qdd = sum_c M^-1 Q_c + M^-1 (velocity terms)

splits the accelerations exactly into one part per force: element c's part of the hull's
vertical and pitch accelerations is the y_h and theta_h rows of M^-1 Q_c, its part of an output
acceleration (the seat's) the output's d/dqdd times M^-1 Q_c. Forces internal to the vehicle
(a torsion bar between hull and arm) push the arm one way and the hull the other; M^-1 carries
both to the hull as the masses share them. The velocity terms (centripetal and Coriolis, the
moving frame) are the remainder, reported as such, so the parts sum to the run's own
acceleration (tested to 1e-9).

A run starts at its static equilibrium, where the parts balance (the springs carry gravity);
`from_rest` subtracts each part's value at the first output point, leaving what each force adds
to the motion (gravity's part then stays near zero).

Shown as forces: the hull's part m_h a_y,c (N) and I_h a_theta,c (N m), which sum to
m_h y_h'' and I_h theta_h'' ("the hull's vertical force and pitch moment"), and the part of
the seat's acceleration in m/s^2. Shares: of a peak, each part's value at the peak's time over
the peak (after the same 25 Hz low-pass, which is linear); of an rms, each part's projection on
the whole, mean(a_c a) / mean(a^2): the shares sum to 1 and a part that fights the others is
negative.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

VELOCITY_TERMS = "velocity terms"
HULL = ("y_h", "theta_h")


@dataclass
class ForcePath:
    """Parts of the accelerations, per contribution (names, with the remainder last)."""

    t: np.ndarray
    names: list            # contribution labels: "torsion1 stops", "contact_wheel1", "gravity"
    hull_force: np.ndarray     # (n_t, n_c): m_h times the part of y_h'' (N)
    pitch_moment: np.ndarray   # (n_t, n_c): I_h times the part of theta_h'' (N m)
    output: np.ndarray         # (n_t, n_c): the part of the output acceleration (m/s^2)
    output_name: str

    UNITS = {"hull_force": "N", "pitch_moment": "N m", "output": "m/s^2"}

    def from_rest(self) -> "ForcePath":
        """Each part less its value at the first output point (the static equilibrium)."""
        return ForcePath(self.t, self.names, self.hull_force - self.hull_force[0],
                         self.pitch_moment - self.pitch_moment[0], self.output - self.output[0],
                         self.output_name)

    def shares(self, signal: np.ndarray, window=None) -> dict:
        """{name: (share of the peak, share of the rms)} of `signal` ((n_t, n_c), e.g. the
        low-passed output parts) over `window` (a mask of t, or all of it)."""
        part = np.ones(self.t.size, bool) if window is None else window
        total = signal.sum(axis=1)
        k = int(np.flatnonzero(part)[np.argmax(np.abs(total[part]))])
        mean_square = np.mean(total[part] ** 2)
        return {name: (float(signal[k, c] / total[k]),
                       float(np.mean(signal[part, c] * total[part]) / mean_square))
                for c, name in enumerate(self.names)}


def contributions(model):
    """(labels, generalised-force columns) of every force in `model` (a core.Model), gravity
    included, as SX expressions of (t, q, qd, p) with the calls still lifted."""
    q = model.q
    labels, columns = [], []
    for element in model.force_elements:
        if not element.applies_force:
            continue
        gradient = ca.jacobian(element.deflection, q).T
        for label, force in (element.parts or {"": element.force}).items():
            labels.append(f"{element.name} {label}".strip())
            columns.append(-gradient * force)
    for name, point, force in model.virtual_work:
        labels.append(name)
        columns.append(ca.mtimes(ca.jacobian(point, q).T, force))
    labels.append("gravity")
    columns.append(-ca.gradient(model.potential_energy, q))
    return labels, ca.horzcat(*columns)


def force_path_function(equations, output="seat_acc_y") -> tuple[list, ca.Function]:
    """(labels, Function (t, q, qd, p) -> (Q columns, M, F, d output / d qdd)) of an assembled
    model (core.assembly.Equations), on CasADi's VM: a diagnostic, evaluated once per output
    point of a finished run."""
    model = equations.model
    labels, Q = contributions(model)
    gain = (ca.jacobian(model.outputs[output].expr, model.qdd) if output in model.outputs
            else ca.SX.zeros(1, model.q.numel()))
    Q, M, F, gain = model.resolve(Q, equations.M, equations.F, gain)
    return labels, ca.Function("force_path", [model.time, model.q, model.qd,
                                              model.parameters.symbols], [Q, M, F, gain])


def force_path(equations, result, p, output="seat_acc_y") -> ForcePath:
    """The force path of a finished run (solvers.Result: t, q, qd, qdd, outputs) of the model
    `equations` at parameters p: each force's part of the hull's vertical and pitch
    accelerations (m_h and I_h times them; zeros for a coordinate the model lacks) and of
    `output` (the seat's vertical acceleration by default), and the velocity terms' part."""
    model = equations.model
    labels, function = force_path_function(equations, output)
    names = model.coordinate_names
    hull = [names.index(h) if h in names else None for h in HULL]
    index = model.parameters.names.index
    masses = np.array([p[index(m)] if m in model.parameters.names else 1.0
                       for m in ("m_h", "I_h")])
    n_t, n_c = result.t.size, len(labels) + 1
    hull_parts, out_parts = np.zeros((n_t, 2, n_c)), np.zeros((n_t, n_c))
    gains = np.zeros((n_t, len(names)))
    for k, t in enumerate(result.t):
        Q, M, F, gain = (np.asarray(v, dtype=float) for v in
                         function(t, result.q[k], result.qd[k], p))
        gains[k] = gain.ravel()
        applied = Q.sum(axis=1)
        columns = np.linalg.solve(M, np.column_stack([Q, F.ravel() - applied]))
        for row, coordinate in enumerate(hull):       # a model without pitch keeps zeros there
            if coordinate is not None:
                hull_parts[k, row] = columns[coordinate] * masses[row]
        out_parts[k] = gain.ravel() @ columns
    if output in result.outputs:      # the output's own velocity products (q' H q') join them
        out_parts[:, -1] += (np.asarray(result.outputs[output])
                             - np.einsum("ij,ij->i", gains, result.qdd))
    return ForcePath(result.t, [*labels, VELOCITY_TERMS], hull_parts[:, 0], hull_parts[:, 1],
                     out_parts, output)


def grouped(path: ForcePath, by) -> ForcePath:
    """The same path with contributions summed by `by(name) -> group label` (e.g. every
    station's torsion bar stops together)."""
    groups = list(dict.fromkeys(by(name) for name in path.names))
    matrix = np.zeros((len(path.names), len(groups)))
    for c, name in enumerate(path.names):
        matrix[c, groups.index(by(name))] = 1.0
    return ForcePath(path.t, groups, path.hull_force @ matrix, path.pitch_moment @ matrix,
                     path.output @ matrix, path.output_name)
