"""Policies and the critic: small MLPs (paper Table 1: three hidden layers of 64, ReLU).

A policy maps a batch of observations to the parameters of an action distribution and exposes
what TRPO (Schulman et al. 2015) needs on those parameters: log-likelihoods, the mean KL
divergence KL(old ‖ new) whose Hessian is the Fisher matrix, and the entropy. Sampling (``act``)
runs the network without autograd and draws all randomness from a NUMPY generator, so that a
checkpointed ``rng.bit_generator.state`` replays a run exactly.

Distribution parameters are tuples of tensors with one row per *observation row*; per-sample
quantities take an optional ``index`` mapping samples to rows. TRPO uses that to evaluate the
network once per distinct observation (a discrete maze has only a few hundred) instead of once
per step.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Callable, Sequence

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from startcurriculum.envs.base import VectorTask, action_shape, observation_dim
from startcurriculum.rl.fitting import ROWS_PER_SLICE

#: Distribution parameters: categorical (log_probs,), Gaussian (mean, log_std).
DistParams = tuple[torch.Tensor, ...]

_HALF_LOG_2PI_E = 0.5 * math.log(2.0 * math.pi * math.e)


def mlp(in_dim: int, out_dim: int, hidden: Sequence[int] = (64, 64, 64)) -> nn.Sequential:
    """Fully connected ReLU network ``in_dim → hidden… → out_dim`` (linear output)."""
    if in_dim <= 0 or out_dim <= 0:
        raise ValueError(f"mlp needs positive input and output sizes, got {in_dim}, {out_dim}")
    if any(int(h) <= 0 for h in hidden):
        raise ValueError(f"hidden layer sizes must be positive, got {tuple(hidden)}")
    layers: list[nn.Module] = []
    width = in_dim
    for h in hidden:
        # In place: a Linear's backward needs its input, not its output, so the ReLU can
        # overwrite it (one 3200 × 64 buffer less per layer and pass, ≈ 6 % of a critic pass).
        layers += [nn.Linear(width, int(h)), nn.ReLU(inplace=True)]
        width = int(h)
    layers.append(nn.Linear(width, out_dim))
    return nn.Sequential(*layers)


def _shrink_output(net: nn.Sequential, scale: float) -> None:
    # The paper is silent on initialisation. A small output layer makes the first policy
    # close to uniform (categorical) or zero-mean (Gaussian, std 1), i.e. maximally
    # exploratory, instead of arbitrarily biased by the raw, unnormalised coordinates.
    last = net[-1]
    assert isinstance(last, nn.Linear)
    with torch.no_grad():
        last.weight.mul_(scale)
        last.bias.zero_()


def _as_obs_tensor(obs: np.ndarray) -> torch.Tensor:
    return torch.from_numpy(np.ascontiguousarray(obs, dtype=np.float32))


def _weighted_mean(values: torch.Tensor, weights: torch.Tensor | None) -> torch.Tensor:
    return values.mean() if weights is None else (values * weights).sum()


_PROJECTIONS: dict[int, np.ndarray] = {}


def _projection(dim: int) -> np.ndarray:
    if dim not in _PROJECTIONS:
        # A fixed random direction: equal rows get equal keys, distinct rows almost surely not.
        _PROJECTIONS[dim] = np.random.default_rng(0x5EED).standard_normal(dim)
    return _PROJECTIONS[dim]


def distinct_rows(
    obs: np.ndarray,
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """``(rows, index, counts)`` with ``obs[i] == rows[index[i]]``, or ``(obs, None, None)``
    when every row is distinct (or merging cannot be proven exact).

    Rows are grouped by a random 1-D projection (a sort of N floats, far cheaper than sorting
    whole rows), then every group is checked to hold exactly equal rows; a collision of
    unequal rows, however unlikely, only disables the merge. Deterministic for equal input.
    """
    obs = np.ascontiguousarray(obs, dtype=np.float32)
    n = obs.shape[0]
    if n < 2:
        return obs, None, None
    flat = obs.reshape(n, -1)
    key = flat @ _projection(flat.shape[1])
    order = np.argsort(key)
    sorted_key = key[order]
    first = np.empty(n, dtype=bool)
    first[0] = True
    np.not_equal(sorted_key[1:], sorted_key[:-1], out=first[1:])
    n_rows = int(np.count_nonzero(first))
    if n_rows == n:
        return obs, None, None
    index = np.empty(n, dtype=np.int64)
    index[order] = np.cumsum(first) - 1
    rows = obs[order[first]]
    if not np.array_equal(rows[index], obs):
        return obs, None, None
    return rows, index, np.bincount(index, minlength=n_rows)


def _forward_no_grad(net: nn.Sequential, obs: np.ndarray) -> np.ndarray:
    """``net(obs)`` for a network built by :func:`mlp`, without autograd or module-call
    overhead: a rollout calls it once per time step, so per-call overhead adds up."""
    linears = [m for m in net if isinstance(m, nn.Linear)]
    with torch.no_grad():
        h = _as_obs_tensor(obs)
        for layer in linears[:-1]:
            h = torch.addmm(layer.bias, h, layer.weight.t()).clamp_min_(0.0)
        last = linears[-1]
        return torch.addmm(last.bias, h, last.weight.t()).numpy()


class _Linearization:
    """A network built by :func:`mlp`, linearised at its current parameters on a fixed batch.

    With the activations of one forward pass cached, the Jacobian J of the output with respect
    to the layer parameters is applied without autograd: ``jvp`` (J·v) pushes a tangent forward
    through the layers, ``vjp`` (Jᵀ·u) pulls a cotangent back; each costs two or three matrix
    products per layer. This is what makes TRPO's Fisher-vector products cheap (see
    :meth:`Policy.fisher_product`).
    """

    def __init__(self, net: nn.Sequential, obs: torch.Tensor):
        self.linears = [m for m in net if isinstance(m, nn.Linear)]
        # Detached copies: products record no autograd graph, and a later in-place update of
        # the parameters cannot mix new weights into this linearisation.
        self.weights = [layer.weight.detach().clone() for layer in self.linears]
        self.inputs: list[torch.Tensor] = []
        self.masks: list[torch.Tensor] = []
        with torch.no_grad():
            h = obs
            for layer in self.linears[:-1]:
                self.inputs.append(h)
                pre = torch.addmm(layer.bias, h, layer.weight.t())
                self.masks.append((pre > 0).to(pre.dtype))
                h = pre.clamp_min_(0.0)
            self.inputs.append(h)
            last = self.linears[-1]
            self.output = torch.addmm(last.bias, h, last.weight.t())

    @staticmethod
    def supports(net: nn.Module) -> bool:
        """Whether ``net`` has exactly the structure :func:`mlp` builds."""
        if not isinstance(net, nn.Sequential) or len(net) % 2 != 1:
            return False
        return all(
            isinstance(m, nn.ReLU) if i % 2 else isinstance(m, nn.Linear) and m.bias is not None
            for i, m in enumerate(net)
        )

    def jvp(self, tangents: Sequence[tuple[torch.Tensor, torch.Tensor]]) -> torch.Tensor:
        """J·v for per-layer (weight, bias) tangents; returns the output tangent (rows, out)."""
        dh: torch.Tensor | None = None
        last = len(self.linears) - 1
        for k, (weight, (dw, db)) in enumerate(zip(self.weights, tangents, strict=True)):
            da = torch.addmm(db, self.inputs[k], dw.t())
            if dh is not None:
                da.addmm_(dh, weight.t())
            if k == last:
                return da
            dh = da.mul_(self.masks[k])
        raise AssertionError("unreachable: an mlp has at least one layer")

    def vjp(self, cotangent: torch.Tensor) -> list[tuple[torch.Tensor, torch.Tensor]]:
        """Jᵀ·u for an output cotangent (rows, out); returns per-layer (weight, bias) parts."""
        grads: list[tuple[torch.Tensor, torch.Tensor]] = []
        g = cotangent
        for k in range(len(self.linears) - 1, -1, -1):
            grads.append((g.t() @ self.inputs[k], g.sum(0)))
            if k > 0:
                g = (g @ self.weights[k]).mul_(self.masks[k - 1])
        grads.reverse()
        return grads


def _inherits(obj: object, cls: type, names: Sequence[str]) -> bool:
    """Whether ``obj``'s class uses ``cls``'s own definitions of the methods ``names``."""
    return all(getattr(type(obj), name) is getattr(cls, name) for name in names)


def kl_hessian_product(
    policy: Policy,
    obs: torch.Tensor,
    weights: torch.Tensor | None,
    params: Sequence[torch.Tensor],
) -> Callable[[torch.Tensor], torch.Tensor]:
    """The Fisher-vector product by differentiating the mean KL twice with autograd."""
    dist = policy.distribution(obs)
    old = tuple(d.detach().clone() for d in dist)
    kl = _weighted_mean(policy.kl_params(old, dist), weights)
    grads = torch.autograd.grad(kl, params, create_graph=True)
    kl_grad = torch.cat([g.reshape(-1) for g in grads])

    def product(v: torch.Tensor) -> torch.Tensor:
        hv = torch.autograd.grad(
            kl_grad, params, grad_outputs=v, retain_graph=True, materialize_grads=True
        )
        return torch.cat([h.reshape(-1) for h in hv]).detach()

    return product


class Policy(nn.Module, metaclass=abc.ABCMeta):
    """Common interface of the stochastic policies TRPO optimises."""

    discrete: bool
    #: the network :func:`mlp` builds (logits, or the Gaussian mean)
    net: nn.Sequential

    @abc.abstractmethod
    def distribution(self, obs: torch.Tensor) -> DistParams:
        """Distribution parameters for each row of ``obs`` (differentiable)."""

    def forward(self, obs: torch.Tensor) -> DistParams:
        return self.distribution(obs)

    @abc.abstractmethod
    def log_prob_params(
        self, params: DistParams, actions: torch.Tensor, index: torch.Tensor | None = None
    ) -> torch.Tensor:
        """log π(a_i | row index[i]) per sample (``index`` None: sample i is row i)."""

    @abc.abstractmethod
    def kl_params(self, old: DistParams, new: DistParams) -> torch.Tensor:
        """KL(old ‖ new) per row."""

    @abc.abstractmethod
    def entropy_params(self, params: DistParams) -> torch.Tensor:
        """Entropy per row."""

    def fisher_product(
        self, obs: torch.Tensor, weights: torch.Tensor | None = None
    ) -> Callable[[torch.Tensor], torch.Tensor]:
        """``v ↦ F v`` for the Fisher matrix F of the policy at its current parameters on the
        rows of ``obs`` (``weights`` summing to 1, or a plain mean), over the flat vector of
        the trainable parameters in ``parameters()`` order.

        F is the Hessian of the mean KL(current ‖ new) at new = current. For a network built
        by :func:`mlp`, F = Jᵀ H J exactly, with J the Jacobian of the network output and H
        the Hessian of the KL in that output (the KL's gradient vanishes there, so no
        second-derivative term), computed from cached activations (:class:`_Linearization`):
        about a third of the cost of differentiating the KL twice with autograd, which is the
        fallback for any other network.
        """
        params = [p for p in self.parameters() if p.requires_grad]
        net = getattr(self, "net", None)
        if net is None or not _Linearization.supports(net):
            return kl_hessian_product(self, obs, weights, params)
        n_rows = obs.shape[0]
        row_weights = (
            torch.full((n_rows, 1), 1.0 / n_rows) if weights is None else weights.reshape(-1, 1)
        )
        # Linearised slice by slice on a large batch, so that a product's activations stay in
        # cache (startcurriculum.rl.fitting); F v is the sum of the slices' parts.
        slices = (
            [slice(start, start + ROWS_PER_SLICE) for start in range(0, n_rows, ROWS_PER_SLICE)]
            if n_rows > ROWS_PER_SLICE
            else [slice(None)]
        )
        pieces = []
        for rows in slices:
            lin = _Linearization(net, obs[rows])
            output_hessian = self._output_fisher(lin.output)
            if output_hessian is None:  # no analytic form: the fallback
                return kl_hessian_product(self, obs, weights, params)
            pieces.append((lin, output_hessian, row_weights[rows]))
        layer_params = [q for layer in lin.linears for q in (layer.weight, layer.bias)]
        position = {id(q): i for i, q in enumerate(params)}
        if not all(id(q) in position for q in layer_params):
            return kl_hessian_product(self, obs, weights, params)
        layer_slots = [position[id(q)] for q in layer_params]
        extra_slots = sorted(set(range(len(params))) - set(layer_slots))
        extra_block = self._extra_fisher([params[i] for i in extra_slots], float(row_weights.sum()))
        if extra_block is None:  # no analytic form: the fallback
            return kl_hessian_product(self, obs, weights, params)
        sizes = [q.numel() for q in params]

        def product(v: torch.Tensor) -> torch.Tensor:
            chunks = [c.view_as(q) for c, q in zip(torch.split(v, sizes), params, strict=True)]
            layer_chunks = [chunks[i] for i in layer_slots]
            tangents = list(zip(layer_chunks[0::2], layer_chunks[1::2], strict=True))
            layer_parts: list[torch.Tensor] = []
            for lin, output_hessian, piece_weights in pieces:
                u = output_hessian(lin.jvp(tangents)).mul_(piece_weights)
                found = [g for pair in lin.vjp(u) for g in pair]
                layer_parts = (
                    found
                    if not layer_parts
                    else [total.add_(g) for total, g in zip(layer_parts, found, strict=True)]
                )
            parts: list[torch.Tensor] = [torch.empty(0)] * len(params)
            for slot, g in zip(layer_slots, layer_parts, strict=True):
                parts[slot] = g
            extra_parts = extra_block([chunks[i] for i in extra_slots])
            for slot, g in zip(extra_slots, extra_parts, strict=True):
                parts[slot] = g
            return torch.cat([g.reshape(-1) for g in parts])

        return product

    def _output_fisher(self, output: torch.Tensor) -> Callable[[torch.Tensor], torch.Tensor] | None:
        """``u ↦ H u`` per row, H the Hessian of the KL in the network output at ``output``;
        None (the default) when a subclass has no analytic form, which selects the autograd
        fallback of :meth:`fisher_product`."""
        return None

    def _extra_fisher(
        self, params: Sequence[torch.Tensor], total_weight: float
    ) -> Callable[[Sequence[torch.Tensor]], list[torch.Tensor]] | None:
        """The Fisher block of the trainable parameters outside ``net``, as a map from their
        tangents to their parts of F v; None when unknown (selects the autograd fallback)."""
        return (lambda chunks: []) if not params else None

    def act(
        self, obs: np.ndarray, rng: np.random.Generator, deduplicate: bool = False
    ) -> np.ndarray:
        """Sample one action per row of ``obs`` (no autograd; randomness from ``rng`` only).

        ``deduplicate`` runs the network once per distinct row (worth it for large batches
        from a finite observation set); the draws from ``rng`` are the same either way.
        """
        obs = np.asarray(obs)
        if deduplicate:
            rows, index, _ = distinct_rows(obs)
            out = self._network_output(rows)
            if index is not None:
                out = out[index]
        else:
            out = self._network_output(obs)
        return self._sample(out, rng)

    def _network_output(self, obs: np.ndarray) -> np.ndarray:
        """The network's raw output for ``obs`` (logits, or the Gaussian mean)."""
        return _forward_no_grad(self.net, obs)

    @abc.abstractmethod
    def _sample(self, out: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Draw one action per row from the network output ``out`` with ``rng``."""

    # -- conveniences on observations -------------------------------------------------------
    def log_prob(self, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        return self.log_prob_params(self.distribution(obs), actions)

    def kl(
        self, obs: torch.Tensor, old: DistParams, weights: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Mean KL(old ‖ new) over the rows (``weights``, summing to 1, for a weighted mean)."""
        return _weighted_mean(self.kl_params(old, self.distribution(obs)), weights)

    def entropy(self, obs: torch.Tensor, weights: torch.Tensor | None = None) -> torch.Tensor:
        """Mean entropy over the rows."""
        return _weighted_mean(self.entropy_params(self.distribution(obs)), weights)


class CategoricalPolicy(Policy):
    """π(a | o) = softmax(MLP(o)) over ``n_actions`` discrete actions (the discrete maze)."""

    discrete = True

    def __init__(
        self,
        obs_dim: int,
        n_actions: int,
        hidden: Sequence[int] = (64, 64, 64),
        output_scale: float = 0.01,
    ):
        super().__init__()
        if n_actions < 2:
            raise ValueError(f"a categorical policy needs at least 2 actions, got {n_actions}")
        self.obs_dim = int(obs_dim)
        self.n_actions = int(n_actions)
        self.net = mlp(self.obs_dim, self.n_actions, hidden)
        _shrink_output(self.net, output_scale)

    def distribution(self, obs: torch.Tensor) -> DistParams:
        return (torch.log_softmax(self.net(obs), dim=-1),)

    def log_prob_params(
        self, params: DistParams, actions: torch.Tensor, index: torch.Tensor | None = None
    ) -> torch.Tensor:
        (log_probs,) = params
        actions = actions.long()
        if index is None:
            return log_probs.gather(-1, actions.unsqueeze(-1)).squeeze(-1)
        # One advanced index picks row and action at once: cheaper than gathering the rows.
        return log_probs[index, actions]

    def kl_params(self, old: DistParams, new: DistParams) -> torch.Tensor:
        return (old[0].exp() * (old[0] - new[0])).sum(-1)

    def entropy_params(self, params: DistParams) -> torch.Tensor:
        return -(params[0].exp() * params[0]).sum(-1)

    def _output_fisher(self, output: torch.Tensor) -> Callable[[torch.Tensor], torch.Tensor] | None:
        # On the logits: H = diag(p) - p pᵀ per row; only for this class's distribution.
        if not _inherits(self, CategoricalPolicy, ("distribution", "kl_params")):
            return None
        p = torch.softmax(output, dim=-1)

        def apply(u: torch.Tensor) -> torch.Tensor:
            pu = p * u
            return pu.sub_(p * pu.sum(-1, keepdim=True))

        return apply

    def probabilities(self, obs: np.ndarray) -> np.ndarray:
        """Action probabilities (N, n_actions) as float64."""
        logits = self._network_output(np.asarray(obs)).astype(np.float64)
        e = np.exp(logits - logits.max(axis=1, keepdims=True))
        return e / e.sum(axis=1, keepdims=True)

    def _sample(self, out: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        # Inverse CDF on unnormalised weights: one uniform number per row (Gumbel-max would
        # need n_actions); comparing against the last partial sum is never needed.
        logits = out.astype(np.float64)
        cdf = np.cumsum(np.exp(logits - logits.max(axis=1, keepdims=True)), axis=1)
        u = rng.random(cdf.shape[0]) * cdf[:, -1]
        return (cdf[:, :-1] < u[:, None]).sum(axis=1)


class GaussianPolicy(Policy):
    """π(a | o) = N(MLP(o), diag(exp(log_std))²) with a state-independent log-std parameter
    (docs/paper-settings.md §9; std 1 at the start). Actions are not squashed: the environment
    clips."""

    discrete = False

    def __init__(
        self,
        obs_dim: int,
        action_dim: int,
        hidden: Sequence[int] = (64, 64, 64),
        log_std_init: float = 0.0,
        output_scale: float = 0.01,
    ):
        super().__init__()
        if action_dim <= 0:
            raise ValueError(f"action_dim must be positive, got {action_dim}")
        self.obs_dim = int(obs_dim)
        self.action_dim = int(action_dim)
        self.net = mlp(self.obs_dim, self.action_dim, hidden)
        _shrink_output(self.net, output_scale)
        self.log_std = nn.Parameter(torch.full((self.action_dim,), float(log_std_init)))

    def distribution(self, obs: torch.Tensor) -> DistParams:
        return self.net(obs), self.log_std

    def log_prob_params(
        self, params: DistParams, actions: torch.Tensor, index: torch.Tensor | None = None
    ) -> torch.Tensor:
        mean, log_std = params
        if index is not None:
            mean = mean[index]
        z = (actions - mean) * torch.exp(-log_std)
        return (
            -0.5 * (z * z).sum(-1) - log_std.sum() - self.action_dim * 0.5 * math.log(2 * math.pi)
        )

    def kl_params(self, old: DistParams, new: DistParams) -> torch.Tensor:
        mean0, log_std0 = old
        mean1, log_std1 = new
        var_ratio = torch.exp(2.0 * (log_std0 - log_std1))
        shift = (mean0 - mean1) * torch.exp(-log_std1)
        per_dim = log_std1 - log_std0 + 0.5 * (var_ratio + shift * shift - 1.0)
        return per_dim.sum(-1)

    def entropy_params(self, params: DistParams) -> torch.Tensor:
        mean, log_std = params
        value = log_std.sum() + self.action_dim * _HALF_LOG_2PI_E
        return value.expand(mean.shape[0])

    def _output_fisher(self, output: torch.Tensor) -> Callable[[torch.Tensor], torch.Tensor] | None:
        # On the mean: H = diag(1/σ²); the mean-log-std cross terms vanish at new = current.
        # Only for this class's distribution (a subclass may transform the network output).
        if not _inherits(self, GaussianPolicy, ("distribution", "kl_params")):
            return None
        precision = torch.exp(-2.0 * self.log_std.detach())
        return lambda u: u * precision

    def _extra_fisher(
        self, params: Sequence[torch.Tensor], total_weight: float
    ) -> Callable[[Sequence[torch.Tensor]], list[torch.Tensor]] | None:
        # The KL's second derivative in each log-std is 2 per row: 2 × the weights' sum (1).
        if len(params) != 1 or params[0] is not self.log_std:
            return super()._extra_fisher(params, total_weight)
        return lambda chunks: [(2.0 * total_weight) * chunks[0]]

    def _sample(self, out: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        with torch.no_grad():
            std = torch.exp(self.log_std).numpy()
        noise = rng.standard_normal(out.shape, dtype=np.float32)
        return out + std * noise

    def mean_action(self, obs: np.ndarray) -> np.ndarray:
        """The deterministic (mean) action of each row of ``obs``."""
        return self._network_output(np.asarray(obs))


class ValueFunction(nn.Module):
    """The critic V(o): an MLP with one linear output (paper Table 1)."""

    def __init__(self, obs_dim: int, hidden: Sequence[int] = (64, 64, 64)):
        super().__init__()
        self.obs_dim = int(obs_dim)
        self.net = mlp(self.obs_dim, 1, hidden)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(obs).squeeze(-1)

    def predict(self, obs: np.ndarray) -> np.ndarray:
        """V of each row of ``obs`` as float32, without autograd (e.g. to probe it as a PMN)."""
        return _forward_no_grad(self.net, obs)[:, 0]


def make_policy(
    env: VectorTask, hidden: Sequence[int] = (64, 64, 64), learn_std: bool = True
) -> Policy:
    """Categorical policy for a task with a Discrete action space, Gaussian for a Box.

    ``learn_std=False`` freezes a Gaussian policy's log-std (``requires_grad=False``), so that
    TRPO, which updates only trainable parameters, leaves its action noise at σ = 1; it has no
    effect on a categorical policy."""
    obs_dim = observation_dim(env)
    space = env.action_space
    if isinstance(space, gym.spaces.Discrete):
        return CategoricalPolicy(obs_dim, int(space.n), hidden)
    policy = GaussianPolicy(obs_dim, int(np.prod(action_shape(env))), hidden)
    policy.log_std.requires_grad_(bool(learn_std))
    return policy
