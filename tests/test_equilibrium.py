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


def test_the_static_set_up_gives_the_same_bits_every_time():
    """pipeline.equilibrium writes what it finds (the zero-force c.g. height, the stops' places,
    the track's loop length) into the case's parameters; a second set-up of the same case
    starts from the prepared values again and lands on the same bits, so that a run, or a
    limit search's runs at several speeds, does not depend on what ran before it in the
    process (started from its own result it landed within its tolerance, 1e-10 away, and a
    run at rtol 1e-3 followed those bits: LETE48's seat peak by 0.9 %)."""
    from ridsim_sym import pipeline
    case = pipeline.prepare("m113a1-B", "half-round-6in", model="III", speed_kmh=14.3,
                            compile_c=False)
    first = pipeline.equilibrium(case)
    p_first = case.p.copy()
    case.p[case.model.parameters.names.index("V")] = 20.0 / 3.6      # as a limit search does
    second = pipeline.equilibrium(case)
    changed = [name for name, a, b in zip(case.model.parameters.names, p_first, case.p)
               if a != b and name != "V"]
    assert changed == []
    assert np.array_equal(first.q, second.q)
    assert p_first[case.model.parameters.names.index("L0_track")] > 9.0      # it was set up
