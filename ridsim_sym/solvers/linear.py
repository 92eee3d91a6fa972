"""The linearised model at a static equilibrium, as a product: second-order matrices, the
first-order state space, frequency responses.

With x = [q; qd], inputs u = [z; dz/dt] (the model's CallInputs: the terrain elevation under
each contact and its rate) and outputs y (every named output, as deviations from their static
values):
    M qdd + C qd + K q = F_u u                  (C = -dF/dqd, K = -dF/dq or the secant matrix)
    x' = A x + B u,   A = [0 I; -M^-1 K  -M^-1 C],   B = [0; M^-1 F_u]
    y  = C_y x + D u, with qdd eliminated:  C_y = Y_x [I 0; 0 I; -M^-1 K  -M^-1 C],
                                            D   = Y_u + Y_qdd M^-1 F_u.
The frequency response H(w) = C_y (iw - A)^-1 B + D; over one terrain profile met by every
contact in turn (`profile_response`), the contact at abscissa x_k sees it delayed by
(x_front - x_k) / V. What the track's spans take from the terrain between the wheels is not an
input (the track loop looks the terrain up itself): on a tracked vehicle the inputs are the
wheels', sprocket's and idler's.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..errors import InputError
from ..io.files import written


FRF_BATCH = 256       # frequencies solved at once by frf (bounds the stacked matrices' memory)


@dataclass
class StateSpace:
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    M: np.ndarray                # the second-order form
    damping: np.ndarray
    K: np.ndarray
    stiffness: str               # "tangent" or "secant"
    states: list[str]
    inputs: list[str]
    outputs: list[str]
    state_units: list[str]
    input_units: list[str]
    output_units: list[str]
    input_x: np.ndarray          # abscissa (m) where each elevation input acts, at equilibrium
    # None: x' = A x + B u. Else the descriptor form E x' = A x + B u (elevation inputs only,
    # with outputs that feel the elevation's rate at once: elevation_only)
    E: np.ndarray | None = None
    with_rates: bool = True      # inputs u = [z; dz/dt]; False: u = z alone

    def frf(self, omega) -> np.ndarray:
        """H(i omega): outputs x inputs x frequencies (omega in rad/s)."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        n = self.A.shape[0]
        E = np.eye(n) if self.E is None else self.E
        H = np.empty((self.C.shape[0], self.B.shape[1], omega.size), dtype=complex)
        for start in range(0, omega.size, FRF_BATCH):     # one LAPACK call per batch
            w = omega[start:start + FRF_BATCH]
            X = np.linalg.solve(1j * w[:, None, None] * E - self.A, self.B)
            H[:, :, start:start + w.size] = np.moveaxis(self.C @ X + self.D, 0, -1)
        return H

    def select(self, outputs) -> "StateSpace":
        """The same model with only the named outputs (in that order)."""
        missing = [name for name in outputs if name not in self.outputs]
        if missing:
            from ..core.parameters import unknown_name_message
            raise InputError(unknown_name_message("output", missing[0], self.outputs))
        rows = [self.outputs.index(name) for name in outputs]
        return replace(self, C=self.C[rows], D=self.D[rows], outputs=list(outputs),
                       output_units=[self.output_units[k] for k in rows])

    def elevation_only(self) -> "StateSpace":
        """The terrain elevation under each contact as the only inputs, its rate folded in.

        From x' = A x + B_z z + B_r z', y = C x + D_z z + D_r z', the state x~ = x - B_r z
        gives x~' = A x~ + (B_z + A B_r) z and y = C x~ + (D_z + C B_r) z + D_r z'. Where no
        output feels the rate at once (D_r = 0: a hull's or seat's accelerations over
        Newtonian stations) that is an ordinary state space. Otherwise (a wheel's acceleration
        does) the term D_r z' is kept exactly in descriptor form, two states per contact:
            E = diag(I, [[0, I], [0, 0]]),  A_e = diag(A, I),  B_e = [B_z + A B_r; 0; -I],
            C_e = [C, D_r, 0],  D_e = D_z + C B_r
        (rows: x~' = A x~ + B' z;  w2' = w1;  0 = w2 - z, so that w2 = z and w1 = z')."""
        if not self.with_rates:
            return self
        k = len(self.input_x)
        B_z, B_r = self.B[:, :k], self.B[:, k:]
        D_z, D_r = self.D[:, :k], self.D[:, k:]
        B, D = B_z + self.A @ B_r, D_z + self.C @ B_r
        names, units = self.inputs[:k], self.input_units[:k]
        scale = max(np.abs(self.D).max(initial=0.0), np.abs(self.C).max(initial=0.0), 1.0)
        if np.abs(D_r).max(initial=0.0) <= 1e-12 * scale:
            return replace(self, B=B, D=D, inputs=names, input_units=units, with_rates=False)
        n = self.A.shape[0]
        zero, one = np.zeros((k, k)), np.eye(k)
        E = np.block([[np.eye(n), np.zeros((n, 2 * k))],
                      [np.zeros((k, n)), zero, one], [np.zeros((k, n)), zero, zero]])
        A = np.block([[self.A, np.zeros((n, 2 * k))],
                      [np.zeros((2 * k, n)), np.eye(2 * k)]])
        return replace(
            self, E=E, A=A, B=np.vstack([B, np.zeros((k, k)), -one]),
            C=np.hstack([self.C, D_r, np.zeros_like(D_r)]), D=D, inputs=names,
            input_units=units, with_rates=False,
            states=self.states + [f"{name}_rate" for name in names] + list(names),
            state_units=self.state_units + [f"{u}/s" for u in units] + list(units))

    def profile_response(self, omega, speed) -> np.ndarray:
        """Outputs per unit elevation of one terrain profile met by every contact in turn at
        `speed` (m/s): sum over contacts of (H_z + i w H_z') e^{-i w tau_k}; outputs x
        frequencies."""
        if not speed > 0:
            raise InputError(f"the speed must be positive for a profile response, got {speed}")
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        H = self.frf(omega)
        k = len(self.input_x)
        delay = (self.input_x.max() - self.input_x) / speed
        phase = np.exp(-1j * np.outer(delay, omega))                       # contacts x freq
        per_elevation = H[:, :k, :] + (1j * omega * H[:, k:, :] if self.with_rates else 0)
        return np.einsum("ikw,kw->iw", per_elevation, phase)

    def as_arrays(self) -> dict:
        """Everything as numpy arrays (names as string arrays): for .npz and .mat files."""
        text = lambda names: np.array(names, dtype=object)
        descriptor = {} if self.E is None else {"E": self.E}
        return {**descriptor, "A": self.A, "B": self.B, "C": self.C, "D": self.D, "M": self.M,
                "C_damping": self.damping, "K": self.K, "stiffness": self.stiffness,
                "states": text(self.states), "inputs": text(self.inputs),
                "outputs": text(self.outputs), "state_units": text(self.state_units),
                "input_units": text(self.input_units), "output_units": text(self.output_units),
                "input_x": self.input_x}

    def to_mat(self, path):
        """MATLAB's .mat file (scipy.io.savemat): A, B, C, D, M, C_damping, K and the names."""
        if not str(path).endswith(".mat"):
            raise InputError(f"{path}: a .mat file name ends in .mat")
        self.save(path)

    def to_control(self):
        """A python-control StateSpace with the state, input and output names (the `control`
        extra: pip install 'ridsim_sym[control]')."""
        try:
            import control
        except ImportError:
            raise InputError("StateSpace.to_control needs python-control: pip install "
                             "'ridsim_sym[control]' (or control)") from None
        if self.E is not None:
            raise InputError("this elevation-only model is in descriptor form (an output feels "
                             "the elevation's rate at once), which python-control does not "
                             "take: select outputs that do not (select), or keep the rate "
                             "inputs")
        return control.ss(self.A, self.B, self.C, self.D, states=self.states,
                          inputs=self.inputs, outputs=self.outputs)

    def save(self, path):
        """Write to `path`: .mat (scipy.io.savemat: MATLAB opens it; names as cell arrays),
        .npz, or .h5 (one data set per matrix, names as string data sets, units and the
        stiffness as attributes)."""
        with written(path) as scratch:           # whole or not at all (a full disk)
            self._write(str(path), str(scratch))

    def _write(self, path, scratch):
        arrays = self.as_arrays()
        text = {k: v.astype(str) for k, v in arrays.items()
                if isinstance(v, np.ndarray) and v.dtype == object}
        if path.endswith(".mat"):
            import scipy.io
            scipy.io.savemat(scratch, arrays, oned_as="column")
        elif path.endswith(".npz"):
            np.savez(scratch, **{**arrays, **text})
        elif path.endswith(".h5"):
            import h5py
            with h5py.File(scratch, "w") as archive:
                for name, value in arrays.items():
                    if name in text:
                        archive[name] = np.array(text[name], dtype=h5py.string_dtype())
                    elif isinstance(value, np.ndarray):
                        archive[name] = value
                archive.attrs["stiffness"] = self.stiffness
                archive.attrs["description"] = ("x' = A x + B u, y = C x + D u about the static "
                                                "equilibrium (ridsim_sym.solvers.linear)")
        else:
            raise InputError(f"--out {path}: the file name must end in .mat, .npz or .h5")


def linearize(model, p, q_eq, stiffness="tangent", t=0.0) -> StateSpace:
    """The StateSpace of compiled `model` with parameters p at the static equilibrium q_eq."""
    if stiffness not in ("tangent", "secant"):
        raise InputError(f"unknown stiffness {stiffness!r} (use tangent or secant)")
    n = model.n
    zeros = np.zeros(n)
    M, K, damping = (np.array(a) for a in model.functions["linear"](t, q_eq, zeros, p))
    if stiffness == "secant":
        K = np.array(model.functions["secant"](t, q_eq, p))
    if "inputs" not in model.functions:
        model.functions["inputs"] = model.equations.input_function()
    F_u, Y_u, Y_x, where, R_u = (np.array(a) for a in
                                 model.functions["inputs"](t, q_eq, zeros, zeros, p))
    Minv = np.linalg.inv(M)
    A, accel, rates_qdd, keep = state_matrix(model, p, q_eq, M, K, damping, t)
    kinematic_u = rates_qdd @ Minv @ F_u
    first = model.equations.first_order
    kinematic_u[first] += R_u.reshape(len(first), F_u.shape[1])
    B = np.vstack([kinematic_u, Minv @ F_u])[keep]
    Y_q, Y_qd, Y_qdd = Y_x[:, :n], Y_x[:, n:2 * n], Y_x[:, 2 * n:]
    C = (np.hstack([Y_q, Y_qd]) + Y_qdd @ accel)[:, keep]
    D = Y_u + Y_qdd @ Minv @ F_u
    equations = model.equations
    coordinates = equations.model.coordinates
    entries = equations.model.inputs
    outputs = list(equations.model.outputs.values())
    return StateSpace(
        A, B, C, D, M, damping, K, stiffness, state_names(coordinates, keep),
        [e.name for e in entries] + [f"{e.name}_rate" for e in entries],
        [o.name for o in outputs],
        [([c.unit for c in coordinates] + [f"{c.unit}/s" for c in coordinates])[k]
         for k in keep],
        [e.unit for e in entries] + [f"{e.unit}/s" for e in entries],
        [o.unit for o in outputs], where.ravel())


def state_matrix(model, p, q_eq, M, K, damping, t=0.0):
    """x' = A x at the static equilibrium q_eq, with x = [q; qd] less the unused velocity slots
    of the first-order states (core Coordinate.first_order), whose rows are their rates'
    gradients G_x + G_qdd qdd_x. Returns (A, qdd by the full [q; qd], the first-order rows'
    d rate/d qdd in the full row space (zeros elsewhere), the kept indices of [q; qd])."""
    n = model.n
    Minv = np.linalg.inv(M)
    accel = np.hstack([-Minv @ K, -Minv @ damping])                # qdd by x
    kinematic = np.hstack([np.zeros((n, n)), np.eye(n)])
    rates_qdd = np.zeros((n, n))
    first = model.equations.first_order
    if first:
        zeros = np.zeros(n)
        G = np.array(model.functions["rates"](t, q_eq, zeros, zeros, p)) \
            if "rates" in model.functions else \
            np.array(model.equations.rate_function()(t, q_eq, zeros, zeros, p))
        kinematic[first] = G[:, :2 * n] + G[:, 2 * n:] @ accel
        rates_qdd[first] = G[:, 2 * n:]
    keep = [k for k in range(2 * n) if k - n not in first]
    A = np.vstack([kinematic, accel])[np.ix_(keep, keep)]
    return A, accel, rates_qdd, keep


def state_names(coordinates, keep) -> list[str]:
    """The names of the kept entries of [q; qd] (state_matrix)."""
    names = [c.name for c in coordinates] + [f"{c.name}_d" for c in coordinates]
    return [names[k] for k in keep]
