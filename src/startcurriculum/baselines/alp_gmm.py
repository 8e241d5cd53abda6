"""ALP-GMM over start states (Portelas, Colas, Hofmann, Oudeyer 2019, "Teacher algorithms for
curriculum learning of Deep RL in continuously parameterized environments", CoRL).

SAGG-RIAC's successor: instead of boxes, a Gaussian mixture over (start, absolute learning
progress) tells where the learner's results are changing.

- **Absolute learning progress (ALP)** of an episode from start s with outcome r: the start's
  nearest neighbour s' among the earlier episodes (Euclidean, in the space's bounds scaled to
  [0, 1]) had outcome r', and ALP = |r − r'|. Outcomes are success (0/1; with a sparse reward,
  the episode's return) or SAGG-RIAC's distance competence (``outcome``).
- **The mixture**: at an update (every ``update_every`` iterations) once ``fit_rate``
  episodes have come in since the last fit (Portelas et al. refit every 250 episodes; 0
  refits at every update), Gaussian mixtures of k = 2 … ``max_components`` full-covariance
  components are fitted by EM on the last ``fit_window`` points (s scaled to [0, 1], ALP),
  and the one of lowest AIC is kept.
- **Sampling**: with probability ``random_share`` a start is uniform over the feasible space;
  otherwise component c is chosen with probability ∝ its mean ALP (the ALP coordinate of its
  mean; uniform over components when all are 0) and the start is drawn from its Gaussian's
  marginal over s, rejected while infeasible (a bounded number of tries, then uniform).
  On a discrete space a draw is snapped to its cell's centre.

Before the first fit every start is uniform, as Portelas et al. bootstrap with random tasks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from startcurriculum.baselines.base import BASELINES, check_choice, check_fraction, check_integer
from startcurriculum.baselines.sagg_riac import episode_competences
from startcurriculum.episodes import TrajectoryBatch
from startcurriculum.registry import BuildContext
from startcurriculum.spaces import StartSpace

OUTCOMES = ("success", "competence")
#: EM stops after this many iterations or when the mean log-likelihood per point gains less
#: than _TOL (scikit-learn's GaussianMixture defaults)
_EM_ITERATIONS = 100
_TOL = 1e-3
#: added to every covariance's diagonal (units of the scaled space): a component on one cell
#: or one ALP value keeps a finite density
_REG = 1e-3
#: rejection rounds of a component's draws before the missing starts fall back to uniform
_TRIES = 10


@dataclass
class Mixture:
    """A Gaussian mixture: weights (k,), means (k, D), covariances (k, D, D)."""

    weights: np.ndarray
    means: np.ndarray
    covariances: np.ndarray

    def to_dict(self) -> dict[str, object]:
        return {"weights": self.weights, "means": self.means, "covariances": self.covariances}

    @classmethod
    def from_dict(cls, state: dict[str, Any]) -> Mixture:
        means = np.array(state["means"], dtype=float)
        k, dim = means.shape
        return cls(
            np.array(state["weights"], dtype=float).reshape(k),
            means,
            np.array(state["covariances"], dtype=float).reshape(k, dim, dim),
        )


def _log_densities(
    points: np.ndarray, log_weights: np.ndarray, means: np.ndarray, covariances: np.ndarray
) -> np.ndarray:
    """log(w_c · N(x | μ_c, Σ_c)) for every point and component, (n, C)."""
    precision = np.linalg.inv(covariances)  # (C, D, D): small matrices, one call
    diff = points[None, :, :] - means[:, None, :]  # (C, n, D)
    mahalanobis = np.sum(np.matmul(diff, precision) * diff, axis=2)  # (C, n)
    log_det = np.linalg.slogdet(covariances)[1]  # (C,)
    log_norm = -0.5 * (points.shape[1] * math.log(2.0 * math.pi) + log_det)
    return (log_weights[:, None] + log_norm[:, None] - 0.5 * mahalanobis).T


def _seed_means(points: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """k-means++ seeding: the first mean a random point, each next one a point drawn with
    probability ∝ its squared distance to the nearest mean so far (repeats where fewer than
    k points are distinct)."""
    means = [points[rng.integers(points.shape[0])]]
    nearest = np.sum((points - means[0]) ** 2, axis=1)
    for _ in range(1, k):
        total = nearest.sum()
        pick = rng.choice(points.shape[0], p=nearest / total) if total > 0 else 0
        means.append(points[pick])
        nearest = np.minimum(nearest, np.sum((points - points[pick]) ** 2, axis=1))
    return np.array(means, dtype=float)


def fit_mixtures(
    points: np.ndarray, ks: list[int], rng: np.random.Generator
) -> list[tuple[Mixture, float]]:
    """EM for full-covariance mixtures of each k in ``ks``, all in lockstep (one array of
    every model's components, so that numpy's per-call cost is paid once per EM step, not once
    per model); returns each model and its total log-likelihood.

    Each model starts from a hard assignment of every point to the nearest of its k seeded
    means (:func:`_seed_means`), as k-means initialises a mixture, and stops when its
    log-likelihood per point gains less than ``_TOL`` (or after ``_EM_ITERATIONS`` steps);
    EM never lowers a model's likelihood, so the models still running do not disturb it."""
    n, dim = points.shape
    sizes = np.asarray(ks, dtype=np.int64)
    first = np.concatenate([[0], np.cumsum(sizes)[:-1]])  # each model's first component
    resp = np.zeros((n, int(sizes.sum())))
    for offset, k in zip(first.tolist(), ks, strict=True):
        seeds = _seed_means(points, k, rng)
        assign = np.argmin(np.sum((points[:, None, :] - seeds[None]) ** 2, axis=2), axis=1)
        resp[np.arange(n), offset + assign] = 1.0
    log_weights, means, covariances = _maximise(points, resp)
    # The models still running (their components side by side in the arrays, in order):
    # a converged model leaves the arrays, so that the others' steps no longer pay for it.
    active = list(range(len(ks)))
    block = sizes.copy()
    previous = np.full(len(ks), -math.inf)
    likelihood = previous
    final: list[tuple[np.ndarray, np.ndarray, np.ndarray, float] | None] = [None] * len(ks)
    for _ in range(_EM_ITERATIONS):
        starts = np.concatenate([[0], np.cumsum(block)[:-1]])
        owner = np.repeat(np.arange(len(active)), block)
        joint = _log_densities(points, log_weights, means, covariances)  # (n, C)
        top = np.maximum.reduceat(joint, starts, axis=1)  # (n, M)
        shifted = np.exp(joint - top[:, owner])
        per_point = top + np.log(np.add.reduceat(shifted, starts, axis=1))  # (n, M)
        likelihood = per_point.sum(axis=0)
        done = likelihood - previous < _TOL * n
        for j in np.flatnonzero(done).tolist():
            lo, hi = int(starts[j]), int(starts[j] + block[j])
            final[active[j]] = (
                log_weights[lo:hi],
                means[lo:hi],
                covariances[lo:hi],
                float(likelihood[j]),
            )
        if done.all():
            break
        keep = ~done
        resp = np.exp(joint - per_point[:, owner])[:, keep[owner]]
        log_weights, means, covariances = _maximise(points, resp)
        active = [model for model, kept in zip(active, keep.tolist(), strict=True) if kept]
        block, previous, likelihood = block[keep], likelihood[keep], likelihood[keep]
    else:  # still improving after _EM_ITERATIONS: each one's latest model
        starts = np.concatenate([[0], np.cumsum(block)[:-1]])
        for j, model in enumerate(active):
            lo, hi = int(starts[j]), int(starts[j] + block[j])
            final[model] = (
                log_weights[lo:hi],
                means[lo:hi],
                covariances[lo:hi],
                float(likelihood[j]),
            )
    fitted = []
    for done_model in final:
        assert done_model is not None  # every model ended in the loop or after it
        weights, mu, sigma, value = done_model
        fitted.append((Mixture(np.exp(weights), mu.copy(), sigma.copy()), value))
    return fitted


def fit_mixture(points: np.ndarray, k: int, rng: np.random.Generator) -> tuple[Mixture, float]:
    """EM for one k-component mixture (:func:`fit_mixtures`)."""
    return fit_mixtures(points, [k], rng)[0]


def _maximise(points: np.ndarray, resp: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The M-step: log-weights, means and covariances (plus ``_REG``) from responsibilities
    (n, C), each point's responsibilities summing to 1 within every model (so a model's
    masses sum to n); a component with no points keeps a sliver of weight."""
    n, dim = points.shape
    mass = resp.sum(axis=0) + 1e-12  # (C,)
    means = (resp.T @ points + 1e-12 * points.mean(axis=0)) / mass[:, None]
    diff = points[None, :, :] - means[:, None, :]  # (C, n, D)
    covariances = np.matmul(np.swapaxes(diff * resp.T[:, :, None], 1, 2), diff)
    covariances /= mass[:, None, None]
    covariances += _REG * np.eye(dim)[None]
    return np.log(mass / n), means, covariances


def aic(log_likelihood: float, k: int, dim: int) -> float:
    """Akaike's criterion, 2 · parameters − 2 · log-likelihood, of a full-covariance mixture."""
    parameters = (k - 1) + k * dim + k * dim * (dim + 1) // 2
    return 2.0 * parameters - 2.0 * log_likelihood


def nearest_outcomes(
    queries: np.ndarray, history: np.ndarray, outcomes: np.ndarray, chunk: int = 4096
) -> np.ndarray:
    """The outcome of each query's nearest history point (Euclidean; the latest among equally
    near ones, as it reflects the current policy best)."""
    found = np.empty(queries.shape[0])
    # float32 halves the work; equal rows still give equal distances, so ties stay ties
    history32 = np.ascontiguousarray(history[::-1], dtype=np.float32)
    reversed_outcomes = outcomes[::-1]
    squares = np.sum(history32**2, axis=1)
    for start in range(0, queries.shape[0], chunk):
        part = queries[start : start + chunk].astype(np.float32)
        # ‖q‖² is the same along a row: the nearest point minimises ‖h‖² − 2 q·h
        distances = squares[None, :] - 2.0 * (part @ history32.T)
        found[start : start + chunk] = reversed_outcomes[np.argmin(distances, axis=1)]
    return found


class AlpGmm:
    """ALP-GMM start generation (Portelas et al. 2019; :mod:`startcurriculum.baselines.alp_gmm`).

    ``history`` bounds the episodes kept for the nearest-neighbour search (the latest); all
    randomness of the fits comes from the generator's own ``rng``, the starts' from
    :meth:`sample`'s. Episodes of one iteration find their neighbours among the earlier
    iterations' episodes, not among each other.
    """

    def __init__(
        self,
        space: StartSpace,
        update_every: int = 5,
        fit_window: int = 250,
        fit_rate: int = 250,
        max_components: int = 10,
        random_share: float = 0.2,
        outcome: str = "success",
        history: int = 20_000,
        rng: np.random.Generator | None = None,
    ):
        self.update_every = check_integer("update_every (l)", update_every, 1)
        AlpGmmSettings(fit_window, fit_rate, max_components, random_share, outcome, history)
        self.fit_window = int(fit_window)
        self.fit_rate = int(fit_rate)
        self.max_components = int(max_components)
        self.history = int(history)
        self.space = space
        self.random_share = float(random_share)
        self.outcome = outcome
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._low = np.asarray(space.low, dtype=float).reshape(space.dim)
        self._high = np.asarray(space.high, dtype=float).reshape(space.dim)
        if not (np.isfinite(self._low).all() and np.isfinite(self._high).all()):
            raise ValueError("ALP-GMM needs a start space with finite bounds (it scales them)")
        self._extent = np.where(self._high > self._low, self._high - self._low, 1.0)
        self._cells = space.cells
        if not space.continuous and self._cells is None:
            raise ValueError(
                f"ALP-GMM on a discrete start space needs cells; {type(space).__name__} has none"
            )
        self._goal = np.asarray(space.goal_state, dtype=float).reshape(space.dim)
        self.extra_steps = 0
        self.iteration = 0
        self.updates = 0
        self.fallbacks = 0
        self.fits = 0
        self.since_fit = 0  # episodes since the last fit
        self.mixture: Mixture | None = None
        self.seen = np.zeros((0, space.dim))  # scaled starts of earlier episodes
        self.seen_outcomes = np.zeros(0)
        self.window = np.zeros((0, space.dim + 1))  # (scaled start, ALP), latest last
        self.last_mean_alp = math.nan

    # -- the seam ---------------------------------------------------------------------------
    def begin(self) -> None:
        """Nothing to prepare: before the first fit the starts are uniform."""

    def scale(self, states: np.ndarray) -> np.ndarray:
        return (np.asarray(states, dtype=float) - self._low) / self._extent

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n feasible starts: uniform with probability ``random_share`` (always before the
        first fit), else from a component chosen ∝ its mean ALP."""
        if self.mixture is None:
            return self._uniform(n, rng)
        from_mixture = int((rng.random(n) >= self.random_share).sum())
        starts = np.concatenate(
            [self._from_mixture(from_mixture, rng), self._uniform(n - from_mixture, rng)]
        )
        return starts[rng.permutation(n)]

    def observe(self, batch: TrajectoryBatch) -> bool:
        """ALP of each episode against the earlier ones; every ``update_every`` iterations an
        update (True), which refits the mixture once ``fit_rate`` episodes came in since the
        last fit."""
        starts = np.asarray(batch.starts, dtype=float).reshape(-1, self.space.dim)
        if self.outcome == "success":
            outcomes = np.asarray(batch.success, dtype=float)
        else:
            outcomes = episode_competences(batch, self._goal)
        scaled = self.scale(starts)
        if starts.shape[0]:
            if self.seen.shape[0]:
                alp = np.abs(outcomes - nearest_outcomes(scaled, self.seen, self.seen_outcomes))
            else:
                alp = np.zeros(starts.shape[0])  # nothing earlier: no progress measurable
            points = np.column_stack([scaled, alp])
            self.window = np.concatenate([self.window, points])[-self.fit_window :]
            self.seen = np.concatenate([self.seen, scaled])[-self.history :]
            self.seen_outcomes = np.concatenate([self.seen_outcomes, outcomes])[-self.history :]
            self.since_fit += int(starts.shape[0])
        self.iteration += 1
        if self.iteration % self.update_every:
            return False
        self.updates += 1
        if self.window.shape[0] >= 2 and (self.mixture is None or self.since_fit >= self.fit_rate):
            self.mixture = self._fit(self.window)
            self.last_mean_alp = float(self.window[:, -1].mean())
            self.fits += 1
            self.since_fit = 0
        return True

    # -- the mixture ------------------------------------------------------------------------
    def _fit(self, points: np.ndarray) -> Mixture:
        """The lowest-AIC mixture of 2 … max_components components (at most one per point)."""
        ks = list(range(2, min(self.max_components, points.shape[0]) + 1))
        fitted = fit_mixtures(points, ks, self.rng)
        scores = [aic(value, k, points.shape[1]) for (_, value), k in zip(fitted, ks, strict=True)]
        return fitted[int(np.argmin(scores))][0]

    def component_probabilities(self) -> np.ndarray:
        """P(component) ∝ its mean ALP (clipped at 0); uniform when every one is 0."""
        if self.mixture is None:
            return np.zeros(0)
        progress = np.maximum(self.mixture.means[:, -1], 0.0)
        total = progress.sum()
        if not total > 0:
            return np.full(progress.size, 1.0 / progress.size)
        return progress / total

    def _from_mixture(self, n: int, rng: np.random.Generator) -> np.ndarray:
        dim = self.space.dim
        if n == 0:
            return np.zeros((0, dim))
        mixture = self.mixture
        assert mixture is not None
        counts = rng.multinomial(n, self.component_probabilities())
        parts = []
        for component, count in enumerate(counts.tolist()):
            if not count:
                continue
            mean = mixture.means[component, :dim]
            chol = np.linalg.cholesky(mixture.covariances[component, :dim, :dim])
            found = np.zeros((0, dim))
            for _ in range(_TRIES):
                missing = count - found.shape[0]
                if missing == 0:
                    break
                draws = mean + rng.normal(size=(missing * 4, dim)) @ chol.T
                states = self._low + np.clip(draws, 0.0, 1.0) * self._extent
                states = states[self.space.is_feasible(states)]
                if not self.space.continuous:
                    cells = self._cells
                    assert cells is not None  # a discrete space has cells (__init__ checks)
                    states = cells.cell_center_of_coords(cells.cell_coords(states))
                found = np.concatenate([found, states[:missing]])
            self.fallbacks += count - found.shape[0]
            parts.append(np.concatenate([found, self._uniform(count - found.shape[0], rng)]))
        return np.concatenate(parts)

    def _uniform(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return self.space.sample_uniform(n, rng).astype(float).reshape(-1, self.space.dim)

    # -- reporting --------------------------------------------------------------------------
    def stats(self) -> dict[str, float]:
        """``alp_components`` (of the current mixture; 0 before the first fit),
        ``alp_mean`` (mean ALP of the window at the last fit; NaN before it),
        ``alp_fallbacks`` (mixture draws that fell back to uniform, in all), ``alp_fits``
        (mixtures fitted so far)."""
        return {
            "alp_components": float(0 if self.mixture is None else self.mixture.weights.size),
            "alp_mean": float(self.last_mean_alp),
            "alp_fallbacks": float(self.fallbacks),
            "alp_fits": float(self.fits),
        }

    # -- checkpointing ----------------------------------------------------------------------
    def state_dict(self) -> dict[str, object]:
        return {
            "iteration": self.iteration,
            "updates": self.updates,
            "fallbacks": self.fallbacks,
            "fits": self.fits,
            "since_fit": self.since_fit,
            "last_mean_alp": self.last_mean_alp,
            "mixture": None if self.mixture is None else self.mixture.to_dict(),
            "seen": self.seen.copy(),
            "seen_outcomes": self.seen_outcomes.copy(),
            "window": self.window.copy(),
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        dim = self.space.dim
        self.iteration = int(state["iteration"])
        self.updates = int(state["updates"])
        self.fallbacks = int(state["fallbacks"])
        self.fits = int(state["fits"])
        self.since_fit = int(state["since_fit"])
        self.last_mean_alp = float(state["last_mean_alp"])
        mixture = state["mixture"]
        self.mixture = None if mixture is None else Mixture.from_dict(mixture)
        self.seen = np.array(state["seen"], dtype=float).reshape(-1, dim)
        self.seen_outcomes = np.array(state["seen_outcomes"], dtype=float).reshape(-1)
        self.window = np.array(state["window"], dtype=float).reshape(-1, dim + 1)
        self.rng.bit_generator.state = state["rng"]


@dataclass
class AlpGmmSettings:
    """ALP-GMM's constants (Portelas et al. 2019's defaults)."""

    fit_window: int = field(
        default=250, metadata={"help": "ALP-GMM: latest episodes the mixture is fitted on"}
    )
    fit_rate: int = field(
        default=250, metadata={"help": "ALP-GMM: episodes between fits (0: at every update)"}
    )
    max_components: int = field(
        default=10, metadata={"help": "ALP-GMM: most Gaussians tried (2 … this, by AIC)"}
    )
    random_share: float = field(
        default=0.2, metadata={"help": "ALP-GMM: share of starts drawn uniformly"}
    )
    outcome: str = field(
        default="success",
        metadata={"help": "ALP-GMM: episode outcome, success or competence", "choices": OUTCOMES},
    )
    history: int = field(
        default=20_000, metadata={"help": "ALP-GMM: earlier episodes kept for the ALP search"}
    )

    def __post_init__(self) -> None:
        check_integer("fit_window", self.fit_window, 2)
        check_integer("fit_rate", self.fit_rate, 0)
        check_integer("max_components", self.max_components, 2)
        check_integer("history", self.history, 1)
        check_fraction("random_share", self.random_share)
        check_choice("outcome", self.outcome, OUTCOMES)


@BASELINES.register(
    "alp-gmm",
    AlpGmmSettings,
    "ALP-GMM (Portelas et al. 2019): starts from Gaussians of high absolute learning progress",
)
def _alp_gmm(settings: AlpGmmSettings, context: BuildContext) -> AlpGmm:
    return AlpGmm(
        context.space, update_every=context.update_every, rng=context.rng, **vars(settings)
    )
