"""The command line's one entry: it assembles every command's parser and owns the error and
exit-code policy (DESIGN.md "CLI contract").

Errors print one line on stderr: exit code 2 for bad input, 1 for a failed solve, an output
that had to be kept elsewhere, or a bug (`--debug`, anywhere on the line, or RIDSIM_DEBUG=1
shows its traceback). Every output path is checked before any work starts. `-q/--quiet`:
errors only; `-v/--verbose`: the library's info and debug messages too.
"""
from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path

from ..errors import InputError, RidsimError
from . import (bench, calibrate, control, export, fmu, info, limits, linear, nrmm, optimize,
               sensitivities, simulate, study, validate)

# each module adds its commands' parsers (`add(sub)`) and holds their handlers `cmd_NAME`
COMMANDS = (info, linear, export, validate, limits, nrmm, bench, study, sensitivities, calibrate,
            optimize, simulate, fmu, control)


class _Parser(argparse.ArgumentParser):
    """One line for a usage error; every command's --help names the options taken anywhere on
    the line (main strips them before parsing)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("epilog", "on every command, anywhere on the line: -q/--quiet (errors "
                                    "only), -v/--verbose (what each stage does), --debug (the "
                                    "traceback of an internal error)")
        super().__init__(*args, **kwargs)

    def error(self, message):               # one line instead of usage + message
        raise InputError(message)



def parser() -> argparse.ArgumentParser:
    from .. import __version__
    top = _Parser(prog="ridsim", description="Ride dynamics of off-road vehicles (RIDSIM).")
    top.add_argument("--version", action="version", version=f"ridsim_sym {__version__}")
    sub = top.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for module in COMMANDS:
        module.add(sub)
    return top


FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg", ".tif", ".tiff", ".webp", ".eps",
                   ".ps")


def _check_targets(args):
    """Every output the command was given is checked before any work starts (one line and exit
    2, not a traceback after minutes of computing)."""
    from ..io.archive import check_archive_name, check_target, check_writable
    if getattr(args, "out", None) is not None:
        check_target(args.out)
        check_archive_name(args.out)
    for option, suffixes in (("plot", FIGURE_SUFFIXES), ("animate", (".gif",))):
        path = getattr(args, option, None)
        if path is None:
            continue
        if Path(path).suffix.lower() not in suffixes:
            raise InputError(f"--{option} {path}: the file name must end in "
                             f"{', '.join(suffixes)}")
        check_writable(path, f"--{option}")
    figures = getattr(args, "figures", None)
    if figures is not None and Path(figures).exists() and not Path(figures).is_dir():
        raise InputError(f"--figures {figures}: is a file, not a folder")


def one_line(message) -> str:
    """`message` as one printable line: a user's text echoed in it (a key, a file name, an
    argument) may hold line breaks or other control characters; they are shown escaped."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(message).strip())


class _OneLine(logging.Formatter):
    """`ridsim: warning: ...`: the library's messages in the CLI's one-line form."""

    def format(self, record):
        return f"ridsim: {record.levelname.lower()}: {one_line(record.getMessage())}"


def logging_level(quiet=False, verbose=False) -> int:
    """-q: errors only (no warnings, no progress, no compile line); -v: the library's info and
    debug messages too; else warnings."""
    return logging.ERROR if quiet else logging.DEBUG if verbose else logging.WARNING


def _warnings_to_stderr(level):
    """The library's messages (logger ridsim_sym) as `ridsim: <level>: ...` lines."""
    log = logging.getLogger("ridsim_sym")
    handler = logging.StreamHandler(sys.stderr)       # this call's stderr (a test swaps it)
    handler.setFormatter(_OneLine())
    log.handlers = [handler]
    log.propagate = False
    log.setLevel(level)


def _install_interrupts():
    """The first Ctrl-C (SIGINT) ends the job cleanly: KeyboardInterrupt, workers told to stop,
    the archive as its last atomic write left it (resumable). A second one, or a SIGTERM or
    SIGHUP during that clean-up, ends the process at once (a pool waiting on its workers
    would otherwise hang there): workers end with their parent (solvers/executors.py), a write
    cut short leaves only a scratch file the next run removes."""
    import signal
    import threading
    if threading.current_thread() is not threading.main_thread():
        return lambda: None                     # signals are the main thread's
    names = [n for n in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, n)]
    previous = {n: signal.getsignal(getattr(signal, n)) for n in names}

    def at_once(signum, frame):
        print("ridsim: interrupted again: ending now", file=sys.stderr, flush=True)
        os._exit(130)

    def first(signum, frame):
        for name in names:
            signal.signal(getattr(signal, name), at_once)
        raise KeyboardInterrupt

    def restore():                              # main() called in-process gives them back
        for name, handler in previous.items():
            signal.signal(getattr(signal, name), handler)

    signal.signal(signal.SIGINT, first)
    return restore


def _quiet_exit_on_interrupt():
    import signal
    for name in ("SIGINT", "SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), lambda *_: os._exit(130))


def main(argv=None):
    from .. import cli           # the handlers by name, as the package holds them now
    from ..core.compile import announce_to
    in_process = argv is not None             # called from Python, not as the command
    argv = sys.argv[1:] if argv is None else list(argv)
    # figures go to files: the CLI needs no display (the library leaves the backend alone)
    os.environ.setdefault("MPLBACKEND", "Agg")
    # --debug, -q/--quiet and -v/--verbose are taken anywhere on the line
    debug = "--debug" in argv or os.environ.get("RIDSIM_DEBUG") == "1"
    quiet = bool({"-q", "--quiet"} & set(argv))
    verbose = bool({"-v", "--verbose"} & set(argv))
    argv = [a for a in argv if a not in ("--debug", "-q", "--quiet", "-v", "--verbose")]
    _warnings_to_stderr(logging_level(quiet, verbose))
    restore = _install_interrupts()
    from ..io import archive
    archive.command_line = " ".join(["ridsim", *argv])
    try:
        args = parser().parse_args(argv)
        args.quiet = quiet
        _check_targets(args)
        # a cold build takes a while: say so on stderr, except for --json and --quiet
        announce_to(None if getattr(args, "json", False) or quiet
                    else lambda text: print(text, file=sys.stderr, flush=True))
        getattr(cli, f"cmd_{args.command}")(args)
    except RidsimError as error:
        print(f"ridsim: error: {one_line(error)}", file=sys.stderr)
        return error.exit_code
    except BrokenPipeError:
        # the reader went away (`| head`): end quietly, and keep Python's own flush at exit
        # from failing on the closed pipe
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        print("ridsim: interrupted", file=sys.stderr)
        return 130
    except OSError as error:          # the machine said no: a full disk, a read-only place, ...
        if debug:
            raise
        where = f"{one_line(error.filename)}: " if getattr(error, "filename", None) else ""
        print(f"ridsim: error: {where}{one_line(error.strerror or error)} (nothing "
              "half-written is left in its place)", file=sys.stderr)
        return 1
    except Exception as error:                     # a bug: one line, the traceback on request
        if debug:
            raise
        print(f"ridsim: internal error: {type(error).__name__}: {one_line(error)} — a bug in "
              "ridsim_sym; run with --debug for the traceback", file=sys.stderr)
        return 1
    finally:
        announce_to(None)
        # from Python the caller's handlers come back; as the command, a Ctrl-C while the
        # interpreter winds down ends it at once with 130 (not killed by the signal)
        restore() if in_process else _quiet_exit_on_interrupt()
    return 0
