"""The static solution's stopping rule (solvers/equilibrium.py): a residual at the rounding of
large forces counts as converged, a kink Newton cannot pass does not."""
import numpy as np
import pytest

from ridsim_sym.errors import SolveError
from ridsim_sym.solvers import static_equilibrium


class Mock:
    """A two-coordinate 'vehicle': F(q) = K (q - q*) plus what `extra(q)` adds."""
    coordinate_names = ["y_h", "theta_h"]
    n = 2

    def __init__(self, extra):
        K = np.diag([1e6, 4e6])
        target = np.array([-0.08, 0.003])
        self.functions = {"static_residual": lambda t, q, p: (K @ (q - target) + extra(q), K)}


def test_a_residual_at_the_rounding_of_large_forces_is_the_solution():
    """A residual that cannot fall below 1e-8 N (rounding noise of 1e5 N sums, as the
    six-wheel example met): the absolute 1e-9 N is out of reach, Newton's step is at 1e-14 m,
    and that is the static solution."""
    noise = lambda q: 1e-8 * np.sin(1e15 * q)          # deterministic, not smaller near q*
    settled = static_equilibrium(Mock(noise), p=None)
    assert settled.q == pytest.approx([-0.08, 0.003], abs=1e-13)
    assert 1e-9 < settled.residual < 1e-7


def test_a_kink_newton_cannot_pass_still_fails():
    """A residual of 1 N that no small step removes (a force switching on at the solution) is
    not rounding: the solve fails and says where."""
    kink = lambda q: np.array([1.0 if q[0] > -0.08 else -1.0, 0.0])
    with pytest.raises(SolveError, match="did not converge.*y_h"):
        static_equilibrium(Mock(kink), p=None, max_iter=30)
