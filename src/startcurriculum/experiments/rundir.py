"""A run directory: config, metrics written row by row, map snapshots, atomic checkpoints.

Every file that matters survives a kill at any moment: checkpoints and snapshots are written
to a temporary file and moved into place, metric rows are flushed and synced one by one, and a
resumed run first cuts ``metrics.csv`` back to the rows its checkpoint accounts for.
"""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from startcurriculum.errors import UserError

CONFIG = "config.json"
METRICS = "metrics.csv"
CHECKPOINT = "checkpoint.pt"
DONE = "done.json"
CODE = "code.json"
MAPS = "maps"


def atomic_write(path: Path, write: Callable[[Any], None], binary: bool = True) -> None:
    """Write a file through ``write(handle)`` so that readers see the old or the new file only."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb" if binary else "w") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


class RunDirectory:
    """Files of one training run under ``path``."""

    def __init__(self, path: Path | str):
        self.path = Path(path)

    # -- layout -----------------------------------------------------------------------------
    @property
    def config_path(self) -> Path:
        return self.path / CONFIG

    @property
    def metrics_path(self) -> Path:
        return self.path / METRICS

    @property
    def checkpoint_path(self) -> Path:
        return self.path / CHECKPOINT

    @property
    def done_path(self) -> Path:
        return self.path / DONE

    @property
    def code_path(self) -> Path:
        return self.path / CODE

    def map_path(self, iteration: int) -> Path:
        return self.path / MAPS / f"iter_{iteration:06d}.npz"

    def holds_run(self) -> bool:
        return self.config_path.exists() or self.metrics_path.exists()

    @property
    def complete(self) -> bool:
        return self.done_path.exists()

    def create(self) -> None:
        """Create the directory, turning permission problems into one clear line."""
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            probe = self.path / ".write-test"
            probe.write_text("")
            probe.unlink()
        except OSError as exc:
            reason = exc.strerror or str(exc)
            raise UserError(f"cannot write to output directory {self.path}: {reason}") from None

    def clear(self) -> None:
        """Remove a previous run's files (only those a run writes)."""
        for path in (
            self.config_path,
            self.metrics_path,
            self.checkpoint_path,
            self.done_path,
            self.code_path,
        ):
            path.unlink(missing_ok=True)
        for leftover in self.path.glob(".*.tmp"):  # an atomic write cut short by a kill
            leftover.unlink(missing_ok=True)
        maps = self.path / MAPS
        if maps.is_dir():
            for snapshot in maps.glob("*"):
                if snapshot.is_file():
                    snapshot.unlink()

    # -- metrics ----------------------------------------------------------------------------
    def read_metrics(self) -> list[dict[str, str]]:
        """Complete rows of metrics.csv (a partial trailing line is ignored)."""
        if not self.metrics_path.exists():
            return []
        text = self.metrics_path.read_text()
        lines = text.splitlines(keepends=True)
        if lines and not lines[-1].endswith("\n"):
            lines = lines[:-1]
        reader = csv.DictReader(io.StringIO("".join(lines)))
        fields = reader.fieldnames or []
        return [row for row in reader if None not in row.values() and len(row) == len(fields)]

    def truncate_metrics(self, rows: int) -> None:
        """Keep the header and the first ``rows`` rows (a resume drops rows past its checkpoint)."""
        kept = self.read_metrics()[:rows]
        if not kept:
            self.metrics_path.unlink(missing_ok=True)
            return
        fields = list(kept[0].keys())

        def write(handle: Any) -> None:
            writer = csv.DictWriter(handle, fieldnames=fields, lineterminator="\n")
            writer.writeheader()
            writer.writerows(kept)

        atomic_write(self.metrics_path, write, binary=False)

    def append_metrics(self, row: dict[str, Any]) -> None:
        """Append one row; a row with new columns (a run resumed by a newer version) first
        rewrites the file atomically with the wider header, earlier rows left blank there."""
        fields = list(row)
        if self.metrics_path.exists():
            with self.metrics_path.open(newline="") as handle:
                header = next(csv.reader(handle), [])
            if header and header != fields:
                fields = header + [f for f in row if f not in header]
                if fields != header:
                    self._rewrite_metrics(fields)
        new = not self.metrics_path.exists()
        with self.metrics_path.open("a", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=fields, lineterminator="\n", restval="")
            if new:
                writer.writeheader()
            writer.writerow({k: _format(v) for k, v in row.items()})
            handle.flush()
            os.fsync(handle.fileno())

    def _rewrite_metrics(self, fields: list[str]) -> None:
        rows = self.read_metrics()

        def write(handle: Any) -> None:
            writer = csv.DictWriter(handle, fieldnames=fields, lineterminator="\n", restval="")
            writer.writeheader()
            writer.writerows(rows)

        atomic_write(self.metrics_path, write, binary=False)

    # -- snapshots and checkpoints ----------------------------------------------------------
    def save_map(self, iteration: int, **arrays: np.ndarray) -> Path:
        path = self.map_path(iteration)
        atomic_write(
            path, lambda handle: np.savez_compressed(handle, iteration=iteration, **arrays)
        )
        return path

    def save_checkpoint(self, state: dict[str, Any]) -> None:
        import torch

        atomic_write(self.checkpoint_path, lambda handle: torch.save(state, handle))

    def load_checkpoint(self) -> dict[str, Any] | None:
        if not self.checkpoint_path.exists():
            return None
        import torch

        return torch.load(self.checkpoint_path, map_location="cpu", weights_only=False)

    def read_code_records(self) -> list[dict[str, Any]]:
        """The records of ``code.json``; an unreadable file (a hand edit) reads as none."""
        try:
            records = json.loads(self.code_path.read_text())
        except (OSError, ValueError):
            return []
        return [r for r in records if isinstance(r, dict)] if isinstance(records, list) else []

    def record_code(self, record: dict[str, Any]) -> None:
        """Append ``record`` (:func:`~startcurriculum.experiments.provenance.code_record`) to
        ``code.json``, first dropping records of invocations that started at or after its
        iteration: they produced nothing that the run still holds."""
        start = record["started_at_iteration"]
        kept = [r for r in self.read_code_records() if r.get("started_at_iteration", -1) < start]
        text = json.dumps([*kept, record], indent=2) + "\n"
        atomic_write(self.code_path, lambda handle: handle.write(text), binary=False)

    def mark_done(self, summary: dict[str, Any]) -> None:
        text = json.dumps(summary, indent=2, sort_keys=True) + "\n"
        atomic_write(self.done_path, lambda handle: handle.write(text), binary=False)


def _format(value: Any) -> Any:
    if isinstance(value, float | np.floating):
        return f"{float(value):.6g}"
    return value
