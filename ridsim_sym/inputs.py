"""Reading the user's input files (vehicle and study TOML, course CSV) so that any file a user
can point at gives one InputError, never a traceback or a hang: regular files only (not a
device such as /dev/zero, not a folder), at most MAX_INPUT_BYTES, UTF-8, and TOML no deeper than
the standard parser can take."""
from __future__ import annotations

import errno
import os
import stat
import tomllib
from pathlib import Path

from .errors import InputError

# A vehicle or study file is a few kB; a course CSV of 100 000 points about 3 MB.
MAX_INPUT_BYTES = 20_000_000


def require_regular(path, what: str) -> Path:
    """InputError unless `path` is a regular file, checked without opening it (opening a FIFO
    blocks until something writes to it: a hang, not an error)."""
    path = Path(path)
    try:
        mode = os.stat(path).st_mode
    except OSError as error:
        raise InputError(f"cannot read {what} {path}: {error.strerror or error}") from None
    if not stat.S_ISREG(mode):
        kind = (os.strerror(errno.EISDIR) if stat.S_ISDIR(mode)            # as open() said
                else "a FIFO (named pipe)" if stat.S_ISFIFO(mode) else "a device or socket")
        raise InputError(f"cannot read {what} {path}: {kind}, not a regular file")
    return path


def read_text(path, what: str) -> str:
    """The text of the `what` file at `path` (e.g. "vehicle file")."""
    path = require_regular(path, what)
    try:
        # O_NONBLOCK: should the path have become a FIFO since the check, open does not wait
        with os.fdopen(os.open(path, os.O_RDONLY | os.O_NONBLOCK), "rb") as handle:
            mode = os.fstat(handle.fileno()).st_mode
            if not stat.S_ISREG(mode):
                raise InputError(f"cannot read {what} {path}: not a regular file")
            data = handle.read(MAX_INPUT_BYTES + 1)
    except OSError as error:
        raise InputError(f"cannot read {what} {path}: {error.strerror or error}") from None
    if len(data) > MAX_INPUT_BYTES:
        raise InputError(f"{what} {path}: larger than {MAX_INPUT_BYTES // 1_000_000} MB")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise InputError(f"{what} {path}: not UTF-8 text (byte {error.start})") from None


def read_toml(path, what: str) -> dict:
    text = read_text(path, what)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{path}: not valid TOML ({error})") from None
    except RecursionError:
        raise InputError(f"{path}: nested too deeply to be a {what}") from None
