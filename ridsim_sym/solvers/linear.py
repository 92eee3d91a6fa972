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

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..io.files import written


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

    def frf(self, omega) -> np.ndarray:
        """H(i omega): outputs x inputs x frequencies (omega in rad/s)."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        n = self.A.shape[0]
        H = np.empty((self.C.shape[0], self.B.shape[1], omega.size), dtype=complex)
        for k, w in enumerate(omega):
            H[:, :, k] = self.C @ np.linalg.solve(1j * w * np.eye(n) - self.A, self.B) + self.D
        return H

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
        return np.einsum("ikw,kw->iw", H[:, :k, :] + 1j * omega * H[:, k:, :], phase)

    def as_arrays(self) -> dict:
        """Everything as numpy arrays (names as string arrays): for .npz and .mat files."""
        text = lambda names: np.array(names, dtype=object)
        return {"A": self.A, "B": self.B, "C": self.C, "D": self.D, "M": self.M,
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
    F_u, Y_u, Y_x, where = (np.array(a) for a in
                            model.functions["inputs"](t, q_eq, zeros, zeros, p))
    Minv = np.linalg.inv(M)
    accel = np.hstack([-Minv @ K, -Minv @ damping])                # qdd by x
    A = np.block([[np.zeros((n, n)), np.eye(n)], [accel]])
    B = np.vstack([np.zeros((n, F_u.shape[1])), Minv @ F_u])
    Y_q, Y_qd, Y_qdd = Y_x[:, :n], Y_x[:, n:2 * n], Y_x[:, 2 * n:]
    C = np.hstack([Y_q, Y_qd]) + Y_qdd @ accel
    D = Y_u + Y_qdd @ Minv @ F_u
    equations = model.equations
    coordinates = equations.model.coordinates
    entries = equations.model.inputs
    outputs = list(equations.model.outputs.values())
    return StateSpace(
        A, B, C, D, M, damping, K, stiffness,
        [c.name for c in coordinates] + [f"{c.name}_d" for c in coordinates],
        [e.name for e in entries] + [f"{e.name}_rate" for e in entries],
        [o.name for o in outputs],
        [c.unit for c in coordinates] + [f"{c.unit}/s" for c in coordinates],
        [e.unit for e in entries] + [f"{e.unit}/s" for e in entries],
        [o.unit for o in outputs], where.ravel())
