"""ridsim_sym: ride dynamics of wheeled and tracked off-road vehicles.

A Modelica-style equation library compiled via CasADi, after A. Dhir's RIDSIM (Concordia, 1993).
Components declare coordinates, energies and force elements symbolically; the kernel forms the
Lagrangian equations, the static equilibrium, the linearisation and the IDAS integration.
"""
from .errors import RidsimError, InputError, SolveError

__version__ = "0.1.0"
__all__ = ["RidsimError", "InputError", "SolveError", "__version__"]
