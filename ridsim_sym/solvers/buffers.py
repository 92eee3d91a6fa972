"""CasADi Functions called through FunctionBuffers: arrays bound once, inputs written and outputs
read in place. An ordinary CasADi call from Python converts its arguments (about 200 us); a
buffer call costs the compiled code and about a microsecond. CasADi's map of the compiled model
over many states is no substitute: it costs 1.8-2.4x the direct calls (a right-hand side over
the 6" run's states: 26-37 us mapped, 14.5 us by buffer) and building the map itself grows with
its length (0.11 s for a 92 s run's 13 800 output points).
"""
from __future__ import annotations

import numpy as np

from . import native


class BoundCall:
    """`function` with its inputs and outputs bound to arrays: `bound_inputs` {index: array}
    are the caller's (shared with other calls), the rest fresh zeros in `inputs`; `outputs`
    the indices computed (default all: an unbound output is not computed), their arrays in
    `results` (nonzeros, in the output's sparsity order). `evaluate()` evaluates in place
    (the buffer's own call, for callbacks that count microseconds; keep the BoundCall alive
    while it is used)."""

    def __init__(self, function, bound_inputs=None, outputs=None):
        self.buffer, self.evaluate = function.buffer()
        bound_inputs = bound_inputs or {}
        self.inputs = [bound_inputs[i] if i in bound_inputs else np.zeros(function.nnz_in(i))
                       for i in range(function.n_in())]
        for i, array in enumerate(self.inputs):
            if array.size != function.nnz_in(i):
                raise ValueError(f"{function.name()} input {i}: {array.size} values for "
                                 f"{function.nnz_in(i)} nonzeros")
            self.buffer.set_arg(i, memoryview(array))
        self.outputs = list(range(function.n_out())) if outputs is None else list(outputs)
        self.results = {i: np.zeros(function.nnz_out(i)) for i in self.outputs}
        for i, array in self.results.items():
            self.buffer.set_res(i, memoryview(array))


def over_columns(function, inputs, outputs=(0,), library=None) -> list[np.ndarray]:
    """`function`'s outputs (dense, one column per evaluation) over the columns of `inputs`, one
    entry per input: a 2-D array (a column per evaluation) or a 1-D one (the same at every
    evaluation, bound once). Dense inputs only. `library`: the model library `function` was
    compiled into, if it was; its loop then runs in C (native.CompiledCall.over_columns: about
    1 us a column less than this loop's Python)."""
    for i, _ in enumerate(inputs):
        if function.nnz_in(i) != function.numel_in(i):
            raise ValueError(f"{function.name()} input {i} is sparse")
    count = next(a.shape[1] for a in inputs if np.ndim(a) == 2)
    bound = {i: np.array(a, dtype=float) for i, a in enumerate(inputs) if np.ndim(a) == 1}
    varying = {i: a for i, a in enumerate(inputs) if np.ndim(a) == 2 and np.shape(a)[0]}
    outputs = list(outputs)
    stacked = None
    if library is not None and function.is_a("External") and native.driver()[0] is not None:
        try:
            call = native.CompiledCall(library, function, bound, outputs)
        except (AttributeError, OSError):         # not a function of that library after all
            call = None
        stacked = call.over_columns(varying, count) if call is not None else None
    if stacked is None:
        stacked = _over_columns_here(function, bound, varying, outputs, count)
    dense = []
    for i in outputs:
        sparsity = function.sparsity_out(i)
        if sparsity.nnz() == sparsity.numel():
            dense.append(stacked[i])
        else:
            full = np.zeros((sparsity.numel(), count))
            full[np.array(sparsity.find()), :] = stacked[i]
            dense.append(full)
    return dense


def _over_columns_here(function, bound, varying, outputs, count) -> dict:
    """over_columns' loop in Python, by buffer calls: {output index: (nnz x count)}."""
    call = BoundCall(function, bound, outputs)
    columns = [(call.inputs[i], np.asarray(a, dtype=float)) for i, a in varying.items()]
    stacked = {i: np.empty((function.nnz_out(i), count)) for i in call.outputs}
    for k in range(count):
        for array, values in columns:
            array[:] = values[:, k]
        call.evaluate()
        for i, array in call.results.items():
            stacked[i][:, k] = array
    return stacked
