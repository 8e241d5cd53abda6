"""SG: the spatial gradient curriculum, paper eq. 10/11 — starts at the frontier of ability."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from startcurriculum.selection.base import SELECTORS, SelectionContext, normalize
from startcurriculum.selection.probes import probe_states


def grid_gradient_norm(
    values: np.ndarray, free: np.ndarray, half_one_sided: bool = True
) -> np.ndarray:
    """‖∇J‖ on a grid by finite differences between neighbouring cells (eq. 11).

    Along each axis, a free cell with both neighbours free uses the central difference
    ½(J[i+1] − J[i−1]); with one neighbour blocked (a wall or the grid's edge) the one-sided
    difference J[nbr] − J[i], times ½ when ``half_one_sided`` (the released code keeps the ½);
    with both blocked, 0. The score is the L2 norm over axes, 0 on walls.
    """
    values = np.where(free, values, 0.0)
    squared = np.zeros(values.shape)
    for axis in range(values.ndim):
        j_plus, ok_plus = _neighbour(values, free, axis, +1)
        j_minus, ok_minus = _neighbour(values, free, axis, -1)
        diff = _difference(values, j_plus, ok_plus, j_minus, ok_minus, half_one_sided)
        squared += diff**2
    return np.where(free, np.sqrt(squared), 0.0)


def _neighbour(
    values: np.ndarray, free: np.ndarray, axis: int, step: int
) -> tuple[np.ndarray, np.ndarray]:
    """The neighbour's value and whether it is a free cell inside the grid, per cell."""
    shifted_values = np.zeros(values.shape)
    shifted_free = np.zeros(free.shape, dtype=bool)
    n = values.shape[axis]
    src = [slice(None)] * values.ndim
    dst = [slice(None)] * values.ndim
    if step > 0:
        src[axis], dst[axis] = slice(1, n), slice(0, n - 1)
    else:
        src[axis], dst[axis] = slice(0, n - 1), slice(1, n)
    shifted_values[tuple(dst)] = values[tuple(src)]
    shifted_free[tuple(dst)] = free[tuple(src)]
    return shifted_values, shifted_free


def probe_gradient_norm(
    predict: Callable[[np.ndarray], np.ndarray],
    candidates: np.ndarray,
    values: np.ndarray,
    delta: float,
    feasible: Callable[[np.ndarray], np.ndarray] | None = None,
    half_one_sided: bool = True,
    probe_feasible: Callable[[np.ndarray, float], np.ndarray] | None = None,
) -> np.ndarray:
    """‖∇J‖ at arbitrary states by central differences with step Δ per dimension (eq. 11).

    All 2·d probes s ± Δ·e_k of all candidates go through ``predict`` in one batched call.
    A probe that is not a feasible start (inside a wall, outside the arena) is treated like a
    blocked neighbour on the grid: that axis uses the one-sided difference against the
    candidate's own value J(s) (times ½ when ``half_one_sided``), and 0 if both probes of the
    axis are infeasible. The differences are not divided by Δ — a common factor that the
    normalisation of eq. 11 cancels. ``probe_feasible(candidates, Δ)``, where given, says
    which probes are feasible in place of ``feasible`` (the same verdicts, from a table).
    """
    if delta <= 0:
        raise ValueError(f"the SG probe step delta must be positive, got {delta}")
    candidates = np.asarray(candidates, dtype=float)
    n, dim = candidates.shape
    probes = probe_states(candidates, delta)
    if probe_feasible is not None:
        ok = np.asarray(probe_feasible(candidates, delta), dtype=bool)
    elif feasible is not None:
        ok = feasible(probes)
    else:
        ok = np.ones(probes.shape[0], dtype=bool)
    predicted: np.ndarray = np.zeros(probes.shape[0])
    if ok.any():
        predicted[ok] = predict(probes[ok])
    predicted = predicted.reshape(n, 2, dim)
    ok = ok.reshape(n, 2, dim)
    j_plus, j_minus = predicted[:, 0, :], predicted[:, 1, :]
    ok_plus, ok_minus = ok[:, 0, :], ok[:, 1, :]
    centre = np.asarray(values, dtype=float)[:, None]
    diff = _difference(centre, j_plus, ok_plus, j_minus, ok_minus, half_one_sided)
    return np.sqrt((diff**2).sum(axis=1))


def _difference(
    centre: np.ndarray,
    j_plus: np.ndarray,
    ok_plus: np.ndarray,
    j_minus: np.ndarray,
    ok_minus: np.ndarray,
    half_one_sided: bool,
) -> np.ndarray:
    """One axis of eq. 11: central ½(J+ − J−) where both neighbours are usable, one-sided
    against the centre (×½ when ``half_one_sided``) where one is, 0 where neither is."""
    one_sided = 0.5 if half_one_sided else 1.0
    return np.where(
        ok_plus & ok_minus,
        0.5 * (j_plus - j_minus),
        np.where(
            ok_plus,
            one_sided * (j_plus - centre),
            np.where(ok_minus, one_sided * (centre - j_minus), 0.0),
        ),
    )


@dataclass
class SpatialGradientSettings:
    half_one_sided: bool = field(
        default=True,
        metadata={
            "help": "SG: drop the ½ on one-sided differences at walls (the released code keeps it)",
            "flag": "sg-full-one-sided",
        },
    )
    delta: float = field(
        default=1.0, metadata={"help": "SG with a network PM: probe step Δ per axis"}
    )

    def __post_init__(self) -> None:
        if not self.delta > 0:
            raise ValueError(f"delta (Δ) must be positive, got {self.delta!r}")


@SELECTORS.register(
    "sg", SpatialGradientSettings, "spatial gradient: P ∝ ‖∇J‖ (eq. 10, 11)", default=True
)
class SpatialGradient:
    """P(s₀ = s) ∝ ‖∇_s J(s)‖₂ (eq. 10), by finite differences (eq. 11).

    On a map, differences between neighbouring cells; on proposal states, probes at ± Δ per
    dimension through the PM model (Δ = 1.0 length unit in the continuous maze). Candidates
    whose score is 0 get no probability; if every score is 0 the distribution is uniform.
    ``half_one_sided=False`` drops the ½ on one-sided differences at walls and edges.
    """

    name = "sg"

    def __init__(self, half_one_sided: bool = True, delta: float = 1.0):
        if delta <= 0:
            raise ValueError(f"the SG probe step delta must be positive, got {delta}")
        self.half_one_sided = bool(half_one_sided)
        self.delta = float(delta)

    def scores(self, context: SelectionContext) -> np.ndarray:
        if context.on_grid:
            return grid_gradient_norm(context.values, context.free, self.half_one_sided)
        if context.predict is None:
            raise ValueError("SG on proposal states needs the PM model's predict function")
        assert context.candidates is not None  # not on the grid: there are candidates
        return probe_gradient_norm(
            context.predict,
            context.candidates,
            context.values,
            self.delta,
            context.feasible,
            self.half_one_sided,
            context.probe_feasible,
        )

    def probabilities(self, context: SelectionContext) -> np.ndarray:
        return normalize(self.scores(context), context.free)
