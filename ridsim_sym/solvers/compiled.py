"""A model compiled once and evaluated for any parameter vector."""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..core import Equations, assemble, compile_functions
from ..core.model import Model


@dataclass
class CompiledModel:
    equations: Equations
    functions: dict[str, ca.Function]
    build_info: dict
    _integrators: dict = field(default_factory=dict, repr=False)

    @property
    def parameters(self):
        return self.equations.model.parameters

    @property
    def coordinate_names(self):
        return self.equations.coordinate_names

    @property
    def output_names(self):
        return self.equations.output_names

    @property
    def n(self):
        return len(self.coordinate_names)

    def p(self, overrides=None) -> np.ndarray:
        return self.parameters.values(overrides)

    def integrator(self, n_points: int, dt: float, options: dict) -> ca.Function:
        """An IDAS integrator over the local grid dt, 2 dt, ..., n_points dt (reused by segments)."""
        key = (n_points, round(dt, 12), tuple(sorted(options.items())))
        if key not in self._integrators:
            grid = dt * np.arange(1, n_points + 1)
            self._integrators[key] = ca.integrator("ride", "idas", self.functions["dae"], 0.0,
                                                   grid, dict(options))
        return self._integrators[key]


def build(model: Model) -> CompiledModel:
    """Assemble the Lagrangian equations of `model` and compile every function the solvers need."""
    start = time.perf_counter()
    equations = assemble(model)
    assembled = time.perf_counter()
    functions = [equations.dae_function(), equations.mass_function(), equations.static_function(),
                 equations.linear_function(), equations.secant_function(),
                 equations.outputs_function(), equations.energy_function()]
    compiled, info = compile_functions(functions, differentiable=("dae",))
    info["assemble_s"] = assembled - start
    info["build_s"] = time.perf_counter() - start
    return CompiledModel(equations, compiled, info)
