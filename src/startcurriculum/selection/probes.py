"""SG's probes around candidate starts, and a cache of their feasibility per row of a set.

SG over a network model (eq. 10) reads J at s ± Δ·e_k around each proposal s and drops the
probes that are not feasible starts. Where proposals are rows of a fixed set (a
:class:`~startcurriculum.spaces.FiniteStartSet`) a row's probes never change, so
:class:`ProbeCache` checks each row's probes once per Δ and answers later updates from a
table: the key insertion's contact check is most of an SG update without it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np


def probe_states(candidates: np.ndarray, delta: float) -> np.ndarray:
    """SG's probes s ± Δ·e_k around candidates (n, d), as (n · 2d, d): per candidate
    s + Δe_0, …, s + Δe_{d−1}, then s − Δe_0, …, s − Δe_{d−1} (the order
    :func:`~startcurriculum.selection.spatial_gradient.probe_gradient_norm` reads)."""
    candidates = np.asarray(candidates, dtype=float)
    n, dim = candidates.shape
    steps = np.concatenate([np.eye(dim), -np.eye(dim)]) * delta  # (2d, d)
    return (candidates[:, None, :] + steps[None, :, :]).reshape(-1, dim)


class ProbeStore(Protocol):
    """Where a :class:`ProbeCache` keeps its tables between processes (e.g. a checksummed
    file per Δ): ``load`` returns the (n, 2d) table or None (missing, damaged or stale),
    ``save`` stores one."""

    def load(self, delta: float, states: np.ndarray) -> np.ndarray | None: ...

    def save(self, delta: float, states: np.ndarray, table: np.ndarray) -> None: ...


class ProbeCache:
    """The feasibility of the probes of every row of ``states`` (n, d), per Δ.

    ``is_feasible`` is the space's own check, ``(N, d) -> (N,) bool``; the cache's verdicts
    are its verdicts, bit for bit. Without a ``store`` rows are checked as they are first
    probed; with one the whole table for a Δ is loaded on first use, or computed and saved.
    """

    #: rows whose probes one call of ``is_feasible`` checks while a whole table is computed
    CHUNK = 4096

    def __init__(
        self,
        states: np.ndarray,
        is_feasible: Callable[[np.ndarray], np.ndarray],
        store: ProbeStore | None = None,
    ):
        self.states = states
        self.is_feasible = is_feasible
        self.store = store
        self.dim = int(states.shape[1])
        # per Δ: (verdicts (n, 2d), which rows are known)
        self._tables: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        # the rows' bytes, sorted, and the order that sorts them
        self._row_keys: tuple[np.ndarray, np.ndarray] | None = None

    def feasibility(self, candidates: np.ndarray, delta: float) -> np.ndarray:
        """(n · 2d,) feasibility of the probes :func:`probe_states` of candidates (n, d).
        Candidates that are rows of the set are answered from the table for this Δ (checked
        on first sight), others are checked each time."""
        width = 2 * self.dim
        out = np.empty((candidates.shape[0], width), dtype=bool)
        rows = self._rows_of(candidates)
        member = rows >= 0
        if not member.all():
            probes = probe_states(candidates[~member], delta)
            out[~member] = self.is_feasible(probes).reshape(-1, width)
        if member.any():
            table, known = self._table(float(delta))
            rows = rows[member]
            missing = np.unique(rows[~known[rows]])
            if missing.shape[0]:
                probes = probe_states(self.states[missing], delta)
                table[missing] = self.is_feasible(probes).reshape(-1, width)
                known[missing] = True
            out[member] = table[rows]
        return out.reshape(-1)

    def table(self, delta: float) -> np.ndarray:
        """(n, 2d) the feasibility of every row's probes at Δ, computed where not yet known."""
        table, known = self._table(float(delta))
        self._fill(float(delta), table, known)
        return table.copy()

    def _table(self, delta: float) -> tuple[np.ndarray, np.ndarray]:
        entry = self._tables.get(delta)
        if entry is not None:
            return entry
        n, width = self.states.shape[0], 2 * self.dim
        table, known = np.zeros((n, width), dtype=bool), np.zeros(n, dtype=bool)
        if self.store is not None:
            loaded = self.store.load(delta, self.states)
            if loaded is not None and loaded.shape == (n, width):
                table[:], known[:] = loaded, True
            else:
                self._fill(delta, table, known)
                self.store.save(delta, self.states, table)
        self._tables[delta] = (table, known)
        return table, known

    def _fill(self, delta: float, table: np.ndarray, known: np.ndarray) -> None:
        missing = np.flatnonzero(~known)
        for begin in range(0, missing.shape[0], self.CHUNK):
            rows = missing[begin : begin + self.CHUNK]
            probes = probe_states(self.states[rows], delta)
            table[rows] = self.is_feasible(probes).reshape(-1, 2 * self.dim)
            known[rows] = True

    def _rows_of(self, states: np.ndarray) -> np.ndarray:
        """The row of the set equal (byte for byte) to each state, −1 where none is."""
        if self._row_keys is None:
            keys = np.ascontiguousarray(self.states).view(f"V{8 * self.dim}").ravel()
            order = np.argsort(keys, kind="stable")
            self._row_keys = (keys[order], order)
        keys, order = self._row_keys
        wanted = np.ascontiguousarray(states, dtype=float).view(f"V{8 * self.dim}").ravel()
        at = np.minimum(np.searchsorted(keys, wanted), keys.shape[0] - 1)
        return np.where(keys[at] == wanted, order[at], -1)
