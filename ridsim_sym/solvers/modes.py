"""Linearisation at a static equilibrium: natural frequencies and mode shapes.

Undamped modes solve K phi = w^2 M phi with K either the tangent stiffness -dF/dq (exact
linearisation) or the thesis's secant "iterative stiffness" matrix (eqs 2.79-2.89), which RIDSIM
published; damped eigenvalues come from the full first-order system with C = -dF/dqd.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from ..errors import InputError


UNSTABLE_TOLERANCE = 1e-9      # of the largest |omega^2|: what rounding can make negative


@dataclass
class Modes:
    coordinate_names: list[str]
    stiffness: str                 # "tangent" or "secant"
    f_hz: np.ndarray               # undamped natural frequencies, ascending
    shapes: np.ndarray             # columns: mass-normalised mode shapes (phi^T M phi = 1)
    dominant: list[str]            # coordinate holding the largest share of each mode's energy
    damped_f_hz: np.ndarray        # damped natural frequencies of the oscillatory modes
    damping_ratio: np.ndarray
    mass: np.ndarray               # M at the equilibrium, the metric the shapes are normalised in
    # each undamped mode's own damping ratio, phi_k^T C phi_k / (2 omega_k) (the diagonal of the
    # modal damping matrix: exact for proportional damping, close for light damping); NaN at
    # 0 Hz
    modal_damping_ratio: np.ndarray | None = None

    def as_list(self):
        rows = []
        for k in range(len(self.f_hz)):
            shape = self.shapes[:, k]
            rows.append({"f_hz": float(self.f_hz[k]), "dominant": self.dominant[k],
                         "shape": shape.tolist(),
                         "shape_unit_max": (shape / shape[np.argmax(np.abs(shape))]).tolist()})
        return rows

    def paired_with(self, other: Modes) -> tuple[np.ndarray, np.ndarray]:
        """For each of these modes, the index of the mode of `other` (same coordinates and mass
        matrix) with the same shape, and the pair's modal assurance criterion: the one-to-one
        assignment maximising the summed MAC, here in the mass metric, (phi^T M psi)^2 for
        mass-normalised shapes (metres and radians do not mix in it). Pairing by rank fails
        where the two stiffnesses order close modes differently."""
        mac = (self.shapes.T @ self.mass @ other.shapes) ** 2
        rows, columns = scipy.optimize.linear_sum_assignment(mac, maximize=True)
        return columns, mac[rows, columns]



class UnstableEquilibrium(InputError):
    """The static solution is a maximum of the energy along `coordinate` (the mode that
    dominates the negative stiffness): nothing holds the model there."""

    def __init__(self, message, coordinate):
        super().__init__(message)
        self.coordinate = coordinate

def natural_modes(model, p, q_eq, stiffness="tangent", t=0.0) -> Modes:
    if stiffness not in ("tangent", "secant"):
        raise InputError(f"unknown stiffness {stiffness!r} (use tangent or secant)")
    from .linear import state_matrix
    qd0 = np.zeros(model.n)
    M_all, K_tangent, C_all = (np.array(a) for a in model.functions["linear"](t, q_eq, qd0, p))
    K_all = (K_tangent if stiffness == "tangent"
             else np.array(model.functions["secant"](t, q_eq, p)))
    # the undamped modes are the mechanical coordinates' (first-order states: a valve, a
    # filter, have no inertia and no stiffness); the damped eigenvalues are the whole system's
    first = set(model.equations.first_order)
    mechanical = [k for k in range(model.n) if k not in first]
    names = [model.coordinate_names[k] for k in mechanical]
    M, K, C = (a[np.ix_(mechanical, mechanical)] for a in (M_all, K_all, C_all))
    K_sym = 0.5 * (K + K.T)
    w2, phi = scipy.linalg.eigh(K_sym, M)        # mass-normalised: phi^T M phi = I
    energy_share = phi * (M @ phi)
    dominant = [names[int(np.argmax(np.abs(energy_share[:, k])))] for k in range(len(w2))]
    # a negative eigenvalue beyond rounding is an unstable equilibrium, not a 0 Hz mode
    unstable = np.flatnonzero(w2 < -UNSTABLE_TOLERANCE * max(np.abs(w2).max(), 1.0))
    if unstable.size:
        k = int(unstable[0])
        raise UnstableEquilibrium(f"unstable equilibrium: mode {k + 1} ({dominant[k]}) has "
                                  f"negative {stiffness} stiffness (omega^2 = {w2[k]:.3g} "
                                  "1/s^2)", dominant[k])
    f_hz = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
    # Damped: x' = A x with x = [q; qd] (solvers.linear.state_matrix).
    A = state_matrix(model, p, q_eq, M_all, K_tangent, C_all, t)[0]
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 1e-9]
    lam = lam[np.argsort(np.abs(lam))]
    omega = 2 * np.pi * f_hz
    modal = np.einsum("ik,ij,jk->k", phi, C, phi)
    with np.errstate(divide="ignore", invalid="ignore"):
        modal_zeta = np.where(omega > 0, modal / (2 * omega), np.nan)
    return Modes(names, stiffness, f_hz, phi, dominant,
                 lam.imag / (2 * np.pi), -lam.real / np.abs(lam), M, modal_zeta)
