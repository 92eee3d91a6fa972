"""The library's own exceptions: the CLI turns them into one line and an exit code."""


class RidsimError(Exception):
    """Base class of every error the library raises on purpose."""

    exit_code = 1


class InputError(RidsimError, ValueError):
    """Bad input from a user: unknown name, out-of-range value, unreadable file (exit code 2)."""

    exit_code = 2


class SolveError(RidsimError):
    """A solver did not converge. `partial` holds what was computed before the failure."""

    exit_code = 1

    def __init__(self, message, partial=None):
        super().__init__(message)
        self.partial = partial


class OutputError(RidsimError):
    """An output could not be written where asked; the message says where what was computed
    was kept instead (exit code 1)."""

    exit_code = 1
