"""Compilation of CasADi Functions to C, cached on disk by content hash.

All functions of one model go into one shared library. Its name is the SHA-256 of the
functions' serialized graphs (plus CasADi version and compiler flags), so a parameter change,
which only changes the numeric input p, never recompiles, and a second process finds the library
already built. A function's Jacobian, formed by the kernel (`jac_<name>`, the chain rule through
the calls), is generated beside it; `casadi.external` picks it up by name, and with jac_penalty 0
the integrators use it rather than sweeping the function once per state.

Without a C compiler, or with RIDSIM_COMPILE=0, the functions run on CasADi's virtual machine,
each with its Jacobian attached as a custom Jacobian.
Cache location: $RIDSIM_CACHE, else ~/.cache/ridsim_sym.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca

CFLAGS = ["-O1", "-fPIC", "-shared"]
_compile_count = 0
_loaded: dict[str, dict[str, ca.Function]] = {}


def compile_count() -> int:
    """How many shared libraries this process has built (cache hits do not count)."""
    return _compile_count


def forget_loaded():
    """Drop this process's table of loaded libraries, so that the next build of a model looks
    at the disk cache again (a benchmark measures a cold build into an empty cache)."""
    _loaded.clear()


def _with_jacobian(function: ca.Function, jacobian: ca.Function | None) -> ca.Function:
    """On the VM: `function` wrapped so that its Jacobian is `jacobian` (an SX Function's own
    Jacobian would be CasADi's AD of the inlined graph)."""
    if jacobian is None:
        return function
    args = function.mx_in()
    return ca.Function(function.name(), args, function.call(args), function.name_in(),
                       function.name_out(), {"custom_jacobian": jacobian, "jac_penalty": 0})


def cache_dir() -> Path:
    return Path(os.environ.get("RIDSIM_CACHE", Path.home() / ".cache" / "ridsim_sym"))


def compiler() -> str | None:
    if os.environ.get("RIDSIM_COMPILE", "1") == "0":
        return None
    return shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")


def compile_functions(functions: list[ca.Function], jacobians: list[ca.Function] = ()
                      ) -> tuple[dict[str, ca.Function], dict]:
    """Compile `functions` into one cached library; return them by name, and build info.

    `jacobians` are Jacobians `jac_<name>` of some of the functions, in CasADi's Jacobian
    signature: they go into the library (or, on the VM, are attached) and the function uses them.
    Info: {"backend": "c" | "vm", "compile_s": seconds spent compiling (0 on a cache hit),
    "cached": bool, "library": path or None}.
    """
    global _compile_count
    cc = compiler()
    with_jacobian = {j.name()[len("jac_"):]: j for j in jacobians}
    if cc is None:
        return ({f.name(): _with_jacobian(f, with_jacobian.get(f.name())) for f in functions},
                {"backend": "vm", "compile_s": 0.0, "cached": False, "library": None})
    digest = hashlib.sha256()
    digest.update(ca.__version__.encode())
    digest.update(" ".join(CFLAGS).encode())
    for f in [*functions, *jacobians]:
        digest.update(f.serialize().encode())
    key = "ridsim_" + digest.hexdigest()[:24]  # a C identifier: the generator names symbols after it
    if key in _loaded:
        return _loaded[key], {"backend": "c", "compile_s": 0.0, "cached": True,
                              "library": str(cache_dir() / f"{key}.so")}
    library = cache_dir() / f"{key}.so"
    info = {"backend": "c", "compile_s": 0.0, "cached": library.exists(), "library": str(library)}
    if not library.exists():
        start = time.perf_counter()
        library.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=library.parent) as work:
            source = Path(work) / f"{key}.c"
            generator = ca.CodeGenerator(source.name, {"with_header": False})
            for f in [*functions, *jacobians]:
                generator.add(f)
            generator.generate(work + os.sep)
            built = Path(work) / f"{key}.so"
            run = subprocess.run([cc, *CFLAGS, str(source), "-o", str(built), "-lm"],
                                 capture_output=True, text=True)
            if run.returncode != 0:
                raise RuntimeError(f"C compilation failed: {run.stderr.strip()[:500]}")
            os.replace(built, library)  # atomic: a concurrent process sees all or nothing
        _compile_count += 1
        info["compile_s"] = time.perf_counter() - start
    loaded = {f.name(): ca.external(f.name(), str(library),
                                    {"jac_penalty": 0} if f.name() in with_jacobian else {})
              for f in functions}
    _loaded[key] = loaded
    return loaded, info
