"""Summary statistics over seeds: mean ± standard error, bootstrap intervals, curve areas."""

from __future__ import annotations

import numpy as np

# Resampled means are drawn in blocks so that a large sample never needs a
# (resamples × n) index array all at once.
_BOOTSTRAP_BLOCK = 2_000_000


def mean_and_sem(values: np.ndarray, axis: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard error of the mean along ``axis``.

    For n values x_1 … x_n: mean = (1/n) Σ x_i and
    SEM = s / √n with the sample standard deviation s = √(Σ (x_i − mean)² / (n − 1)).
    A single value has SEM 0.
    """
    values = np.asarray(values, dtype=float)
    n = values.shape[axis]
    if n == 0:
        raise ValueError("mean_and_sem needs at least one value")
    mean = values.mean(axis=axis)
    if n == 1:
        return mean, np.zeros_like(mean)
    return mean, values.std(axis=axis, ddof=1) / np.sqrt(n)


def bootstrap_ci(
    values: np.ndarray,
    confidence: float = 0.95,
    resamples: int = 10000,
    rng: np.random.Generator | None = None,
) -> tuple[float, float]:
    """Percentile bootstrap confidence interval of the mean of a 1-D sample.

    Draw ``resamples`` samples of size n with replacement, take each one's mean m_b, and return
    the α/2 and 1 − α/2 quantiles of the m_b with α = 1 − confidence. ``rng`` defaults to
    ``Generator(PCG64(0))`` so a report is reproducible. A constant sample (n = 1 included)
    returns (v, v).
    """
    sample = np.asarray(values, dtype=float)
    if sample.ndim != 1:
        raise ValueError(f"bootstrap_ci needs a 1-D sample, got shape {sample.shape}")
    if sample.size == 0:
        raise ValueError("bootstrap_ci needs at least one value")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence}")
    if resamples < 1:
        raise ValueError(f"resamples must be positive, got {resamples}")
    if np.all(sample == sample[0]):
        # Exact, where floating-point resample means could differ from v in the last bit.
        return float(sample[0]), float(sample[0])
    rng = np.random.default_rng(0) if rng is None else rng
    n = sample.size
    means = np.empty(resamples)
    block = max(1, _BOOTSTRAP_BLOCK // n)
    for start in range(0, resamples, block):
        stop = min(start + block, resamples)
        indices = rng.integers(0, n, size=(stop - start, n))
        means[start:stop] = sample[indices].mean(axis=1)
    alpha = 1.0 - confidence
    low, high = np.quantile(means, [alpha / 2, 1.0 - alpha / 2])
    return float(low), float(high)


def bootstrap_difference_ci(
    a: np.ndarray,
    b: np.ndarray,
    confidence: float = 0.95,
    resamples: int = 10000,
    rng: np.random.Generator | None = None,
) -> tuple[float, float]:
    """Percentile bootstrap interval of mean(a) − mean(b) for two independent 1-D samples.

    Each resample draws both samples anew with replacement (a and b are separate runs, not
    pairs). ``rng`` defaults to ``Generator(PCG64(0))``.
    """
    rng = np.random.default_rng(0) if rng is None else rng
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if x.ndim != 1 or y.ndim != 1 or x.size == 0 or y.size == 0:
        raise ValueError("bootstrap_difference_ci needs two non-empty 1-D samples")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence}")
    means_x = x[rng.integers(0, x.size, size=(resamples, x.size))].mean(axis=1)
    means_y = y[rng.integers(0, y.size, size=(resamples, y.size))].mean(axis=1)
    alpha = 1.0 - confidence
    low, high = np.quantile(means_x - means_y, [alpha / 2, 1.0 - alpha / 2])
    return float(low), float(high)


def area_under_curve(iterations: np.ndarray, success: np.ndarray) -> float:
    """Normalised area under a learning curve.

    With iterations t_0 < … < t_k and success values y_0 … y_k:
    AUC = Σ_j (t_{j+1} − t_j)(y_j + y_{j+1}) / 2 / (t_k − t_0), the trapezoidal integral
    divided by the span, so a success in [0, 1] gives an AUC in [0, 1]. One point gives y_0.
    """
    t = np.asarray(iterations, dtype=float)
    y = np.asarray(success, dtype=float)
    if t.ndim != 1 or t.shape != y.shape:
        raise ValueError(f"iterations {t.shape} and success {y.shape} must be equal 1-D shapes")
    if t.size == 0:
        raise ValueError("area_under_curve needs at least one point")
    if t.size == 1:
        return float(y[0])
    steps = np.diff(t)
    if np.any(steps <= 0):
        raise ValueError("iterations must be strictly increasing")
    return float(np.sum(steps * (y[1:] + y[:-1]) / 2.0) / (t[-1] - t[0]))
