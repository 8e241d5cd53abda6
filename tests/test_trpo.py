"""TRPO: GAE, the trust region, rejection, the critic fit, determinism and learning."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch
from torch.distributions import Categorical, Normal, kl_divergence

from startcurriculum.envs import ContinuousMaze, DiscreteMaze, parse_layout
from startcurriculum.rl import (
    TRPO,
    CategoricalPolicy,
    GaussianPolicy,
    Policy,
    Rollout,
    TRPOConfig,
    ValueFunction,
    collect,
    gae,
    make_policy,
    run_episodes,
)
from startcurriculum.rl.policies import kl_hessian_product
from startcurriculum.rl.trpo import _conjugate_gradient, _subsample, conjugate_gradient

CORRIDOR = "G.......\n"  # 8 × 1, goal at the left end


def _spd(n: int, seed: int) -> torch.Tensor:
    m = torch.randn(n, n, generator=torch.Generator().manual_seed(seed), dtype=torch.float64)
    return m @ m.T + n * torch.eye(n, dtype=torch.float64)


def test_conjugate_gradient_solves_in_n_steps_and_accumulates_the_product() -> None:
    a = _spd(6, 0)
    b = torch.arange(1.0, 7.0, dtype=torch.float64)
    x, ax = _conjugate_gradient(lambda v: a @ v, b, iters=6, residual_tol=0.0)
    torch.testing.assert_close(a @ x, b)
    torch.testing.assert_close(ax, a @ x)
    # After fewer steps x is not the solution, but A·x is still A times it (what TRPO's
    # sᵀFs needs), and the public function returns the same x.
    x2, ax2 = _conjugate_gradient(lambda v: a @ v, b, iters=2)
    assert float((a @ x2 - b).norm()) > 1e-3
    torch.testing.assert_close(ax2, a @ x2)
    torch.testing.assert_close(conjugate_gradient(lambda v: a @ v, b, iters=2), x2)


def test_conjugate_gradient_stops_on_non_positive_curvature() -> None:
    a = -torch.eye(3, dtype=torch.float64)
    b = torch.ones(3, dtype=torch.float64)
    x, ax = _conjugate_gradient(lambda v: a @ v, b, iters=5)
    assert float(x.abs().sum()) == 0.0 and float(ax.abs().sum()) == 0.0


def test_gae_hand_computed_two_episodes() -> None:
    rewards = np.array([0.0, 1.0, 0.0, 0.0, 1.0])
    values = np.array([0.5, 0.8, 0.1, 0.2, 0.4])
    episode = np.array([0, 0, 1, 1, 1])
    lengths = np.array([2, 3])
    adv, ret = gae(rewards, values, episode, lengths, discount=0.9, lam=0.5)
    # Episode 0: δ = (0 + .9·.8 − .5, 1 − .8) = (.22, .2); its end is terminal, so episode
    # 1's first value is not bootstrapped. Episode 1: δ = (.08, .16, .6). γλ = .45.
    np.testing.assert_allclose(adv, [0.22 + 0.45 * 0.2, 0.2, 0.2735, 0.43, 0.6])
    np.testing.assert_allclose(ret, [0.9, 1.0, 0.81, 0.9, 1.0])


def test_gae_lambda_one_is_return_minus_value(rng: np.random.Generator) -> None:
    lengths = np.array([5, 1, 7, 3])
    n = int(lengths.sum())
    rewards, values = rng.random(n), rng.random(n)
    episode = np.repeat(np.arange(4), lengths)
    adv, ret = gae(rewards, values, episode, lengths, discount=0.95, lam=1.0)
    np.testing.assert_allclose(adv, ret - values, atol=1e-12)
    adv0, _ = gae(rewards, values, episode, lengths, discount=0.95, lam=0.0)
    nxt = np.append(values[1:], 0.0) * np.append(episode[1:] == episode[:-1], False)
    np.testing.assert_allclose(adv0, rewards + 0.95 * nxt - values, atol=1e-12)


def test_gae_rejects_inconsistent_episodes() -> None:
    with pytest.raises(ValueError, match="whole episodes"):
        gae(np.zeros(3), np.zeros(3), np.array([0, 1, 0]), np.array([2, 1]), 1.0, 0.95)
    with pytest.raises(ValueError, match="sum to"):
        gae(np.zeros(3), np.zeros(3), np.array([0, 0, 1]), np.array([2, 2]), 1.0, 0.95)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("batch_size", 0, "batch_size"),
        ("max_kl", -1.0, "max_kl"),
        ("max_kl", float("nan"), "max_kl"),
        ("damping", -0.1, "damping"),
        ("discount", 0.0, "discount"),
        ("discount", 1.5, "discount"),
        ("gae_lambda", 1.2, "gae_lambda"),
        ("cg_iters", 2.5, "cg_iters"),
        ("line_search_steps", -1, "line_search_steps"),
        ("accept_ratio", 2.0, "accept_ratio"),
        ("critic_iters", True, "critic_iters"),
        ("hidden", (), "hidden"),
        ("hidden", (64, 0), "hidden"),
        ("fisher", "exact", "fisher"),
        ("fisher_subsample", 0, "fisher_subsample"),
    ],
)
def test_config_validation(field: str, value: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        TRPOConfig(**{field: value})


def test_config_defaults_are_the_papers() -> None:
    cfg = TRPOConfig()
    assert (cfg.batch_size, cfg.max_kl, cfg.damping, cfg.hidden) == (3200, 5e-4, 5e-3, (64,) * 3)
    assert (cfg.discount, cfg.gae_lambda, cfg.cg_iters, cfg.line_search_steps) == (1, 0.95, 10, 10)
    assert (cfg.accept_ratio, cfg.critic_iters, cfg.normalize_advantages) == (0.1, 25, True)


def corridor_setup(
    seed: int = 0, hidden: tuple[int, ...] = (16, 16), **config: float
) -> tuple[DiscreteMaze, TRPO]:
    env = DiscreteMaze(parse_layout(CORRIDOR), horizon=10)
    torch.manual_seed(seed)
    policy = make_policy(env, hidden=hidden)
    value_fn = ValueFunction(env.observation_dim, hidden=hidden)
    return env, TRPO(policy, value_fn, TRPOConfig(hidden=hidden, **config))  # type: ignore[arg-type]


def corridor_batch(env: DiscreteMaze, trpo: TRPO, rng: np.random.Generator, n: int) -> Rollout:
    sample = lambda k: env.start_space.sample_uniform(k, rng)  # noqa: E731
    return collect(env, trpo.policy, sample, n, rng, n_slots=16)


def flat_params(module: torch.nn.Module) -> torch.Tensor:
    return torch.cat([p.detach().reshape(-1).clone() for p in module.parameters()])


def test_categorical_step_respects_trust_region(rng: np.random.Generator) -> None:
    env, trpo = corridor_setup(max_kl=1e-3)
    ro = corridor_batch(env, trpo, rng, 400)
    obs = torch.from_numpy(ro.obs)
    with torch.no_grad():
        before = Categorical(logits=trpo.policy.net(obs))
    stats = trpo.update(ro)
    assert stats["accepted"] == 1.0
    with torch.no_grad():
        after = Categorical(logits=trpo.policy.net(obs))
        measured = kl_divergence(before, after).mean().item()
    assert measured <= 1e-3 * (1 + 1e-4)
    assert measured == pytest.approx(stats["kl"], rel=1e-3, abs=1e-9)
    assert stats["surrogate_gain"] > 0


def test_full_step_kl_matches_quadratic_model(rng: np.random.Generator) -> None:
    """Without damping, ½ sᵀFs = max_kl for the full step s: the measured KL of the accepted
    step, scaled back by its halvings (KL is quadratic in the step), is close to max_kl."""
    env, trpo = corridor_setup(max_kl=1e-5, damping=0.0, cg_iters=30)
    stats = trpo.update(corridor_batch(env, trpo, rng, 400))
    assert stats["accepted"] == 1.0
    full_step_kl = stats["kl"] * 4.0 ** stats["line_search_steps"]
    assert full_step_kl == pytest.approx(1e-5, rel=0.2)


def fake_gaussian_batch(rng: np.random.Generator) -> Rollout:
    lengths = np.array([6, 10, 4, 10])
    n = int(lengths.sum())
    rewards = np.zeros(n, dtype=np.float32)
    rewards[np.cumsum(lengths)[:2] - 1] = 1.0
    return Rollout(
        obs=rng.standard_normal((n, 3)).astype(np.float32),
        actions=rng.standard_normal((n, 2)).astype(np.float32),
        rewards=rewards,
        episode=np.repeat(np.arange(4), lengths),
        states=np.zeros((n, 2)),
        success=np.array([True, True, False, False]),
        lengths=lengths,
        starts=np.zeros((4, 2)),
    )


@pytest.mark.parametrize("learn_std", [True, False])
def test_gaussian_step_respects_trust_region(rng: np.random.Generator, learn_std: bool) -> None:
    torch.manual_seed(0)
    policy = GaussianPolicy(3, 2, hidden=(16,))
    policy.log_std.requires_grad_(learn_std)  # frozen: TRPO steps the mean alone
    trpo = TRPO(policy, ValueFunction(3, hidden=(16,)), TRPOConfig(max_kl=1e-3, hidden=(16,)))
    net_before = flat_params(policy.net)
    ro = fake_gaussian_batch(rng)
    obs = torch.from_numpy(ro.obs)
    with torch.no_grad():
        before = Normal(policy.net(obs), policy.log_std.exp())
    stats = trpo.update(ro)
    assert stats["accepted"] == 1.0
    assert not torch.equal(flat_params(policy.net), net_before)  # the mean did move
    if not learn_std:
        assert torch.equal(policy.log_std.detach(), torch.zeros(2))  # σ = 1, untouched
    with torch.no_grad():
        after = Normal(policy.net(obs), policy.log_std.exp())
        measured = kl_divergence(before, after).sum(-1).mean().item()
    assert measured <= 1e-3 * (1 + 1e-4)
    assert measured == pytest.approx(stats["kl"], rel=1e-3, abs=1e-9)


def test_rejected_step_restores_parameters(
    rng: np.random.Generator, monkeypatch: pytest.MonkeyPatch
) -> None:
    env, trpo = corridor_setup()
    ro = corridor_batch(env, trpo, rng, 300)
    policy = trpo.policy
    true_kl = policy.kl_params

    def inflated_kl(old: tuple[torch.Tensor, ...], new: tuple[torch.Tensor, ...]) -> torch.Tensor:
        # Only the line search evaluates the KL without autograd: make every trial fail there.
        kl = true_kl(old, new)
        return kl if torch.is_grad_enabled() else kl + 1.0

    monkeypatch.setattr(policy, "kl_params", inflated_kl)
    before = flat_params(policy)
    stats = trpo.update(ro)
    assert stats["accepted"] == 0.0 and stats["kl"] == 0.0
    assert stats["line_search_steps"] == trpo.config.line_search_steps
    assert torch.equal(flat_params(policy), before)


def test_zero_advantages_leave_the_policy_unchanged() -> None:
    env, trpo = corridor_setup()
    with torch.no_grad():  # V ≡ 0 and no reward anywhere: every advantage is 0
        trpo.value_fn.net[-1].weight.zero_()
        trpo.value_fn.net[-1].bias.zero_()
    far = lambda k: np.tile([[7.0, 0.0]], (k, 1))  # noqa: E731
    policy = make_policy(env, hidden=(16, 16))
    with torch.no_grad():  # always step right: never reaches the goal on the left
        policy.net[-1].weight.zero_()
        policy.net[-1].bias.copy_(torch.tensor([-30.0, 30.0, -30.0, -30.0]))
    ro = collect(env, policy, far, 50, np.random.default_rng(0))
    assert not ro.success.any()
    before = flat_params(trpo.policy)
    stats = trpo.update(ro)
    assert stats["accepted"] == 0.0
    assert torch.equal(flat_params(trpo.policy), before)


def test_critic_fit_and_reported_loss(rng: np.random.Generator) -> None:
    env, trpo = corridor_setup()
    ro = corridor_batch(env, trpo, rng, 400)
    stats = trpo.update(ro)
    assert stats["distinct_observations"] < ro.num_steps  # the batch was deduplicated
    _, returns = gae(ro.rewards, np.zeros(ro.num_steps), ro.episode, ro.lengths, 1.0, 0.95)
    with torch.no_grad():
        predicted = trpo.value_fn(torch.from_numpy(ro.obs)).double().numpy()
    mse = float(np.mean((predicted - returns) ** 2))
    assert stats["value_loss"] == pytest.approx(mse, rel=1e-4, abs=1e-7)
    assert stats["value_loss"] < stats["value_loss_before"]


def test_deduplication_is_exact(rng: np.random.Generator) -> None:
    env, trpo_a = corridor_setup(seed=4, max_kl=1e-3)
    _, trpo_b = corridor_setup(seed=4, max_kl=1e-3, deduplicate=False)
    ro = corridor_batch(env, trpo_a, rng, 400)
    stats_a, stats_b = trpo_a.update(ro), trpo_b.update(ro)
    assert stats_a["distinct_observations"] < stats_b["distinct_observations"] == ro.num_steps
    for key in ("kl", "surrogate_gain", "expected_improvement", "entropy", "value_loss_before"):
        assert stats_a[key] == pytest.approx(stats_b[key], rel=1e-3, abs=1e-8), key
    assert stats_a["line_search_steps"] == stats_b["line_search_steps"]
    torch.testing.assert_close(
        flat_params(trpo_a.policy), flat_params(trpo_b.policy), rtol=1e-4, atol=1e-6
    )


def _random_policy_and_obs(discrete: bool, seed: int) -> tuple[Policy, torch.Tensor]:
    torch.manual_seed(seed)
    policy = CategoricalPolicy(5, 4) if discrete else GaussianPolicy(5, 3)
    with torch.no_grad():  # away from the near-zero initial output and unit std
        for p in policy.parameters():
            p.add_(0.3 * torch.randn_like(p))
    return policy, torch.randn(40, 5)


@pytest.mark.parametrize("discrete", [True, False])
@pytest.mark.parametrize("weighted", [False, True])
def test_analytic_fisher_equals_the_kl_hessian(discrete: bool, weighted: bool) -> None:
    policy, obs = _random_policy_and_obs(discrete, seed=int(discrete) + 2 * int(weighted))
    weights = torch.rand(obs.shape[0]) if weighted else None
    if weights is not None:
        weights /= weights.sum()
    params = [p for p in policy.parameters() if p.requires_grad]
    analytic = policy.fisher_product(obs, weights)
    autograd = kl_hessian_product(policy, obs, weights, params)
    for k in range(3):
        v = torch.randn(sum(p.numel() for p in params), generator=torch.Generator().manual_seed(k))
        fa, fb = analytic(v), autograd(v)
        assert not fa.requires_grad
        # float32 sums in a different order: agree to 1e-5 of the largest entry
        torch.testing.assert_close(fa, fb, rtol=1e-4, atol=1e-5 * float(fb.abs().max()))
        assert float(v @ fa) > 0  # positive definite along a random direction


@pytest.mark.parametrize("discrete", [True, False])
@pytest.mark.parametrize("weighted", [False, True])
def test_the_analytic_fisher_in_slices_of_rows_is_the_same_matrix(
    discrete: bool, weighted: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A batch over ROWS_PER_SLICE rows is linearised slice by slice (the last one short):
    F v is the KL Hessian's, as from one pass."""
    import startcurriculum.rl.policies as policies

    policy, obs = _random_policy_and_obs(discrete, seed=5 + int(weighted))
    weights = torch.rand(obs.shape[0]) if weighted else None
    if weights is not None:
        weights /= weights.sum()
    params = [p for p in policy.parameters() if p.requires_grad]
    v = torch.randn(sum(p.numel() for p in params), generator=torch.Generator().manual_seed(3))
    one_pass = policy.fisher_product(obs, weights)(v)
    monkeypatch.setattr(policies, "ROWS_PER_SLICE", 7)  # 40 rows: 5 slices of 7 and one of 5
    sliced = policy.fisher_product(obs, weights)(v)
    expected = kl_hessian_product(policy, obs, weights, params)(v)
    scale = 1e-5 * float(expected.abs().max())
    torch.testing.assert_close(sliced, one_pass, rtol=1e-4, atol=scale)
    torch.testing.assert_close(sliced, expected, rtol=1e-4, atol=scale)


@pytest.mark.parametrize("discrete", [True, False])
def test_analytic_fisher_with_unnormalised_weights(discrete: bool) -> None:
    policy, obs = _random_policy_and_obs(discrete, seed=11)
    weights = 3.0 * torch.rand(obs.shape[0])
    params = [p for p in policy.parameters() if p.requires_grad]
    v = torch.randn(sum(p.numel() for p in params))
    expected = kl_hessian_product(policy, obs, weights, params)(v)
    actual = policy.fisher_product(obs, weights)(v)
    torch.testing.assert_close(actual, expected, rtol=1e-4, atol=1e-5 * float(expected.abs().max()))


def test_fisher_product_is_a_snapshot_of_the_parameters() -> None:
    policy, obs = _random_policy_and_obs(discrete=False, seed=12)
    params = [p for p in policy.parameters() if p.requires_grad]
    v = torch.randn(sum(p.numel() for p in params))
    product = policy.fisher_product(obs)
    before = product(v)
    with torch.no_grad():
        for p in params:
            p.mul_(2.0)
    torch.testing.assert_close(product(v), before)


def test_fisher_of_a_gaussian_log_std_is_two() -> None:
    policy, obs = _random_policy_and_obs(discrete=False, seed=7)
    params = [p for p in policy.parameters() if p.requires_grad]
    v = torch.cat(
        [torch.ones(3) if p is policy.log_std else torch.zeros(p.numel()) for p in params]
    )
    fv = policy.fisher_product(obs)(v)
    torch.testing.assert_close(fv, 2.0 * v)


class _TanhPolicy(GaussianPolicy):
    """Not an mlp() network: no analytic Fisher."""

    def __init__(self) -> None:
        super().__init__(5, 2)
        self.net = torch.nn.Sequential(
            torch.nn.Linear(5, 8), torch.nn.Tanh(), torch.nn.Linear(8, 2)
        )


class _ScaledPolicy(GaussianPolicy):
    """An mlp() network plus a trainable parameter without a known Fisher block."""

    def __init__(self) -> None:
        super().__init__(5, 2)
        self.scale = torch.nn.Parameter(torch.tensor(1.5))

    def distribution(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.scale * self.net(obs), self.log_std


class _SquashedPolicy(GaussianPolicy):
    """An mlp() network, no extra parameter, but a transformed output (tanh mean)."""

    def distribution(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return torch.tanh(self.net(obs)), self.log_std

    def __init__(self) -> None:
        super().__init__(5, 2)


class _NoBiasPolicy(CategoricalPolicy):
    """Linear layers without bias: not what mlp() builds."""

    def __init__(self) -> None:
        super().__init__(5, 3)
        self.net = torch.nn.Sequential(
            torch.nn.Linear(5, 8, bias=False), torch.nn.ReLU(), torch.nn.Linear(8, 3, bias=False)
        )


@pytest.mark.parametrize("make", [_TanhPolicy, _ScaledPolicy, _SquashedPolicy, _NoBiasPolicy])
def test_fisher_falls_back_to_autograd_without_an_analytic_form(make: type) -> None:
    torch.manual_seed(0)
    policy, obs = make(), torch.randn(30, 5)
    params = [p for p in policy.parameters() if p.requires_grad]
    v = torch.randn(sum(p.numel() for p in params))
    expected = kl_hessian_product(policy, obs, None, params)(v)
    torch.testing.assert_close(policy.fisher_product(obs)(v), expected)


def test_both_fisher_products_give_the_same_step(rng: np.random.Generator) -> None:
    env, trpo_a = corridor_setup(seed=5, max_kl=1e-3)
    _, trpo_b = corridor_setup(seed=5, max_kl=1e-3, fisher="autograd")
    ro = corridor_batch(env, trpo_a, rng, 400)
    stats_a, stats_b = trpo_a.update(ro), trpo_b.update(ro)
    assert stats_a["line_search_steps"] == stats_b["line_search_steps"]
    assert stats_a["kl"] == pytest.approx(stats_b["kl"], rel=1e-3)
    torch.testing.assert_close(
        flat_params(trpo_a.policy), flat_params(trpo_b.policy), rtol=1e-4, atol=1e-6
    )


def test_fisher_subsample_takes_every_kth_row_with_renormalised_weights() -> None:
    obs = torch.arange(14.0).reshape(7, 2)
    weights = torch.tensor([0.1, 0.2, 0.1, 0.3, 0.1, 0.1, 0.1])
    rows, kept = _subsample(obs, weights, 3)
    torch.testing.assert_close(rows, obs[[0, 3, 6]])
    torch.testing.assert_close(kept, torch.tensor([0.2, 0.6, 0.2]))  # 0.1, 0.3, 0.1 over 0.5
    rows, kept = _subsample(obs, None, 5)
    assert kept is None and rows.shape == (2, 2)
    assert _subsample(obs, weights, 1)[0] is obs


def test_fisher_on_a_subsample_keeps_the_trust_region(
    rng: np.random.Generator, monkeypatch: pytest.MonkeyPatch
) -> None:
    torch.manual_seed(0)
    policy = GaussianPolicy(3, 2, hidden=(16,))
    config = TRPOConfig(max_kl=1e-3, hidden=(16,), fisher_subsample=5)
    trpo = TRPO(policy, ValueFunction(3, hidden=(16,)), config)
    seen = []
    product = policy.fisher_product
    monkeypatch.setattr(
        policy, "fisher_product", lambda o, w: seen.append(o.shape) or product(o, w)
    )
    ro = fake_gaussian_batch(rng)
    stats = trpo.update(ro)
    assert seen == [(6, 3)]  # rows 0, 5, ..., 25 of the 30
    assert stats["accepted"] == 1.0 and stats["kl"] <= 1e-3  # the line search checks all rows


def test_update_needs_observations(rng: np.random.Generator) -> None:
    env, trpo = corridor_setup()
    ro = run_episodes(env, trpo.policy, env.start_space.sample_uniform(5, rng), rng)
    with pytest.raises(ValueError, match="observations"):
        trpo.update(ro)


def train_iterations(
    env: DiscreteMaze, trpo: TRPO, rng: np.random.Generator, iterations: int
) -> list[dict[str, float]]:
    return [trpo.update(corridor_batch(env, trpo, rng, 200)) for _ in range(iterations)]


def test_runs_are_deterministic_and_resume_exactly() -> None:
    env, trpo = corridor_setup(seed=1, max_kl=1e-2)
    rng = np.random.default_rng(11)
    train_iterations(env, trpo, rng, 2)
    snapshot = (
        copy.deepcopy(trpo.policy.state_dict()),
        copy.deepcopy(trpo.value_fn.state_dict()),
        copy.deepcopy(rng.bit_generator.state),
    )
    stats_a = train_iterations(env, trpo, rng, 2)
    params_a = flat_params(trpo.policy)

    # Resume in fresh objects from the snapshot (different initial weights, then loaded).
    env_b, trpo_b = corridor_setup(seed=99, max_kl=1e-2)
    trpo_b.policy.load_state_dict(snapshot[0])
    trpo_b.value_fn.load_state_dict(snapshot[1])
    rng_b = np.random.default_rng(0)
    rng_b.bit_generator.state = snapshot[2]
    stats_b = train_iterations(env_b, trpo_b, rng_b, 2)

    def computed(stats: list[dict[str, float]]) -> list[dict[str, float]]:  # not wall times
        return [{k: v for k, v in row.items() if not k.endswith("_time")} for row in stats]

    assert computed(stats_a) == computed(stats_b)
    assert torch.equal(params_a, flat_params(trpo_b.policy))


def test_short_run_learns_the_corridor() -> None:
    env, trpo = corridor_setup(seed=0, max_kl=1e-2)
    space = env.start_space
    eval_starts = space.sample_in_cells(np.repeat(space.free_cells, 40), np.random.default_rng(0))

    def goal_rate() -> float:
        return run_episodes(env, trpo.policy, eval_starts, np.random.default_rng(1)).success_rate

    untrained = goal_rate()
    rng = np.random.default_rng(2)
    stats = train_iterations(env, trpo, rng, 25)
    trained = goal_rate()
    assert all(s["kl"] <= 1e-2 for s in stats)
    assert sum(s["accepted"] for s in stats) >= 20
    assert trained >= untrained + 0.3 and trained >= 0.8, (untrained, trained)


@pytest.mark.parametrize("weighted", [False, True])
def test_the_squared_error_in_slices_is_the_one_pass_sum(weighted):
    """Slices of rows give one pass's loss and gradient up to float rounding; a batch of one
    slice or less is the one-pass expression, bit for bit."""
    from startcurriculum.rl.fitting import squared_error_backward

    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(3, 16), torch.nn.ReLU(), torch.nn.Linear(16, 1))
    x, y = torch.randn(1000, 3), torch.randn(1000)
    w = torch.rand(1000) if weighted else None
    w = None if w is None else w / w.sum()

    def predict(rows):
        return net(rows).squeeze(-1)

    def one_pass():
        err = predict(x) - y
        loss = (err * err).mean() if w is None else (err * err * w).sum()
        return loss, torch.autograd.grad(loss, list(net.parameters()))

    def sliced(rows_per_slice):
        net.zero_grad(set_to_none=True)
        loss = squared_error_backward(predict, x, y, w, rows_per_slice)
        assert not loss.requires_grad
        return loss, [p.grad.clone() for p in net.parameters()]

    loss, grads = one_pass()
    for rows_per_slice in (1000, 5000):  # one slice: the same expression, bit for bit
        same_loss, same_grads = sliced(rows_per_slice)
        assert torch.equal(same_loss, loss.detach())
        assert all(torch.equal(a, b) for a, b in zip(same_grads, grads, strict=True))
    for rows_per_slice in (7, 128, 999):  # uneven last slices too
        part_loss, part_grads = sliced(rows_per_slice)
        torch.testing.assert_close(part_loss, loss.detach(), rtol=1e-5, atol=1e-7)
        for a, b in zip(part_grads, grads, strict=True):
            torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-6)


def test_an_lbfgs_step_that_leaves_a_parameter_non_finite_is_undone():
    """PyTorch's L-BFGS can step to NaN (pytorch/pytorch#5953; a critic of benchmark-newer did
    so once): the fit is then undone, and a finite fit is exactly ``optimizer.step``'s."""
    from startcurriculum.rl.fitting import lbfgs_step_or_keep

    def fit(lr: float, guarded: bool) -> tuple[torch.nn.Linear, bool]:
        torch.manual_seed(0)
        net = torch.nn.Linear(3, 1)
        x, y = torch.randn(50, 3), torch.randn(50)
        optimizer = torch.optim.LBFGS(net.parameters(), lr=lr, max_iter=5, line_search_fn=None)

        def closure() -> torch.Tensor:
            optimizer.zero_grad()
            loss = ((net(x).squeeze(-1) - y) ** 2).mean()
            loss.backward()
            return loss

        if not guarded:
            optimizer.step(closure)
            return net, True
        return net, lbfgs_step_or_keep(optimizer, closure)

    torch.manual_seed(0)
    start = [p.detach().clone() for p in torch.nn.Linear(3, 1).parameters()]
    # a step overflowing float32: the unguarded fit leaves the weights non-finite
    blown, _ = fit(1e38, guarded=False)
    assert not all(bool(torch.isfinite(p).all()) for p in blown.parameters())
    kept, ok = fit(1e38, guarded=True)
    assert not ok
    for p, q in zip(kept.parameters(), start, strict=True):
        assert torch.equal(p, q)
    plain, _ = fit(1.0, guarded=False)
    guarded, ok = fit(1.0, guarded=True)
    assert ok
    for p, q in zip(guarded.parameters(), plain.parameters(), strict=True):
        assert torch.equal(p, q)


def test_make_policy_freezes_only_a_gaussian_log_std_and_the_fisher_stays_exact() -> None:
    env = DiscreteMaze(parse_layout(CORRIDOR), horizon=10)
    assert make_policy(env, learn_std=False).discrete  # no log-std to freeze: categorical
    continuous = ContinuousMaze()
    for learn in (True, False):
        built = make_policy(continuous, learn_std=learn)
        assert isinstance(built, GaussianPolicy)
        assert built.log_std.requires_grad is learn
    # with the log-std frozen the analytic Fisher is still the KL's Hessian in what is trained
    policy, obs = _random_policy_and_obs(discrete=False, seed=5)
    assert isinstance(policy, GaussianPolicy)
    policy.log_std.requires_grad_(False)
    params = [p for p in policy.parameters() if p.requires_grad]
    v = torch.randn(sum(p.numel() for p in params), generator=torch.Generator().manual_seed(3))
    analytic = policy.fisher_product(obs)(v)
    exact = kl_hessian_product(policy, obs, None, params)(v)
    torch.testing.assert_close(analytic, exact, rtol=1e-4, atol=1e-5 * float(exact.abs().max()))


def test_learn_std_must_be_a_bool() -> None:
    with pytest.raises(ValueError, match="learn_std must be true or false"):
        TRPOConfig(learn_std="no")  # type: ignore[arg-type]
