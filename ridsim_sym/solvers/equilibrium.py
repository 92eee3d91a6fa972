"""Static equilibrium by Newton's method with the exact Jacobian (thesis secs 2.5-2.6).

RIDSIM settles the vehicle from its zero-force configuration (all springs at free length) by an
iterative secant-stiffness method; here Newton with the exact symbolic Jacobian and a
backtracking line search does the same job to machine precision, and the residual is reported.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SolveError


@dataclass
class Equilibrium:
    q: np.ndarray
    residual: float          # max |F| at the solution, N or N m
    iterations: int
    coordinate_names: list[str]

    def as_dict(self):
        return dict(zip(self.coordinate_names, self.q.tolist()))


# Where the residual stops falling for rounding: a heavy vehicle's generalised forces are sums of
# terms of 1e5 N, whose rounding is some 1e-10 N, so the absolute tolerance (1e-9 N) can be out
# of reach by a few ulps, depending on the order of the sums. A Newton step that no backtracking
# makes reduce the residual, with the residual below ROUNDING_FLOOR (N or N m), is that
# solution, to machine precision; one that cannot reduce a larger residual is a kink Newton
# cannot pass (a contact switching on and off), and still fails.
ROUNDING_FLOOR = 1e-6


def static_equilibrium(model, p, q0=None, t=0.0, tol=1e-9, max_iter=100) -> Equilibrium:
    """Solve F(t, q, 0, p) = 0 starting from q0 (default: the zero-force configuration q = 0):
    to a residual below `tol`, or to where rounding stops it (ROUNDING_FLOOR)."""
    static = model.functions["static_residual"]
    q = np.zeros(model.n) if q0 is None else np.array(q0, dtype=float)

    def evaluate(q):
        residual, jacobian = static(t, q, p)
        return np.array(residual).ravel(), np.array(jacobian)

    residual, jacobian = evaluate(q)
    for iteration in range(1, max_iter + 1):
        norm = np.max(np.abs(residual))
        if not (np.isfinite(norm) and np.all(np.isfinite(jacobian))):
            raise SolveError("static equilibrium: the equations are not finite at the start or "
                             "an iterate (a contact exactly at zero deflection has an infinite "
                             "derivative: start from the estimated static deflections)", partial=q)
        if norm < tol:
            return Equilibrium(q, float(norm), iteration - 1, model.coordinate_names)
        try:
            step = np.linalg.solve(jacobian, -residual)
        except np.linalg.LinAlgError:
            step = np.linalg.lstsq(jacobian, -residual, rcond=None)[0]
        # Backtrack on the residual norm: contact forces switch on and off (max(0, .)), and a
        # full step from the unloaded configuration can overshoot into lift-off.
        alpha, reduced = 1.0, False
        while alpha > 1e-6 and not reduced:
            trial = q + alpha * step
            trial_residual, trial_jacobian = evaluate(trial)
            reduced = np.max(np.abs(trial_residual)) < (1 - 1e-4 * alpha) * norm
            alpha *= 0.5
        if not reduced and norm < ROUNDING_FLOOR:
            return Equilibrium(q, float(norm), iteration - 1, model.coordinate_names)
        q, residual, jacobian = trial, trial_residual, trial_jacobian
    norm = float(np.max(np.abs(residual)))
    if norm < tol:
        return Equilibrium(q, norm, max_iter, model.coordinate_names)
    worst = model.coordinate_names[int(np.argmax(np.abs(residual)))]
    raise SolveError(f"static equilibrium did not converge in {max_iter} Newton iterations: "
                     f"residual {norm:.3g} in the equation of {worst}", partial=q)
