"""Trust Region Policy Optimization (Schulman et al. 2015) with GAE (Schulman et al. 2016).

One :meth:`TRPO.update` per batch, with the paper's settings (Table 1; docs/paper-settings.md
§8–§9):

1. advantages by GAE(γ, λ) from the critic's values *before* it is refitted, then normalised;
   a terminated episode ends with V = 0, a truncated one is bootstrapped with V(s_T) unless the
   task counts its horizon as terminal (the paper's mazes, as in the released rllab-based code);
2. the natural gradient direction s ≈ F⁻¹g by ``cg_iters`` conjugate-gradient steps on
   Fisher-vector products (Hessian of the mean KL(old ‖ new), plus damping), by default in
   the Gauss-Newton form Jᵀ H J from cached activations (:meth:`Policy.fisher_product`; the
   same matrix as differentiating the KL twice, ``fisher="autograd"``, at a third of the cost);
3. the step sqrt(2·max_kl / sᵀFs)·s, shrunk by halving until the surrogate improvement is at
   least ``accept_ratio`` of the linear prediction and the mean KL is within ``max_kl``; if no
   trial passes, the old parameters are kept;
4. the critic fit by full-batch L-BFGS (at most ``critic_iters`` iterations) on the mean
   squared error to the Monte-Carlo returns (with discount 1 and a 0/1 goal reward, the
   outcome of the episode: the critic doubles as the paper's PMN).

Speed. Every network pass runs on the *distinct* observations of the batch only (found by
:func:`~startcurriculum.rl.policies.distinct_rows`), weighted by their counts; per-sample
quantities are gathered from those rows. This is exact, not an approximation: the surrogate,
the mean KL and the MSE are sums over samples, and samples with equal observations contribute
equal network terms (for the MSE, Σ_i (V(o) - y_i)² over a group equals n·(V(o) - ȳ)² plus a
constant). A discrete-maze batch of 3200 steps has at most 475 distinct observations, so the
Fisher products and the L-BFGS passes cost a fraction of the per-step computation. For
continuous observations nothing repeats and the batch is used as is.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import numpy as np
import torch
from torch import nn

from startcurriculum.rl.config import TRPOConfig
from startcurriculum.rl.fitting import lbfgs_step_or_keep, squared_error_backward
from startcurriculum.rl.policies import (
    DistParams,
    Policy,
    ValueFunction,
    distinct_rows,
    kl_hessian_product,
)
from startcurriculum.rl.rollout import Rollout


def gae(
    rewards: np.ndarray,
    values: np.ndarray,
    episode: np.ndarray,
    lengths: np.ndarray,
    discount: float,
    lam: float,
    bootstrap: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Generalized advantage estimates and discounted returns of flat, whole episodes.

    A_t = Σ_k (γλ)^k δ_{t+k} with δ_t = r_t + γ V(s_{t+1}) - V(s_t), and R_t = Σ_k γ^k r_{t+k},
    both within the episode. After an episode's last step V is 0 (terminal), or
    ``bootstrap[e]`` = V(s_T) for an episode cut by a time limit: then δ_{T-1} and R_t include
    γ V(s_T), which is the same as adding γ V(s_T) to the last reward.
    Episodes are laid out as rows of a padded (T_max, E) matrix and the recursions run over the
    time index for all episodes at once. Returns float64 arrays aligned with ``rewards``.
    """
    rewards = np.asarray(rewards, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    episode = np.asarray(episode, dtype=np.int64)
    lengths = np.asarray(lengths, dtype=np.int64)
    n = rewards.shape[0]
    if rewards.ndim != 1 or values.shape != (n,) or episode.shape != (n,):
        raise ValueError(
            f"gae needs rewards, values and episode of one shape (N,), got {rewards.shape}, "
            f"{values.shape}, {episode.shape}"
        )
    if lengths.ndim != 1 or np.any(lengths <= 0) or int(lengths.sum()) != n:
        raise ValueError(f"episode lengths must be positive and sum to {n} steps")
    n_episodes = lengths.shape[0]
    if not np.array_equal(episode, np.repeat(np.arange(n_episodes), lengths)):
        raise ValueError("gae needs whole episodes in order: episode must be 0,0,..,1,1,..")
    if n == 0:
        return np.zeros(0), np.zeros(0)
    t_max = int(lengths.max())
    t = np.arange(n) - (np.cumsum(lengths) - lengths)[episode]
    # Time-major padding: row k holds step k of every episode; zeros past an episode's end
    # make V(s_T) = 0 (terminal) and keep both recursions at 0 until the episode's last step.
    r = np.zeros((t_max + 1, n_episodes))
    v = np.zeros((t_max + 1, n_episodes))
    r[t, episode] = rewards
    v[t, episode] = values
    if bootstrap is not None:
        bootstrap = np.asarray(bootstrap, dtype=np.float64)
        if bootstrap.shape != (n_episodes,):
            raise ValueError(f"bootstrap needs one value per episode ({n_episodes})")
        r[lengths - 1, np.arange(n_episodes)] += discount * bootstrap
    delta = r[:-1] + discount * v[1:] - v[:-1]
    adv = np.empty((t_max, n_episodes))
    ret = np.empty((t_max, n_episodes))
    acc_adv = np.zeros(n_episodes)
    acc_ret = np.zeros(n_episodes)
    decay = discount * lam
    for k in range(t_max - 1, -1, -1):
        acc_adv = delta[k] + decay * acc_adv
        acc_ret = r[k] + discount * acc_ret
        adv[k] = acc_adv
        ret[k] = acc_ret
    return adv[t, episode], ret[t, episode]


def conjugate_gradient(
    matvec: Callable[[torch.Tensor], torch.Tensor],
    b: torch.Tensor,
    iters: int,
    residual_tol: float = 1e-10,
) -> torch.Tensor:
    """Approximately solve A x = b for symmetric positive-definite A given only A·v."""
    return _conjugate_gradient(matvec, b, iters, residual_tol)[0]


def _conjugate_gradient(
    matvec: Callable[[torch.Tensor], torch.Tensor],
    b: torch.Tensor,
    iters: int,
    residual_tol: float = 1e-10,
) -> tuple[torch.Tensor, torch.Tensor]:
    """:func:`conjugate_gradient`'s x and A·x; A·x = Σ α_k A·p_k is accumulated from the
    products CG computes anyway, which spares TRPO one more product for sᵀFs."""
    x = torch.zeros_like(b)
    ax = torch.zeros_like(b)
    r = b.clone()
    p = b.clone()
    rr = float(r @ r)
    for _ in range(iters):
        if rr < residual_tol:
            break
        ap = matvec(p)
        curvature = float(p @ ap)
        if not curvature > 0:  # A is not positive definite along p: stop with what we have
            break
        alpha = rr / curvature
        x.add_(p, alpha=alpha)
        ax.add_(ap, alpha=alpha)
        r.add_(ap, alpha=-alpha)
        rr_new = float(r @ r)
        p = r + (rr_new / rr) * p
        rr = rr_new
    return x, ax


class _ParameterVector:
    """The parameters of a module as one flat vector (for CG and the line search)."""

    def __init__(self, params: Sequence[nn.Parameter]):
        self.params = list(params)
        self.sizes = [p.numel() for p in self.params]

    def get(self) -> torch.Tensor:
        return torch.cat([p.detach().reshape(-1) for p in self.params])

    def set(self, flat: torch.Tensor) -> None:
        with torch.no_grad():
            for p, chunk in zip(self.params, torch.split(flat, self.sizes), strict=True):
                p.copy_(chunk.view_as(p))

    @staticmethod
    def flat(grads: Sequence[torch.Tensor]) -> torch.Tensor:
        return torch.cat([g.reshape(-1) for g in grads])


def _weighted(per_row: torch.Tensor, weights: torch.Tensor | None) -> torch.Tensor:
    return per_row.mean() if weights is None else (per_row * weights).sum()


def _subsample(
    obs: torch.Tensor, weights: torch.Tensor | None, every: int
) -> tuple[torch.Tensor, torch.Tensor | None]:
    """Every ``every``-th row of ``obs`` and its weight, renormalised to sum to 1 (the
    Fisher matrix estimated on a subsample: ``TRPOConfig.fisher_subsample``)."""
    if every == 1 or obs.shape[0] <= every:
        return obs, weights
    if weights is None:
        return obs[::every], None
    kept = weights[::every]
    return obs[::every], kept / kept.sum()


class TRPO:
    """TRPO for a :class:`Policy` with a :class:`ValueFunction` baseline (see the module
    docstring for the algorithm). :meth:`update` draws no random numbers."""

    def __init__(
        self, policy: Policy, value_fn: ValueFunction, config: TRPOConfig | None = None
    ) -> None:
        self.policy = policy
        self.value_fn = value_fn
        self.config = (config or TRPOConfig()).validate()
        self._params = _ParameterVector([p for p in policy.parameters() if p.requires_grad])
        #: the last update's GAE before normalisation, one per step (None before the first):
        #: curricula that score starts by it (PLR's positive value loss) read it
        self.last_advantages: np.ndarray | None = None

    def update(self, rollout: Rollout) -> dict[str, float]:
        """One TRPO step and one critic fit on ``rollout``; returns float statistics."""
        cfg = self.config
        n = rollout.num_steps
        if n == 0 or not rollout.has_obs:
            raise ValueError(
                "TRPO.update needs a rollout with observations and actions of every step "
                "(collect records them; run_episodes only with record_obs=True)"
            )
        if cfg.deduplicate:
            rows, index, counts = distinct_rows(rollout.obs)
        else:
            rows, index, counts = np.ascontiguousarray(rollout.obs, np.float32), None, None
        obs_t = torch.from_numpy(rows)
        index_t = None if index is None else torch.from_numpy(index)
        weights_t = None if counts is None else torch.from_numpy((counts / n).astype(np.float32))

        with torch.no_grad():
            row_values = self.value_fn(obs_t).double().numpy()
        values = row_values if index is None else row_values[index]
        advantages, returns = gae(
            rollout.rewards,
            values,
            rollout.episode,
            rollout.lengths,
            cfg.discount,
            cfg.gae_lambda,
            bootstrap=self._bootstrap_values(rollout),
        )
        self.last_advantages = advantages  # normalising below makes a new array
        if cfg.normalize_advantages:
            advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        adv_t = torch.from_numpy(advantages.astype(np.float32))
        actions_t = torch.from_numpy(np.ascontiguousarray(rollout.actions))

        times = {"policy_gradient_time": 0.0, "conjugate_gradient_time": 0.0}
        start = time.perf_counter()
        stats = self._policy_step(obs_t, index_t, weights_t, actions_t, adv_t, times)
        policy_done = time.perf_counter()
        stats.update(self._fit_critic(obs_t, index, counts, returns, values))
        # Wall time of the parts (for profiles): the line search is what the policy step
        # spent after the conjugate gradient.
        stats.update(
            times,
            line_search_time=policy_done - start - sum(times.values()),
            critic_time=time.perf_counter() - policy_done,
        )
        stats.update(
            num_steps=float(n),
            num_episodes=float(rollout.num_episodes),
            success_rate=rollout.success_rate,
            distinct_observations=float(rows.shape[0]),
        )
        return stats

    def _bootstrap_values(self, rollout: Rollout) -> np.ndarray | None:
        """V(s_T) of every episode cut by a time limit (0 for the rest); None when none is."""
        cut = rollout.bootstrap
        if not cut.any():
            return None
        if rollout.final_obs is None:
            raise ValueError("a rollout with truncated episodes to bootstrap needs final_obs")
        out = np.zeros(rollout.num_episodes)
        with torch.no_grad():
            final = torch.from_numpy(np.ascontiguousarray(rollout.final_obs[cut], np.float32))
            out[cut] = self.value_fn(final).double().numpy().reshape(-1)
        return out

    # -- policy -----------------------------------------------------------------------------
    def _policy_step(
        self,
        obs: torch.Tensor,
        index: torch.Tensor | None,
        weights: torch.Tensor | None,
        actions: torch.Tensor,
        adv: torch.Tensor,
        times: dict[str, float],
    ) -> dict[str, float]:
        cfg, policy, params = self.config, self.policy, self._params.params
        start = time.perf_counter()
        dist = policy.distribution(obs)
        logp = policy.log_prob_params(dist, actions, index)
        logp_old = logp.detach()
        # Cloned: a state-independent parameter (the Gaussian log-std) would otherwise alias
        # the live parameter, and the line search's KL would compare the new policy to itself.
        old: DistParams = tuple(d.detach().clone() for d in dist)
        with torch.no_grad():
            entropy = float(_weighted(policy.entropy_params(old), weights))

        def surrogate(new_logp: torch.Tensor) -> torch.Tensor:
            # Importance-sampled advantage; its gradient at θ_old is the policy gradient.
            return (torch.exp(new_logp - logp_old) * adv).mean()

        surr = surrogate(logp)
        surr_old = float(surr.detach())
        g = self._params.flat(torch.autograd.grad(surr, params))
        times["policy_gradient_time"] = time.perf_counter() - start
        rejected = {
            "kl": 0.0,
            "surrogate_gain": 0.0,
            "expected_improvement": 0.0,
            "line_search_steps": float(cfg.line_search_steps),
            "accepted": 0.0,
            "entropy": entropy,
            "grad_norm": float(g.norm()),
        }
        if not torch.isfinite(g).all() or float(g @ g) == 0.0:
            return rejected

        # Fisher-vector products (the Hessian of the mean KL at θ_old), plus damping.
        start = time.perf_counter()
        fisher_obs, fisher_weights = _subsample(obs, weights, cfg.fisher_subsample)
        if cfg.fisher == "analytic":
            fisher = policy.fisher_product(fisher_obs, fisher_weights)
        else:
            fisher = kl_hessian_product(policy, fisher_obs, fisher_weights, params)

        def fisher_vector(v: torch.Tensor) -> torch.Tensor:
            return fisher(v).add_(v, alpha=cfg.damping)

        direction, f_direction = _conjugate_gradient(fisher_vector, g, cfg.cg_iters)
        times["conjugate_gradient_time"] = time.perf_counter() - start
        shs = float(direction @ f_direction)
        if not (math.isfinite(shs) and shs > 0):
            return rejected
        full_step = direction * math.sqrt(2.0 * cfg.max_kl / shs)
        expected = float(g @ full_step)
        rejected["expected_improvement"] = expected
        if not expected > 0:
            return rejected

        theta_old = self._params.get()
        for halvings in range(cfg.line_search_steps + 1):
            fraction = 0.5**halvings
            self._params.set(theta_old + fraction * full_step)
            with torch.no_grad():
                new = policy.distribution(obs)
                gain = float(surrogate(policy.log_prob_params(new, actions, index))) - surr_old
                kl_new = float(_weighted(policy.kl_params(old, new), weights))
            if (
                math.isfinite(gain)
                and math.isfinite(kl_new)
                and kl_new <= cfg.max_kl
                and gain >= cfg.accept_ratio * expected * fraction
            ):
                return {
                    **rejected,
                    "kl": kl_new,
                    "surrogate_gain": gain,
                    "line_search_steps": float(halvings),
                    "accepted": 1.0,
                }
        self._params.set(theta_old)
        return rejected

    # -- critic -----------------------------------------------------------------------------
    def _fit_critic(
        self,
        obs: torch.Tensor,
        index: np.ndarray | None,
        counts: np.ndarray | None,
        returns: np.ndarray,
        values: np.ndarray,
    ) -> dict[str, float]:
        n = returns.shape[0]
        loss_before = float(np.mean((values - returns) ** 2))
        if index is None or counts is None:
            targets, weights, offset = returns, None, 0.0
        else:
            # Per distinct observation: the mean return, weighted by its share of the batch;
            # the within-group spread is a constant the fit cannot change.
            targets = np.bincount(index, weights=returns, minlength=counts.shape[0]) / counts
            offset = float(np.sum((returns - targets[index]) ** 2)) / n
            weights = torch.from_numpy((counts / n).astype(np.float32))
        target_t = torch.from_numpy(targets.astype(np.float32))
        value_fn = self.value_fn
        optimizer = torch.optim.LBFGS(
            value_fn.parameters(),
            lr=1.0,
            max_iter=self.config.critic_iters,
            line_search_fn=self.config.critic_line_search,
        )

        def closure() -> torch.Tensor:
            optimizer.zero_grad(set_to_none=True)
            return squared_error_backward(value_fn, obs, target_t, weights)

        kept = lbfgs_step_or_keep(optimizer, closure)
        with torch.no_grad():
            err = value_fn(obs) - target_t
            loss_after = float(_weighted(err * err, weights)) + offset
        stats = {"value_loss_before": loss_before, "value_loss": loss_after}
        return stats if kept else {**stats, "critic_fit_undone": 1.0}
