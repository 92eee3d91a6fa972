"""Output files written whole or not at all: a figure, a CSV, a matrix file is written to a
scratch file beside it and renamed over it on success, so a full disk or a killed process leaves
the old file (or none), never half of one."""
from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def written(path):
    """A scratch path beside `path` (same suffix, so writers that infer the format from it
    still do) that replaces `path` when the block succeeds and is removed when it fails."""
    path = Path(path)
    scratch = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        yield scratch
        os.replace(scratch, path)
    except OSError as error:                    # said of the file asked for, not the scratch
        if error.filename in (str(scratch), scratch) and error.errno is not None:
            raise type(error)(error.errno, error.strerror, str(path)) from None
        raise
    finally:
        scratch.unlink(missing_ok=True)
