"""solvers/buffers.py: a CasADi Function over many states by buffer calls gives what CasADi's own
map of it gives, outputs with structural zeros scattered to their rows, constant inputs bound
once."""
import casadi as ca
import numpy as np
import pytest

from ridsim_sym.solvers.buffers import BoundCall, over_columns


def sample_function():
    t, x, p = ca.SX.sym("t"), ca.SX.sym("x", 3), ca.SX.sym("p", 2)
    # rows 1 and 3 structurally zero: the output has 3 nonzeros in 5 rows
    zero = ca.SX(1, 1)                                   # a structural zero
    out = ca.vertcat(x[0] * p[0] + t, zero, ca.sin(x[1]) * p[1], zero, x[2] ** 2)
    return ca.Function("sample", [t, x, p], [out, ca.sum1(x)])


def test_over_columns_equals_casadis_map_with_structural_zeros_and_constant_inputs():
    f = sample_function()
    assert f.nnz_out(0) == 3 and f.numel_out(0) == 5
    rng = np.random.default_rng(1)
    count = 40
    t, x, p = rng.normal(size=(1, count)), rng.normal(size=(3, count)), np.array([2.0, -0.5])
    theirs = [np.array(y) for y in f.map(count)(t, x, np.tile(p[:, None], (1, count)))]
    ours = over_columns(f, [t, x, p], outputs=(0, 1))
    for a, b in zip(ours, theirs):
        assert a.shape == b.shape
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-15)
    assert np.all(ours[0][[1, 3]] == 0.0) and np.any(ours[0][4] != 0.0)


def test_a_bound_call_writes_in_place_and_computes_only_the_outputs_asked():
    f = sample_function()
    x = np.array([1.0, 0.0, 3.0])
    call = BoundCall(f, {1: x}, outputs=[1])
    call.evaluate()
    assert list(call.results) == [1] and call.results[1][0] == pytest.approx(4.0)
    x[:] = [0.0, 0.0, 1.0]                        # the caller's array is the bound input
    call.evaluate()
    assert call.results[1][0] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="input 1"):
        BoundCall(f, {1: np.zeros(2)})
