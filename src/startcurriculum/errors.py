"""Errors a user can cause: each is reported as one clear line, never a traceback."""

from __future__ import annotations


class UserError(ValueError):
    """A mistake in user input (a name, a file, an argument), with a message that says what
    is wrong and what is valid. The command line prints it as one line and exits non-zero."""


def one_line(text: str) -> str:
    """``text`` as one printable line: runs of whitespace (line breaks included) become one
    space and other unprintable characters (an escape sequence, a record separator quoted
    from user input) are written as escapes, so a terminal shows exactly one line."""
    words = str(text).split()
    return " ".join(
        "".join(c if c.isprintable() else c.encode("unicode_escape").decode() for c in word)
        for word in words
    )


def warn(message: str) -> None:
    """Report something the program recovered from, as one line on stderr."""
    import sys

    print(f"startcurriculum: warning: {one_line(message)}", file=sys.stderr, flush=True)
