"""Errors a user can cause: each is reported as one clear line, never a traceback."""

from __future__ import annotations


class UserError(ValueError):
    """A mistake in user input (a name, a file, an argument), with a message that says what
    is wrong and what is valid. The command line prints it as one line and exits non-zero."""
