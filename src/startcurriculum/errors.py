"""Errors a user can cause: each is reported as one clear line, never a traceback."""

from __future__ import annotations


class UserError(ValueError):
    """A mistake in user input (a name, a file, an argument), with a message that says what
    is wrong and what is valid. The command line prints it as one line and exits non-zero."""


def warn(message: str) -> None:
    """Report something the program recovered from, as one line on stderr."""
    import sys

    print(f"startcurriculum: warning: {' '.join(message.split())}", file=sys.stderr, flush=True)
