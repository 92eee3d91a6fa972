"""A model compiled once and evaluated for any parameter vector.

What runs many times is compiled to C: the integrator's system and its Jacobian (the explicit ODE
for CVODES, built with the model; the DAE for IDAS, in a second library on first use) and the
named outputs, evaluated at every output point. What runs a few times per case (the static
residual and its Jacobian, the linearisation, the secant matrix, the mass matrix, the energy)
runs on CasADi's virtual machine, which keeps the compile to what pays for itself.

No course is compiled in (components/terrain.py): the C kernels read the process's installed
course, and a CompiledModel installs its own whenever one of its functions is taken from
`functions` or `system`, so models of one vehicle on different courses share a library and can
be used in turn. A Function kept from one model and called after another model's was taken
reads the other's course: take it again.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..components.terrain import Profile
from ..core import Equations, assemble, compile_functions
from ..core.model import Model

SYSTEMS = {"cvodes": "ode", "idas": "dae"}


class CourseFunctions(dict):
    """A model's functions by name; taking one installs the model's course (Profile.install)."""

    def __init__(self, functions, course: Profile | None):
        super().__init__(functions)
        self.course = course

    def __getitem__(self, name) -> ca.Function:
        if self.course is not None:
            self.course.install()
        return super().__getitem__(name)

    def get(self, name, default=None):
        return self[name] if name in self else default


@dataclass
class CompiledModel:
    equations: Equations
    functions: CourseFunctions
    build_info: dict
    _integrators: dict = field(default_factory=dict, repr=False)
    _subsets: dict = field(default_factory=dict, repr=False)

    @property
    def course(self) -> Profile | None:
        """The course the model runs on (None: a model whose equations read no terrain)."""
        return self.functions.course

    def install(self):
        """Make the model's course the one the C kernels read (for Functions formed from
        `equations` rather than taken from `functions`)."""
        if self.course is not None:
            self.course.install()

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

    def system(self, kind: str) -> ca.Function:
        """The compiled system integrator `kind` solves ("ode" or "dae" Function), compiling the
        DAE's library when it is first asked for."""
        name = SYSTEMS[kind]
        if name not in self.functions:
            jacobian = (self.equations.dae_jacobian() if name == "dae"
                        else self.equations.ode_jacobian())
            compiled, info = compile_functions([getattr(self.equations, f"{name}_function")()],
                                               jacobians=[jacobian],
                                               label=f"{self.equations.model.name}: the {name} "
                                                     f"for {kind}")
            self.functions.update(compiled)
            self.build_info.setdefault("libraries", []).append(info)
        return self.functions[name]             # (installs the course)

    def outputs_subset(self, names: tuple) -> ca.Function:
        """The outputs `names` alone: compiled where the model was built with that set
        (build's `subsets`), else on the VM (built once per set). What a run that wants only
        its metrics evaluates instead of the compiled full set (the ride metrics'
        accelerations are a few dozen operations of q, qd and qdd; the full set carries every
        contact and the track's loop again)."""
        self.install()
        if names not in self._subsets:
            compiled = self.functions.get(subset_name(self.build_info, names))
            self._subsets[names] = compiled or self.equations.outputs_function(list(names))
        return self._subsets[names]

    def integrator(self, kind: str, n_points: int, dt: float, options: dict) -> ca.Function:
        """A SUNDIALS integrator over the local grid dt, 2 dt, ..., n_points dt (reused by
        segments): "idas" on the DAE, "cvodes" on the explicit ODE, each with the kernel's
        Jacobian."""
        key = (kind, n_points, round(dt, 12), tuple(sorted(options.items())))
        self.install()
        if key not in self._integrators:
            grid = dt * np.arange(1, n_points + 1)
            self._integrators[key] = ca.integrator("ride", kind, self.system(kind), 0.0, grid,
                                                   dict(options))
        return self._integrators[key]


def build(model: Model, label: str | None = None, compile_c: bool = True,
          course: Profile | None = None, subsets=()) -> CompiledModel:
    """Assemble the Lagrangian equations of `model`; compile the explicit ODE, its Jacobian, the
    outputs and the output `subsets` (tuples of output names: what outputs_subset serves
    compiled; names the model lacks are left out) into one cached library, and keep the rest
    on the VM. `label`: what the compile announcement calls the model (default its name);
    compile_c=False: all on the VM (statics and modes need nothing compiled); `course`: the
    course the model was declared on, installed whenever a function is taken."""
    start = time.perf_counter()
    equations = assemble(model)
    assembled = time.perf_counter()
    subsets = [tuple(n for n in names if n in equations.output_names) for names in subsets]
    subsets = [names for names in subsets if names]
    extra = [equations.outputs_function(list(names), f"outputs_subset_{k}")
             for k, names in enumerate(subsets)]
    compiled, info = compile_functions([equations.ode_function(), equations.outputs_function(),
                                        *extra], jacobians=[equations.ode_jacobian()],
                                       label=label or model.name, vm=not compile_c)
    info["subsets"] = {f"outputs_subset_{k}": list(names) for k, names in enumerate(subsets)}
    functions = {f.name(): f for f in (equations.mass_function(), equations.static_function(),
                                       equations.linear_function(), equations.secant_function(),
                                       equations.energy_function())}
    functions.update(compiled)
    info["assemble_s"] = assembled - start
    info["build_s"] = time.perf_counter() - start
    return CompiledModel(equations, CourseFunctions(functions, course), info)


def subset_name(build_info: dict, names: tuple) -> str | None:
    """The name of the compiled function of the output set `names` (build's `subsets`), if any."""
    return next((name for name, listed in build_info.get("subsets", {}).items()
                 if tuple(listed) == tuple(names)), None)
