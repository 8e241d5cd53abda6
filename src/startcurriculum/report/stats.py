"""Summary statistics over seeds: mean ± standard error, bootstrap intervals, curve areas, and
the aggregates of Agarwal et al. (2021): interquartile mean, stratified bootstrap intervals,
performance profiles and the probability of improvement."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: run scores by stratum (task): one 1-D array per task, a runs × tasks matrix, or one 1-D array
Scores = np.ndarray | Sequence[np.ndarray] | Sequence[Sequence[float]]

# Resampled means are drawn in blocks so that a large sample never needs a
# (resamples × n) index array all at once.
_BOOTSTRAP_BLOCK = 2_000_000


#: fewer runs than this, and a percentile bootstrap over them is no confidence interval: a
#: table prints a group's range instead, and marks a difference's or an aggregate's bracket
FEW_SEEDS = 5
FEW_SEEDS_NOTE = (
    f"† fewer than {FEW_SEEDS} seeds (runs): no confidence interval. A score's bracket "
    "(a–b) is the range of its runs; a difference's or an aggregate's bracket [a, b] † is the "
    "percentile bootstrap's spread over the runs (with 2 seeds, close to the extremes). Both say "
    f"how far the runs spread, not where the mean lies; compare methods with {FEW_SEEDS} seeds "
    "or more."
)


def is_confidence_interval(runs: int) -> bool:
    """Whether a percentile bootstrap over ``runs`` runs is reported as a 95 % CI."""
    return runs >= FEW_SEEDS


def format_interval(
    point: float,
    low: float,
    high: float,
    runs: int,
    *,
    spread: tuple[float, float] | None = None,
    signed: bool = False,
    digits: int = 3,
) -> str:
    """``point [low, high]`` when the bracket is a 95 % CI (:func:`is_confidence_interval`);
    with fewer runs ``point (min–max) †`` given the runs' ``spread`` (a score), else
    ``point [low, high] †`` (a difference or an aggregate: the bootstrap's spread). ``–``
    for a missing point."""
    if np.isnan(point):
        return "–"
    form = f"+.{digits}f" if signed else f".{digits}f"
    if is_confidence_interval(runs):
        return f"{point:{form}} [{low:{form}}, {high:{form}}]"
    if spread is not None:
        return f"{point:{form}} ({spread[0]:{form}}–{spread[1]:{form}}) †"
    return f"{point:{form}} [{low:{form}}, {high:{form}}] †"


def interval_heading(runs: Sequence[int]) -> str:
    """A column's bracket label: ``95% CI`` when every row's is one, else ``interval`` (the
    footnote :data:`FEW_SEEDS_NOTE` says what a † bracket is); ``interval`` too for a column
    with no bracket at all."""
    runs = list(runs)
    return "95% CI" if runs and all(is_confidence_interval(n) for n in runs) else "interval"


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


# --- rliable-style aggregates (Agarwal et al., "Deep RL at the edge of the statistical
# precipice", NeurIPS 2021): our own numpy implementation, the ``rliable`` package is not needed.
# Scores come as strata, one 1-D array of run scores per task (tasks may hold different numbers
# of runs); every bootstrap resamples runs within each stratum, never across tasks.


def interquartile_mean(values: np.ndarray, axis: int = -1, fractional: bool = True) -> np.ndarray:
    """Interquartile mean (IQM) along ``axis``: the mean of the middle 50 % of the values.

    Sort the n values, x₍₁₎ ≤ … ≤ x₍ₙ₎, and let x₍ᵢ₎ cover the rank interval [i − 1, i].
    With ``fractional`` (the default) the IQM is the mean over exactly the rank interval
    [n/4, 3n/4]::

        IQM = (2/n) Σᵢ wᵢ x₍ᵢ₎,   wᵢ = |[i − 1, i] ∩ [n/4, 3n/4]|,

    so a value straddling a quartile counts with the fraction of it inside; e.g. n = 5 gives
    weights (0, ¾, 1, ¾, 0) / 2.5, n = 2 the mean, n = 1 the value itself.

    Agarwal et al. (2021) define the IQM in words as "the mean score of the middle 50 % of the
    runs", and their ``rliable.metrics.aggregate_iqm`` computes it as
    ``scipy.stats.trim_mean(scores, proportiontocut=0.25, axis=None)``: it drops
    k = ⌊n/4⌋ whole values at each end and averages the rest, with no fractional weights.
    ``fractional=False`` computes exactly that. Both agree whenever 4 divides n (e.g. 4 seeds,
    or 10 seeds × 2 tasks); otherwise the trimmed mean keeps more than half of the values
    (n = 5: the middle 3 with equal weight).
    """
    sample = np.moveaxis(np.asarray(values, dtype=float), axis, -1)
    n = sample.shape[-1]
    if n == 0:
        raise ValueError("interquartile_mean needs at least one value")
    ordered = np.sort(sample, axis=-1)
    return ordered @ _iqm_weights(n, fractional)


def _iqm_weights(n: int, fractional: bool) -> np.ndarray:
    """The weights of :func:`interquartile_mean` on the sorted values; they sum to 1."""
    if not fractional:
        k = n // 4
        weights = np.zeros(n)
        weights[k : n - k] = 1.0 / (n - 2 * k)
        return weights
    lower = np.arange(n, dtype=float)  # x₍ᵢ₎ covers [i − 1, i], i = 1 … n
    overlap = np.clip(np.minimum(lower + 1, 0.75 * n) - np.maximum(lower, 0.25 * n), 0.0, None)
    return overlap / (0.5 * n)


def _strata(scores: Scores) -> list[np.ndarray]:
    """Scores as a list of non-empty 1-D float arrays, one per stratum (task): a 1-D array is
    one stratum, a 2-D array (runs × tasks, as in rliable) one per column."""
    if isinstance(scores, np.ndarray):
        if scores.ndim == 1:
            scores = [scores]
        elif scores.ndim == 2:
            scores = list(scores.T)
        else:
            raise ValueError(f"scores must be 1-D, 2-D or a list of 1-D arrays, not {scores.shape}")
    strata = [np.asarray(stratum, dtype=float) for stratum in scores]
    if not strata:
        raise ValueError("scores need at least one stratum")
    for stratum in strata:
        if stratum.ndim != 1 or stratum.size == 0:
            raise ValueError("each stratum must be a non-empty 1-D array of run scores")
    return strata


def stratified_resamples(
    strata: list[np.ndarray], resamples: int, rng: np.random.Generator
) -> list[np.ndarray]:
    """One bootstrap draw per stratum: for a stratum of n runs, a (resamples, n) array of runs
    drawn with replacement from that stratum alone (the stratified bootstrap: every resample
    keeps each task's number of runs, so no task can drop out or be counted twice)."""
    return [
        stratum[rng.integers(0, stratum.size, size=(resamples, stratum.size))] for stratum in strata
    ]


def percentile_interval(
    statistics: np.ndarray, confidence: float = 0.95
) -> tuple[np.ndarray, np.ndarray]:
    """The α/2 and 1 − α/2 quantiles (α = 1 − confidence) of bootstrap statistics along
    axis 0: the percentile bootstrap interval, rliable's default."""
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence}")
    alpha = 1.0 - confidence
    low, high = np.quantile(statistics, [alpha / 2, 1.0 - alpha / 2], axis=0)
    return low, high


def _check_resamples(resamples: int) -> None:
    if resamples < 1:
        raise ValueError(f"resamples must be positive, got {resamples}")


def iqm_ci(
    scores: Scores,
    confidence: float = 0.95,
    resamples: int = 10000,
    rng: np.random.Generator | None = None,
    fractional: bool = True,
) -> tuple[float, float, float]:
    """The IQM of all runs of all tasks pooled (as rliable's ``aggregate_iqm`` pools its
    runs × tasks matrix) and its stratified-bootstrap percentile interval: (IQM, low, high).

    Each resample draws every task's runs with replacement within that task
    (:func:`stratified_resamples`) and takes the pooled IQM. ``rng`` defaults to
    ``Generator(PCG64(0))`` so that a report is reproducible.
    """
    _check_resamples(resamples)
    strata = _strata(scores)
    rng = np.random.default_rng(0) if rng is None else rng
    point = float(interquartile_mean(np.concatenate(strata), fractional=fractional))
    n = sum(stratum.size for stratum in strata)
    block = max(1, _BOOTSTRAP_BLOCK // n)
    values = np.empty(resamples)
    for start in range(0, resamples, block):
        stop = min(start + block, resamples)
        pooled = np.concatenate(stratified_resamples(strata, stop - start, rng), axis=1)
        values[start:stop] = interquartile_mean(pooled, fractional=fractional)
    low, high = percentile_interval(values, confidence)
    return point, float(low), float(high)


def score_distribution(scores: Scores, taus: np.ndarray) -> np.ndarray:
    """The performance profile: for each threshold τ, the fraction of runs with a score
    above τ, each task weighted equally (rliable's run-score distribution)::

        F(τ) = (1/M) Σₘ (1/Nₘ) Σₙ 1[x_{m,n} > τ]

    over M tasks with Nₘ runs each. F falls from 1 to 0 as τ grows; a profile above another
    for every τ is stochastically dominant.
    """
    strata = _strata(scores)
    thresholds = np.asarray(taus, dtype=float)
    return np.mean([_fraction_above(stratum[None, :], thresholds)[0] for stratum in strata], axis=0)


def _fraction_above(samples: np.ndarray, taus: np.ndarray) -> np.ndarray:
    """For (B, n) samples, the (B, len(taus)) fractions of each row's values above each τ."""
    ordered = np.sort(samples, axis=1)
    n = samples.shape[1]
    # the count of values ≤ τ in each sorted row, found row by row without a (B, n, T) array
    at_most = np.stack([np.searchsorted(row, taus, side="right") for row in ordered])
    return 1.0 - at_most / n


def performance_profile(
    scores: Scores,
    taus: np.ndarray,
    confidence: float = 0.95,
    resamples: int = 2000,
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The performance profile F(τ) of :func:`score_distribution` over the grid ``taus`` with
    a pointwise stratified-bootstrap percentile band: (F, low, high), each of len(taus)."""
    _check_resamples(resamples)
    strata = _strata(scores)
    thresholds = np.asarray(taus, dtype=float)
    rng = np.random.default_rng(0) if rng is None else rng
    profile = score_distribution(strata, thresholds)
    draws = stratified_resamples(strata, resamples, rng)
    values = np.mean([_fraction_above(draw, thresholds) for draw in draws], axis=0)
    low, high = percentile_interval(values, confidence)
    return profile, low, high


def _mann_whitney_fraction(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """U / (n m) along the last axis of x (…, n) and y (…, m): the fraction of pairs with
    x > y, ties counting ½."""
    difference = x[..., :, None] - y[..., None, :]
    return np.mean(difference > 0, axis=(-2, -1)) + 0.5 * np.mean(difference == 0, axis=(-2, -1))


def probability_of_improvement(
    x: Scores,
    y: Scores,
    confidence: float = 0.95,
    resamples: int = 10000,
    rng: np.random.Generator | None = None,
) -> tuple[float, float, float]:
    """P(X > Y), the probability that a run of method X scores above a run of method Y on a
    task drawn at random, with a stratified-bootstrap interval: (P, low, high).

    For M tasks, with X's runs x₁ … xₙ and Y's runs y₁ … yₘ on task t::

        P(X > Y) = (1/M) Σₜ Uₜ / (n m),   Uₜ = Σᵢ Σⱼ S(xᵢ, yⱼ),
        S(a, b) = 1 if a > b, ½ if a = b, 0 if a < b,

    Uₜ being the Mann-Whitney U statistic, as in Agarwal et al. (2021) and rliable's
    ``probability_of_improvement``. ``x`` and ``y`` must list the same tasks in the same order.
    Each resample draws X's and Y's runs anew, independently (they are separate runs, not
    pairs) and within each task. P > 0.5 with a lower bound above 0.5 says X is better.
    """
    _check_resamples(resamples)
    x_strata, y_strata = _strata(x), _strata(y)
    if len(x_strata) != len(y_strata):
        raise ValueError(f"x has {len(x_strata)} tasks, y has {len(y_strata)}")
    rng = np.random.default_rng(0) if rng is None else rng
    point = float(
        np.mean([_mann_whitney_fraction(a, b) for a, b in zip(x_strata, y_strata, strict=True)])
    )
    values = np.zeros(resamples)
    for a, b in zip(x_strata, y_strata, strict=True):
        block = max(1, _BOOTSTRAP_BLOCK // (a.size * b.size))
        for start in range(0, resamples, block):
            stop = min(start + block, resamples)
            (draw_a,) = stratified_resamples([a], stop - start, rng)
            (draw_b,) = stratified_resamples([b], stop - start, rng)
            values[start:stop] += _mann_whitney_fraction(draw_a, draw_b)
    values /= len(x_strata)
    low, high = percentile_interval(values, confidence)
    return point, float(low), float(high)
