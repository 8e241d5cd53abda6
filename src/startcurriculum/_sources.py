"""A digest of the package's Python sources, taken as the package is imported.

A process runs the code it imported, whatever happens to the files afterwards; the training
loop's provenance record (experiments/provenance.py) compares this digest with the files' at a
run's start, and marks the run when they differ.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

_PACKAGE = Path(__file__).parent


def fingerprint(source: Path | None = None) -> str:
    """A digest of every ``.py`` file under ``source`` (the package directory by default), by
    relative path and content; hidden files and directories (editor locks) are left out."""
    source = _PACKAGE if source is None else Path(source)
    digest = hashlib.sha256()
    for path in sorted(source.rglob("*.py")):
        relative = path.relative_to(source)
        if any(part.startswith(".") for part in relative.parts):
            continue
        digest.update(str(relative).encode())
        try:
            digest.update(hashlib.sha256(path.read_bytes()).digest())
        except OSError:
            digest.update(b"unreadable")
    return digest.hexdigest()


#: the sources as this process imported them
AT_IMPORT = fingerprint()
