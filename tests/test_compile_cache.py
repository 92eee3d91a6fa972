"""The compile cache survives what an unlucky user does to it: a truncated or overwritten
library is rebuilt (loading it would crash the process), a cache path that cannot be used is one
clear error, a compiler that does not work falls back to CasADi's VM with a warning, and build
folders of interrupted builds are removed."""
import logging
import os
import time

import casadi as ca
import numpy as np
import pytest

from ridsim_sym.core import compile as cache
from ridsim_sym.errors import InputError

needs_compiler = pytest.mark.skipif(cache.compiler() is None, reason="no C compiler")


@pytest.fixture
def empty_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("RIDSIM_CACHE", str(tmp_path / "cache"))
    cache.forget_loaded()
    monkeypatch.setattr(cache, "_working", {})
    yield tmp_path / "cache"
    cache.forget_loaded()


def cubic(offset):
    """A small function whose graph (hence library) differs with `offset`."""
    x = ca.SX.sym("x")
    return ca.Function("cubic", [x], [x ** 3 + offset])


@needs_compiler
@pytest.mark.parametrize("damage", ["truncated", "overwritten", "record missing"])
def test_a_damaged_library_is_moved_aside_and_rebuilt(empty_cache, damage, caplog):
    functions, info = cache.compile_functions([cubic(1.0)])
    library = empty_cache / os.path.basename(info["library"])
    assert float(functions["cubic"](2.0)) == 9.0
    # damaged as a new file in its place: this process has the library mapped, and damaging
    # that mapping in place would crash it here (the crash the check prevents in the next run)
    damaged = library.with_name("damaged")
    if damage == "truncated":
        damaged.write_bytes(library.read_bytes()[:1000])
    elif damage == "overwritten":
        damaged.write_bytes(os.urandom(library.stat().st_size))
    else:
        damaged.write_bytes(library.read_bytes())
        library.with_name(library.name + ".sha256").unlink()
    os.replace(damaged, library)
    cache.forget_loaded()
    builds = cache.compile_count()
    with caplog.at_level(logging.WARNING, logger="ridsim_sym"):
        functions, info = cache.compile_functions([cubic(1.0)])
    assert cache.compile_count() == builds + 1 and not info["cached"]
    assert float(functions["cubic"](3.0)) == 28.0
    damaged = damage != "record missing"        # else a library of an earlier version
    assert ("does not match its checksum" in caplog.text) == damaged
    assert library.with_name(library.name + ".corrupt").exists() == damaged
    cache.forget_loaded()
    assert cache.compile_functions([cubic(1.0)])[1]["cached"]        # and now it is whole


@pytest.mark.parametrize("where", ["a file", "under a file", "read-only"])
def test_a_cache_that_cannot_be_used_is_one_clear_error(tmp_path, monkeypatch, where):
    if where == "read-only" and os.geteuid() == 0:
        pytest.skip("root writes into read-only folders")
    target = {"a file": tmp_path / "file", "under a file": tmp_path / "file" / "cache",
              "read-only": tmp_path / "ro"}[where]
    (tmp_path / "file").write_text("not a folder")
    (tmp_path / "ro").mkdir()
    (tmp_path / "ro").chmod(0o500)
    monkeypatch.setenv("RIDSIM_CACHE", str(target))
    monkeypatch.setattr(cache, "_working", {})
    try:
        with pytest.raises(InputError, match="RIDSIM_CACHE"):
            cache._writable_cache()
    finally:
        (tmp_path / "ro").chmod(0o700)


def test_a_broken_compiler_falls_back_to_the_vm_with_one_warning(empty_cache, monkeypatch,
                                                                 caplog):
    monkeypatch.setenv("CC", "false")
    with caplog.at_level(logging.WARNING, logger="ridsim_sym"):
        assert cache.compiler() is None and cache.compiler() is None
        functions, info = cache.compile_functions([cubic(2.0)])
    assert info["backend"] == "vm" and float(functions["cubic"](2.0)) == 10.0
    assert caplog.text.count("does not work") == 1                   # probed once


@needs_compiler
def test_a_failing_build_falls_back_to_the_vm(empty_cache, monkeypatch, caplog):
    monkeypatch.setattr(cache, "CFLAGS", [*cache.CFLAGS, "-Werror=this-flag-does-not-exist"])
    monkeypatch.setattr(cache, "_probe", lambda found: True)          # the probe would catch it
    with caplog.at_level(logging.WARNING, logger="ridsim_sym"):
        functions, info = cache.compile_functions([cubic(3.0)])
    assert info["backend"] == "vm" and float(functions["cubic"](1.0)) == 4.0
    assert "C compilation failed" in caplog.text
    assert not list(empty_cache.glob("*.so"))


@needs_compiler
def test_build_folders_of_interrupted_builds_are_removed(empty_cache):
    empty_cache.mkdir(parents=True)
    stale, fresh = empty_cache / "tmpstale", empty_cache / "tmpfresh"
    for folder in (stale, fresh):
        folder.mkdir()
        (folder / "half.c").write_text("/* a build that was killed */")
    old = time.time() - 2 * cache.STALE_BUILD_S
    os.utime(stale, (old, old))
    cache.compile_functions([cubic(4.0)])
    assert not stale.exists() and fresh.exists()       # a fresh one may be another build's
    np.testing.assert_equal(sorted(p.name for p in empty_cache.glob("tmp*")), ["tmpfresh"])


@needs_compiler
@pytest.mark.parametrize("when", ["the probe", "the build"])
def test_a_full_disk_during_a_build_falls_back_to_the_vm_with_a_warning(empty_cache, when,
                                                                        monkeypatch, caplog):
    """ENOSPC while the sources are written (a full cache) was an internal error: in the
    compiler's probe build or in the model's."""
    import errno
    import tempfile

    class Full:
        def __init__(self, *args, **kwargs):
            pass

        def __enter__(self):
            raise OSError(errno.ENOSPC, "No space left on device")

        def __exit__(self, *exc):
            return False

    if when == "the build":
        monkeypatch.setattr(cache, "_probe", lambda found: True)
    monkeypatch.setattr(tempfile, "TemporaryDirectory", Full)
    with caplog.at_level(logging.WARNING, logger="ridsim_sym"):
        functions, info = cache.compile_functions([cubic(4.0)])
    assert info["backend"] == "vm" and float(functions["cubic"](1.0)) == 5.0
    assert "No space left on device" in caplog.text and "virtual machine" in caplog.text


@needs_compiler
@pytest.mark.parametrize("damage", ["a folder", "an unreadable record"])
def test_what_is_not_a_library_where_one_should_be_is_moved_aside(empty_cache, damage, caplog):
    functions, info = cache.compile_functions([cubic(5.0)])
    library = empty_cache / os.path.basename(info["library"])
    cache.forget_loaded()
    if damage == "a folder":
        library.unlink()
        library.mkdir()
    else:
        library.with_name(library.name + ".sha256").write_bytes(b"\xff\xfe\x00")
    with caplog.at_level(logging.WARNING, logger="ridsim_sym"):
        functions, info = cache.compile_functions([cubic(5.0)])
    assert float(functions["cubic"](1.0)) == 6.0 and info["backend"] == "c"
    assert "rebuilding it" in caplog.text and library.is_file()
    assert library.with_name(library.name + ".corrupt").exists()


LOADS_WITHOUT_BUILDING = """
import sys
import casadi as ca
from ridsim_sym.core import compile as cache
x = ca.SX.sym("x")
print("ready", flush=True)
functions, info = cache.compile_functions([ca.Function("cubic", [x], [x ** 3 + 7.0])])
print(cache.compile_count(), info["cached"], float(functions["cubic"](2.0)))
"""


@needs_compiler
def test_a_second_process_waits_for_a_build_in_progress_and_does_not_repeat_it(empty_cache,
                                                                                tmp_path):
    """While a build of a library holds its lock, a second process that needs the library
    waits, then loads what the first built (no second compile): the workers of a job on a cold
    cache compile each model once."""
    import fcntl
    import subprocess
    import sys
    empty_cache.mkdir(parents=True, exist_ok=True)
    library = empty_cache / f"{cache.library_key([cubic(7.0)])}.so"
    with open(library.with_suffix(".lock"), "a") as lock:
        fcntl.flock(lock.fileno(), fcntl.LOCK_EX)          # "a build in progress"
        second = subprocess.Popen([sys.executable, "-c", LOADS_WITHOUT_BUILDING],
                                  stdout=subprocess.PIPE, text=True, env=dict(os.environ))
        assert second.stdout.readline().strip() == "ready"      # imported, about to load
        time.sleep(2.0)             # without the lock it would have built the library by now
        assert second.poll() is None, "the second process did not wait for the build"
        key = library.stem                                  # the first's build, done
        cache._build(library, cache.generated_sources([cubic(7.0)], key))
        fcntl.flock(lock.fileno(), fcntl.LOCK_UN)
    out, _ = second.communicate(timeout=120)
    assert out.split() == ["0", "True", "15.0"]
