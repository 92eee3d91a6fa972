"""The static solution's stopping rule (solvers/equilibrium.py): a residual at the rounding of
large forces counts as converged, a kink Newton cannot pass does not."""
import numpy as np
import pytest

from ridsim_sym.errors import SolveError
from ridsim_sym.solvers import static_equilibrium


def step_of(size):
    """A force of `size` that changes sign where y_h passes the solution: no y_h makes that
    component smaller than `size`."""
    return lambda q: np.array([size if q[0] > -0.08 else -size, 0.0])


class Mock:
    """A two-coordinate 'vehicle': F(q) = K (q - q*) plus what `extra(q)` adds."""
    coordinate_names = ["y_h", "theta_h"]
    n = 2

    def __init__(self, extra):
        K = np.diag([1e6, 4e6])
        target = np.array([-0.08, 0.003])
        self.functions = {"static_residual": lambda t, q, p: (K @ (q - target) + extra(q), K)}


def test_a_residual_at_the_rounding_of_large_forces_is_the_solution():
    """A residual that no step takes below 2e-8 N (the rounding of 1e5 N sums, as the
    six-wheel example met it): the absolute 1e-9 N is out of reach, no backtracking reduces
    the residual, and that point is the static solution, to 1e-13 m."""
    settled = static_equilibrium(Mock(step_of(2e-8)), p=None)
    assert settled.q == pytest.approx([-0.08, 0.003], abs=1e-13)
    assert 1e-9 < settled.residual < 1e-7


def test_a_kink_newton_cannot_pass_still_fails():
    """The same shape at 1 N (a force switching on at the solution) is not rounding: the solve
    fails and says where."""
    with pytest.raises(SolveError, match="did not converge.*y_h"):
        static_equilibrium(Mock(step_of(1.0)), p=None, max_iter=30)
