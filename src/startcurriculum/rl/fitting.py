"""The full-batch squared-error loss and its gradient, in slices of rows.

TRPO's critic and the PMN are fit by L-BFGS on every row of a batch (20,000–80,000 on the
MuJoCo tasks), each evaluation a forward and a backward pass through a 64-wide network. Over
the whole batch at once every activation is 5 MB or more and each ReLU, mask and loss term
streams it through memory; in slices of :data:`ROWS_PER_SLICE` rows they stay in cache, and
a fit of the point maze's critic on 20,000 rows takes about three quarters of the time
(``benchmarks/bench_sliced_fit.py`` times both). The loss is the same sum, accumulated slice by
slice; only the order of float additions differs. A batch of one slice or less is evaluated
as one expression, exactly as before.
"""

from __future__ import annotations

from collections.abc import Callable

import torch

#: rows per slice of a loss-and-gradient evaluation (8,192 rows × 64 float32 = 2 MB)
ROWS_PER_SLICE = 8192


def squared_error_backward(
    predict: Callable[[torch.Tensor], torch.Tensor],
    inputs: torch.Tensor,
    targets: torch.Tensor,
    weights: torch.Tensor | None = None,
    rows_per_slice: int = ROWS_PER_SLICE,
) -> torch.Tensor:
    """The mean squared error of ``predict(inputs)`` (one value per row) against ``targets``,
    or with ``weights`` (per row, summing to 1) their weighted sum; its gradient is
    accumulated into the parameters' ``.grad`` (backward), and the loss returned detached.
    Rows are taken ``rows_per_slice`` at a time when there are more."""
    n = inputs.shape[0]
    if n <= rows_per_slice:
        err = predict(inputs) - targets
        per_row = err * err
        loss = per_row.mean() if weights is None else (per_row * weights).sum()
        loss.backward()
        return loss.detach()
    parts = []
    for start in range(0, n, rows_per_slice):
        rows = slice(start, start + rows_per_slice)
        err = predict(inputs[rows]) - targets[rows]
        per_row = err * err
        part = per_row.sum() / n if weights is None else (per_row * weights[rows]).sum()
        part.backward()
        parts.append(part.detach())
    return torch.stack(parts).sum()


def lbfgs_step_or_keep(optimizer: torch.optim.LBFGS, closure: Callable[[], torch.Tensor]) -> bool:
    """``optimizer.step(closure)``, undone when it leaves a parameter non-finite.

    PyTorch's L-BFGS can step to NaN on a fit that is already nearly exact (a curvature pair
    of rounding noise; pytorch/pytorch#5953): seen once in 324 runs of ``benchmark-newer``,
    where the critic of a run at success 0.99 went to NaN in one fit and every later advantage
    with it. The parameters are then set back to where the fit began, so the model stays as it
    was for this batch. Returns whether the step was kept. A fit that ends finite is untouched
    (bit for bit what ``optimizer.step`` gives).
    """
    params = [p for group in optimizer.param_groups for p in group["params"]]
    before = [p.detach().clone() for p in params]
    optimizer.step(closure)
    if all(bool(torch.isfinite(p).all()) for p in params):
        return True
    with torch.no_grad():
        for p, kept in zip(params, before, strict=True):
            p.copy_(kept)
    optimizer.state.clear()
    return False
