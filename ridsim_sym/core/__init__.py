"""The equation kernel: knows mechanics and CasADi, nothing about vehicles."""
from .parameters import Parameter, ParameterSet
from .model import Model, Coordinate, Frame, ForceElement, never_inlined
from .assembly import Equations, assemble
from .compile import compile_functions, compile_count

__all__ = ["Parameter", "ParameterSet", "Model", "Coordinate", "Frame", "ForceElement", "never_inlined",
           "Equations", "assemble", "compile_functions", "compile_count"]
