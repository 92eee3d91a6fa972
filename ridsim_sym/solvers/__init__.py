"""Solvers that take any assembled model: equilibrium, modes, linearisation, simulation."""
from .compiled import CompiledModel, build
from .equilibrium import Equilibrium, static_equilibrium
from .linear import StateSpace, linearize
from .modes import Modes, natural_modes
from .simulate import Result, simulate

__all__ = ["CompiledModel", "build", "Equilibrium", "static_equilibrium", "Modes",
           "natural_modes", "Result", "simulate", "StateSpace", "linearize"]
