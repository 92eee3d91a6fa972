"""Compiled model functions called from C: CVODE with no Python in its loop, and a function
over the columns of a run's states (solvers/cvode_driver.c).

scikit-sundae's CVODE calls back into Python for every right-hand side and Jacobian: 30 000
times in a 28 s ride run, each callback wrapping CVODE's vectors as NumPy arrays and copying
them (about 3 us over the compiled function's 10 us, and as much again inside scikit-sundae).
The driver runs the same CVODE, the library scikit-sundae ships, linked by path, on the model
library's compiled ODE and Jacobian, called in place. It is built once (cached, as the
kernels are) where the model is compiled, scikit-sundae's SUNDIALS 7 libraries are found and a
C compiler works; otherwise `available()` says why and the run takes scikit-sundae's CVODE.
"""
from __future__ import annotations

import ctypes
import hashlib
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..core.compile import c_library

SOURCE = Path(__file__).with_name("cvode_driver.c")
# scikit-sundae's SUNDIALS libraries the driver links: the core, CVODE, serial vectors, the
# dense matrix and its direct solver
NEEDED = ("sundials_core", "sundials_cvode", "sundials_nvecserial", "sundials_sunmatrixdense",
          "sundials_sunlinsoldense")
SUNDIALS_MAJOR = 7                    # the API cvode_driver.c declares
INDEX_TYPES = {"int": "int", "int32_t": "int", "long int": "long int", "int64_t": "long long int"}


class Call(ctypes.Structure):
    """cvode_driver.c's ridsim_call."""
    _fields_ = [("f", ctypes.c_void_p), ("arg", ctypes.c_void_p), ("res", ctypes.c_void_p),
                ("iw", ctypes.c_void_p), ("w", ctypes.c_void_p), ("t", ctypes.c_void_p),
                ("x_slot", ctypes.c_int), ("out_slot", ctypes.c_int),
                ("seconds", ctypes.c_double)]


def sundials_libraries():
    """(paths of NEEDED, index type) from scikit-sundae's install, or (None, why not)."""
    try:
        import sksundae
        from sksundae._cy_common import config
    except ImportError:
        return None, "scikit-sundae is not installed"
    version = str(config.get("SUNDIALS_VERSION", ""))
    if not version.startswith(f"{SUNDIALS_MAJOR}."):
        return None, f"scikit-sundae's SUNDIALS is {version or 'of unknown version'}, not 7.x"
    if config.get("SUNDIALS_FLOAT_TYPE") != "double":
        return None, "scikit-sundae's SUNDIALS is not built in double precision"
    index = INDEX_TYPES.get(str(config.get("SUNDIALS_INT_TYPE")))
    if index is None:
        return None, f"unknown SUNDIALS index type {config.get('SUNDIALS_INT_TYPE')!r}"
    package = Path(sksundae.__file__).resolve().parent
    for folder in (package.parent / "scikit_sundae.libs", package / ".dylibs"):
        found = [sorted(folder.glob(f"lib{name}[-.]*")) for name in NEEDED]
        if all(found):
            return [paths[0] for paths in found], index
    return None, "scikit-sundae's SUNDIALS libraries were not found beside it"


@lru_cache(maxsize=None)
def driver():
    """(the loaded driver library, None) or (None, why it is not available)."""
    libraries, index = sundials_libraries()
    if libraries is None:
        return None, index
    # the index type is the build's: declared ahead of the source (it may hold a space)
    source = f"#define SUNINDEX {index}\n" + SOURCE.read_text()
    flags = [*(str(path) for path in libraries),
             *sorted({f"-Wl,-rpath,{path.parent}" for path in libraries})]
    key = hashlib.sha256("\n".join([source, *flags]).encode()).hexdigest()[:10]
    path = c_library(f"cvode_driver_{key}", source, link=flags)
    if path is None:
        return None, "the driver could not be built (no working C compiler)"
    try:
        library = ctypes.CDLL(str(path))
    except OSError as error:
        return None, f"the driver could not be loaded: {error}"
    _declare(library)
    major, minor, patch = ctypes.c_int(), ctypes.c_int(), ctypes.c_int()
    library.ridsim_cvode_version(ctypes.byref(major), ctypes.byref(minor), ctypes.byref(patch))
    if major.value != SUNDIALS_MAJOR:
        return None, f"the linked SUNDIALS is {major.value}.{minor.value}, not 7.x"
    return library, None


def _declare(library):
    p, i, d, l = ctypes.c_void_p, ctypes.c_int, ctypes.c_double, ctypes.c_long
    signatures = {
        "ridsim_cvode_version": (i, [p, p, p]),
        "ridsim_cvode_new": (p, [p, p, i, i, p, p, p, d, d, d, l]),
        "ridsim_cvode_free": (None, [p]),
        "ridsim_cvode_start": (i, [p, d, p, d]),
        "ridsim_cvode_advance": (i, [p, p, i, p, p, p]),
        "ridsim_cvode_stats": (None, [p, p, p]),
        "ridsim_cvode_failed_call": (i, [p]),
        "ridsim_over_columns": (i, [p, i, i, p, p, p, i, p, p, p]),
    }
    for name, (restype, argtypes) in signatures.items():
        function = getattr(library, name)
        function.restype, function.argtypes = restype, argtypes


def available(model) -> str | None:
    """None where `model`'s ODE can run on the driver, else why not (one line)."""
    if model.build_info.get("backend") != "c" or not model.build_info.get("library"):
        return "the model is not compiled"
    return driver()[1]


class CompiledCall:
    """A compiled function of `library` (CasADi's calling convention), its arguments bound as
    buffers.BoundCall binds them: `bound` {index: array} the caller's, the rest zeros;
    `outputs` the indices computed (their arrays in `results`). `struct` is what the C side
    takes; `x_slot` the argument it points at the state, `out_slot` the output it points at
    its own array."""

    def __init__(self, library_path: str, function, bound: dict, outputs, x_slot=1):
        symbols = ctypes.CDLL(library_path)          # the library CasADi loaded: one handle
        address = ctypes.cast(getattr(symbols, function.name()), ctypes.c_void_p).value
        self.inputs = [np.ascontiguousarray(bound[i], dtype=float) if i in bound
                       else np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        for i, array in enumerate(self.inputs):
            if array.size != function.nnz_in(i):
                raise ValueError(f"{function.name()} input {i}: {array.size} values for "
                                 f"{function.nnz_in(i)} nonzeros")
        self.results = {o: np.zeros(function.nnz_out(o)) for o in outputs}
        self.arg = np.zeros(max(function.sz_arg(), function.n_in()), dtype=np.uintp)
        self.res = np.zeros(max(function.sz_res(), function.n_out()), dtype=np.uintp)
        self.arg[:function.n_in()] = [a.ctypes.data for a in self.inputs]
        for o, array in self.results.items():
            self.res[o] = array.ctypes.data
        self.iw = np.zeros(max(function.sz_iw(), 1), dtype=np.int64)
        self.w = np.zeros(max(function.sz_w(), 1))
        t = self.inputs[0]
        self.struct = Call(address, self.arg.ctypes.data, self.res.ctypes.data,
                           self.iw.ctypes.data, self.w.ctypes.data, t.ctypes.data, x_slot,
                           next(iter(self.results)) if self.results else 0, 0.0)
        self._symbols = symbols

    def over_columns(self, columns: dict, count: int) -> dict:
        """The outputs over `count` evaluations: `columns` {argument index: array (size x
        count)} vary, the rest stay bound; {output index: (nnz x count)}."""
        library = driver()[0]
        slots = list(columns)
        inputs = [np.ascontiguousarray(np.asarray(columns[i], dtype=float).T) for i in slots]
        outputs = {o: np.empty((count, a.size)) for o, a in self.results.items()}
        as_ints = lambda values: (ctypes.c_int * len(values))(*values)
        pointers = lambda arrays: (ctypes.c_void_p * len(arrays))(*(a.ctypes.data
                                                                    for a in arrays))
        failed = library.ridsim_over_columns(
            ctypes.byref(self.struct), count, len(slots), as_ints(slots), pointers(inputs),
            as_ints([a.shape[1] for a in inputs]), len(outputs), as_ints(list(outputs)),
            pointers(list(outputs.values())), as_ints([a.shape[1] for a in outputs.values()]))
        self.arg[:len(self.inputs)] = [a.ctypes.data for a in self.inputs]    # (re-bound)
        for o, array in self.results.items():
            self.res[o] = array.ctypes.data
        if failed:
            raise RuntimeError(f"the compiled function failed at column {failed - 1}")
        return {o: a.T for o, a in outputs.items()}
