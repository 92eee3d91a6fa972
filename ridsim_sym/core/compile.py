"""Compilation of CasADi Functions to C, cached on disk by content hash.

All functions of one model go into one shared library. Its name is the SHA-256 of the
functions' serialized graphs (plus CasADi version and compiler flags), so a parameter change,
which only changes the numeric input p, never recompiles, and a second process finds the library
already built. A function's Jacobian, formed by the kernel (`jac_<name>`, the chain rule through
the calls), is generated beside it; `casadi.external` picks it up by name, and with jac_penalty 0
the integrators use it rather than sweeping the function once per state.

A component may also give a Function as C source (`c_external`): it is built into its own small
library so that graphs can call it, and its source is compiled into every model library whose
code calls it. (The terrain's C kernels read the course from a table in a library of its own,
`c_library`, loaded once per process: components/terrain.py. No course is compiled into any
library, so a model's library, and its cache key, serve every course.)

Without a C compiler, or with RIDSIM_COMPILE=0, the functions run on CasADi's virtual machine,
each with its Jacobian attached as a custom Jacobian, and `c_external` gives None (the component
then declares the same function in CasADi). A compiler that is found but does not work (a probe
build fails once per compiler and flags), or a build that fails, gives the same VM fallback and
one warning (logger "ridsim_sym"); so does a cache that cannot take a build or be read (a full
disk, a folder or an unreadable file where a library or its record should be).
Cache location: $RIDSIM_CACHE, else ~/.cache/ridsim_sym. Every library is stored with its
SHA-256 (`<name>.so.sha256`, written before the library appears) and checked before it is
loaded: a truncated or overwritten library (which would crash the process when loaded) is moved
aside (`.corrupt`) and rebuilt; one without a record (built by an earlier version) is rebuilt.
Build folders left by an interrupted build are removed after an hour. Processes that need one
library build it once: the second waits on the first's lock (`<name>.lock`, _build_lock) and
loads what it built.
"""
from __future__ import annotations

import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import casadi as ca

try:
    import fcntl
except ImportError:                   # (Windows) no build lock: see _build_lock
    fcntl = None

from ..errors import InputError

CFLAGS = ["-O1", "-fPIC", "-shared"]
# The hand-written kernels (c_external: the contacts' rays and radial springs, the track loop)
# are small and called thousands of times a run: the track loop's values take 2.5-3.5 us a call
# at -O3 against 5.6-7.6 us at -O1, its Jacobian (forward differentiation along 14 directions,
# which -O3 inlines and vectorises) 30-33 us against 91-100 us, for a second of compiling. The
# generated model code stays at -O1, where gcc's time on its large functions is what counts.
KERNEL_CFLAGS = ["-O3"]
KERNEL_UNIT = "external_"             # generated_sources' name for a kernel's unit
_compile_count = 0
_compile_seconds = 0.0
_loaded: dict[str, dict[str, ca.Function]] = {}
_c_sources: dict[str, str] = {}       # c_external's functions (and Jacobians) by name: their C source
_externals: dict[str, ca.Function] = {}   # c_external's functions loaded in this process
_announce = None                      # callable(text) told of every library built (announce_to)
_working: dict[tuple, bool] = {}      # (compiler, flags) -> whether its probe build succeeded
STALE_BUILD_S = 3600.0                # a build folder this old belongs to an interrupted build
log = logging.getLogger("ridsim_sym")


def announce_to(callback):
    """Have `callback(text)` told, in one line before and one after, of every library that is
    built (not of cache hits); None: silence (the default)."""
    global _announce
    _announce = callback


def compile_count() -> int:
    """How many shared libraries this process has built, models and kernels (cache hits do not
    count)."""
    return _compile_count


def compile_seconds() -> float:
    """The seconds this process has spent building shared libraries, models and kernels."""
    return _compile_seconds


def forget_loaded():
    """Drop this process's table of loaded libraries, so that the next build of a model looks
    at the disk cache again (a benchmark measures a cold build into an empty cache)."""
    _loaded.clear()
    _externals.clear()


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


def _writable_cache() -> Path:
    """The cache folder, created if missing; a folder that cannot be used is bad input."""
    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if not os.access(folder, os.W_OK | os.X_OK):
            raise PermissionError("not writable")
    except OSError as error:
        reason = error.strerror or str(error)
        raise InputError(f"compile cache {folder} (RIDSIM_CACHE) cannot be used: {reason}; "
                         "point RIDSIM_CACHE at a writable folder, or set RIDSIM_COMPILE=0"
                         ) from None
    return folder


def compiler() -> str | None:
    """The C compiler to build with, or None: RIDSIM_COMPILE=0, none found, or one that fails
    a probe build (checked once per compiler and flags; a success is remembered in the cache)."""
    if os.environ.get("RIDSIM_COMPILE", "1") == "0":
        return None
    found = shutil.which(os.environ.get("CC", "gcc")) or shutil.which("cc")
    if found is None:
        return None
    key = (found, tuple(CFLAGS))
    if key not in _working:
        _working[key] = _probe(found)
    return found if _working[key] else None


def _probe(found: str) -> bool:
    marker = cache_dir() / ("compiler-" + hashlib.sha256(
        repr((found, CFLAGS, os.stat(found).st_mtime)).encode()).hexdigest()[:16] + ".ok")
    if marker.exists():
        return True
    folder = _writable_cache()
    try:
        with tempfile.TemporaryDirectory(dir=folder) as work:
            Path(work, "probe.c").write_text("int ridsim_probe(void) { return 0; }\n")
            try:
                run = subprocess.run([found, *CFLAGS, "probe.c", "-o", "probe.so"], cwd=work,
                                     capture_output=True, text=True, timeout=120)
                works = run.returncode == 0 and Path(work, "probe.so").is_file()
                reason = (run.stderr.strip().splitlines() or [f"exit code {run.returncode}"])[-1]
            except (OSError, subprocess.TimeoutExpired) as error:
                works, reason = False, str(error)
        if works:
            marker.touch()
    except OSError as error:             # the cache cannot take a build: a full disk, ...
        log.warning("the compile cache %s cannot take a build (%s): running on CasADi's virtual "
                    "machine (slower)", folder, error.strerror or error)
        return False
    if not works:
        log.warning("the C compiler %s does not work (%s): running on CasADi's virtual machine "
                    "(slower; set CC to a working compiler)", found, reason[:200])
    return works


def _verified(library: Path) -> bool:
    """Whether `library` exists and matches its recorded SHA-256; a library that does not is
    moved aside (loading it could crash the process: SIGBUS, SIGSEGV)."""
    if not library.exists():
        return False
    record = library.with_name(library.name + ".sha256")
    try:
        if not record.exists():          # built before checksums were recorded: build again
            library.unlink(missing_ok=True)
            return False
        if record.read_text().strip() == hashlib.sha256(library.read_bytes()).hexdigest():
            return True
        reason = "does not match its checksum"
    except (OSError, UnicodeDecodeError) as error:   # a folder, an unreadable or binary file
        reason = f"cannot be read ({getattr(error, 'strerror', None) or error})"
    log.warning("cached library %s %s: rebuilding it", library.name, reason)
    os.replace(library, library.with_name(library.name + ".corrupt"))   # OSError: the caller's
    return False


def compile_functions(functions: list[ca.Function], jacobians: list[ca.Function] = (),
                      label: str | None = None, vm: bool = False
                      ) -> tuple[dict[str, ca.Function], dict]:
    """Compile `functions` into one cached library; return them by name, and build info.
    `label` names what is compiled in the announcement (announce_to); `vm`: keep them on the VM
    (for a model whose equations are only linearised, as on a machine without a compiler).

    `jacobians` are Jacobians `jac_<name>` of some of the functions, in CasADi's Jacobian
    signature: they go into the library (or, on the VM, are attached) and the function uses them.
    Info: {"backend": "c" | "vm", "compile_s": seconds spent compiling (0 on a cache hit),
    "cached": bool, "library": path or None}.
    """
    with_jacobian = {j.name()[len("jac_"):]: j for j in jacobians}
    if vm or compiler() is None:
        return ({f.name(): _with_jacobian(f, with_jacobian.get(f.name())) for f in functions},
                {"backend": "vm", "compile_s": 0.0, "cached": False, "library": None})
    key = library_key(functions, jacobians)
    if key in _loaded:
        return _loaded[key], {"backend": "c", "compile_s": 0.0, "cached": True,
                              "library": str(cache_dir() / f"{key}.so")}
    library = cache_dir() / f"{key}.so"
    try:
        cached = _verified(library)
    except OSError as error:
        log.warning("compile cache %s: %s; running %s on CasADi's virtual machine", library,
                    error.strerror or error, label or key)
        return compile_functions(functions, jacobians, label, vm=True)
    info = {"backend": "c", "compile_s": 0.0, "cached": cached, "library": str(library)}
    if not cached:
        with _build_lock(library):
            try:                                       # built by another process meanwhile?
                info["cached"] = _verified(library)
            except OSError:                            # (the build below says what is wrong)
                info["cached"] = False
            if not info["cached"]:
                start = time.perf_counter()
                if _announce is not None:
                    _announce(f"compiling {label or key} — first time only, cached in "
                              f"{cache_dir()}")
                try:
                    _build(library, generated_sources([*functions, *jacobians], key))
                except RuntimeError as error:
                    log.warning("%s; running %s on CasADi's virtual machine", error,
                                label or key)
                    return compile_functions(functions, jacobians, label, vm=True)
                info["compile_s"] = time.perf_counter() - start
                if _announce is not None:
                    _announce(f"compiled in {info['compile_s']:.0f} s")
    loaded = {f.name(): ca.external(f.name(), str(library),
                                    {"jac_penalty": 0} if f.name() in with_jacobian else {})
              for f in functions}
    _loaded[key] = loaded
    return loaded, info


def library_key(functions: list[ca.Function], jacobians: list[ca.Function] = ()) -> str:
    """The name of the library compile_functions builds `functions` into: their graphs', the
    CasADi version's and the flags' digest (a C identifier: the generator names the symbols
    after it)."""
    digest = hashlib.sha256()
    digest.update(ca.__version__.encode())
    digest.update(" ".join(CFLAGS + KERNEL_CFLAGS).encode())
    for f in [*functions, *jacobians]:
        digest.update(f.serialize().encode())
    return "ridsim_" + digest.hexdigest()[:24]


def generated_sources(functions: list[ca.Function], key: str) -> dict[str, str]:
    """The C sources (file name -> text) of `functions` in one file `<key>.c`, their symbols
    prefixed by `key` (a C identifier), and of the C externals their code calls (CasADi
    declares each one it calls by name): what a model library is built from, and what an FMU
    embeds (fmi/)."""
    generator = ca.CodeGenerator(f"{key}.c", {"with_header": False})
    for f in functions:
        generator.add(f)
    code = generator.dump()
    called = {source for name, source in _c_sources.items()
              if f"int {name}(const casadi_real** arg" in code}
    return {f"{key}.c": code,
            **{f"{KERNEL_UNIT}{k}.c": src for k, src in enumerate(sorted(called))}}


def build_library(library: Path, sources: dict[str, str], flags=()):
    """Compile C `sources` (file name -> text) with the compile's flags and `flags` into the
    shared library `library` (an FMU's binary: fmi/), its SHA-256 recorded beside it; an
    InputError without a working C compiler, a RuntimeError if the build fails."""
    if compiler() is None:
        raise InputError("no working C compiler (set CC, or unset RIDSIM_COMPILE=0): the "
                         "library cannot be built")
    _build(Path(library), sources, flags)


def _build(library: Path, sources: dict[str, str], flags=(), link=()):
    """Compile C `sources` (file name -> text: .c files and the headers they include) into the
    shared library `library`, linked with `link` (libraries, after the objects), its SHA-256
    recorded beside it first (a reader that sees the library finds its record)."""
    global _compile_count, _compile_seconds
    start = time.perf_counter()
    folder = _writable_cache()
    _remove_stale_builds(folder)
    try:
        with tempfile.TemporaryDirectory(dir=folder) as work:
            for name, text in sources.items():
                Path(work, name).write_text(text)
            built = Path(work) / library.name
            units = [name for name in sources if name.endswith(".c")]       # (not headers)
            kernels = [name for name in units if name.startswith(KERNEL_UNIT)]
            for unit in kernels:                      # at KERNEL_CFLAGS, linked in as objects
                _compile([*flags, *KERNEL_CFLAGS, "-c", unit, "-o", unit[:-2] + ".o"], work)
            _compile([*flags, *(u for u in units if u not in kernels),
                      *(u[:-2] + ".o" for u in kernels), "-o", str(built), "-lm", *link], work)
            if not built.is_file():
                raise RuntimeError("C compilation failed: the compiler wrote no library")
            record = Path(work) / (library.name + ".sha256")
            record.write_text(hashlib.sha256(built.read_bytes()).hexdigest() + "\n")
            os.replace(record, library.with_name(record.name))
            os.replace(built, library)  # atomic: a concurrent process sees all or nothing
    except OSError as error:            # a full disk, a folder where the library goes, ...
        raise RuntimeError(f"the compile cache {folder} cannot take the build: "
                           f"{error.strerror or error}") from None
    _compile_count += 1
    _compile_seconds += time.perf_counter() - start


@contextmanager
def _build_lock(library: Path):
    """Held while `library` is checked and built: a second process that needs the same library
    (an NRMM job's or a test run's workers on a cold cache) waits for the first's build and
    loads it, instead of compiling it again. An flock on `<name>.lock` beside it, released if
    the builder dies; none where the cache cannot take the lock file, there is no flock or the
    file system refuses it (the builds then race, and the atomic replace keeps one)."""
    handle = None
    if fcntl is not None:
        try:
            _writable_cache()
            handle = open(library.with_suffix(".lock"), "a")
        except (OSError, InputError):
            pass
    if handle is None:
        yield
        return
    with handle:
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX)
        except OSError:                  # a file system without locks (some network mounts)
            yield
            return
        try:
            yield
        finally:
            fcntl.flock(handle.fileno(), fcntl.LOCK_UN)


def _compile(arguments, folder):
    """The compiler with CFLAGS and `arguments` in `folder`; a RuntimeError if it fails."""
    try:
        run = subprocess.run([compiler(), *CFLAGS, *arguments], cwd=folder, capture_output=True,
                             text=True)
    except OSError as error:
        raise RuntimeError(f"C compilation failed: {error}") from None
    if run.returncode != 0:
        raise RuntimeError(f"C compilation failed: {run.stderr.strip()[:500]}")


def _remove_stale_builds(folder: Path):
    """Build folders (tmp*) older than STALE_BUILD_S: left by a build that was interrupted."""
    now = time.time()
    for stale in folder.glob("tmp*"):
        try:
            if stale.is_dir() and now - stale.stat().st_mtime > STALE_BUILD_S:
                shutil.rmtree(stale, ignore_errors=True)
        except OSError:
            pass


def c_library(name: str, source: str, link=()) -> Path | None:
    """The cached shared library `name` built from the C `source` and linked with `link`
    (checked against its recorded SHA-256 before use); None without a working C compiler or
    if the build fails (a warning). `name` must change with `source` and `link`."""
    if compiler() is None:
        return None
    library = cache_dir() / f"{name}.so"
    try:
        if not _verified(library):
            with _build_lock(library):
                if not _verified(library):
                    _build(library, {f"{name}.c": source}, KERNEL_CFLAGS, link)
    except (RuntimeError, OSError) as error:
        log.warning("%s; %s runs on CasADi's virtual machine", error, name)
        return None
    return library


def c_external(names: list[str], source: str) -> list[ca.Function] | None:
    """The CasADi external functions `names` defined by the C `source` (CasADi's calling
    convention: name, name_n_in, name_n_out, name_sparsity_in/out, name_work, and jac_name ...
    for a Jacobian), built once into their own cached library; None without a C compiler. The
    names must change with `source`: the model libraries that call them are cached by their
    graphs, which hold only the names."""
    if all(name in _externals for name in names):     # built, checked and loaded in this process
        return [_externals[name] for name in names]
    library = c_library(names[0], source)
    if library is None:
        return None
    for name in names:
        for level in ("", "jac_", "jac_jac_"):         # a model may call any of them
            _c_sources[level + name] = source
        _externals[name] = ca.external(name, str(library))
    return [_externals[name] for name in names]
