"""Asymmetric self-play (ASP; Sukhbaatar et al. 2018) and its RC hybrid (ASP-RC).

Two agents share the task's environment. *Alice*, a policy of her own with an extra STOP
output, starts at the goal and acts until she chooses STOP (or 2T steps, T = the task's
horizon); *Bob*, the learner, then starts from where she stopped and has to reach the goal.
Alice is rewarded for end states that take Bob long to solve, so her stopping points grow
outwards from the goal as Bob improves: an implicit start-state curriculum. The paper compares
against two variants (§5.2.3, Fig. 5a; settings: reference ``paper-settings.md`` §7 and §9
"ASP"):

- :class:`AsymmetricSelfPlay` — the original algorithm. Per l = ``update_every`` training
  iterations, the first is a self-play iteration (one TRPO step of Alice and one of Bob on the
  self-play episodes), the other l − 1 train Bob on the task from uniform starts.
- :class:`AsymmetricSelfPlayRC` — the hybrid of the paper's [9]: self-play only trains Alice;
  her end states become the start set of Reverse Curriculum Generation, over which Bob trains
  on the task, labelled and filtered as in RC.

One self-play episode (reference §7, §9):

1. Alice starts at the goal: the goal cell's centre (discrete maze), uniform inside the goal
   cell (continuous maze). At each of at most 2T decisions she either moves or chooses STOP.
   STOP ends her episode *without moving*; t_A is the number of moves she made (0 … 2T).
   Reaching the goal does not end her episode (she starts there).
2. Bob starts from Alice's end state with velocity 0 (``env.reset`` on her end positions) and
   has a budget of max(2T − t_A, 5) steps; he succeeds when the environment's ``terminated``
   fires (the task's success test). t_B = the steps he used: his success step, else his budget.
3. Rewards, each at the owner's last step, 0 elsewhere: Alice max(0, t_B − t_A); Bob −t_B
   (used only where Bob is trained on self-play, i.e. in :class:`AsymmetricSelfPlay`).

Alice's STOP output. Discrete actions: a categorical policy over ``n_actions + 1`` actions, the
last one is STOP. Continuous actions: a Gaussian policy with ``action_dim + 1`` outputs, the
first ``action_dim`` are the acceleration passed to the environment, and she stops when
tanh(last output) > 0.99 (reference §7); the STOP dimension is recorded with the action, so
TRPO learns it like any other. Her STOP decision is a row of her rollout (TRPO must see the
choice to learn it) but not an environment step.

Alice observes the environment's observation and nothing else. Sukhbaatar et al. also give
Alice her start state; here it is always the goal (up to the in-cell offset), so it adds no
information. She sees no clock either, as in the reference: keep it simple.

Vectorization: self-play episodes run in waves of many episodes at once, one batched policy
call per time step for Alice's phase and one for Bob's; episodes whose phase ended are masked
out (per-episode budgets differ). A round collects waves until Bob's episodes reach the
learner's batch size and keeps the shortest prefix, in start order, that does — the same rule
as :func:`~startcurriculum.rl.rollout.collect`, so late, short episodes are not favoured.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from startcurriculum.baselines.base import check_integer
from startcurriculum.baselines.reverse_curriculum import ReverseCurriculum, balanced_choice
from startcurriculum.spaces import GridStartSpace
from startcurriculum.types import TrajectoryBatch

if TYPE_CHECKING:  # torch stays out of ``import startcurriculum.baselines``
    from startcurriculum.rl.rollout import Rollout
    from startcurriculum.rl.trpo import TRPOConfig

#: Alice stops when tanh of her last (continuous) output exceeds this (reference §7).
STOP_TANH = 0.99
#: the fewest steps Bob is ever given: max(2T − t_A, MIN_BOB_STEPS) (reference §7)
MIN_BOB_STEPS = 5
#: an RC ``update_every`` that never comes round: ASP-RC makes RC's rounds itself
_NEVER = 1 << 62


def _hidden(value: Any) -> tuple[int, ...]:
    try:
        hidden = tuple(value)
    except TypeError:
        raise ValueError(
            f"policy_hidden must be a sequence of layer sizes, got {value!r}"
        ) from None
    if not hidden or not all(
        isinstance(h, numbers.Integral) and not isinstance(h, bool) and h > 0 for h in hidden
    ):
        raise ValueError(
            f"policy_hidden must be a non-empty sequence of positive layer sizes, got {value!r}"
        )
    return tuple(int(h) for h in hidden)


# -- Rollout plumbing ---------------------------------------------------------------------------
def _episode_major(
    episode: np.ndarray, t: np.ndarray, lengths: np.ndarray, column: np.ndarray
) -> np.ndarray:
    """Rows logged time step by time step, reordered episode after episode, each in time order.

    Row k belongs to episode ``episode[k]`` at time ``t[k]``, so its place is
    ``offset[episode] + t``: one scatter instead of a sort.
    """
    dest = (np.cumsum(lengths) - lengths)[episode] + t
    out = np.empty_like(column)
    out[dest] = column
    return out


def _rollout_head(rollout: Rollout, m: int) -> Rollout:
    """The first ``m`` episodes of a rollout (a copy)."""
    from startcurriculum.rl.rollout import Rollout

    rows = int(rollout.lengths[:m].sum())
    return Rollout(
        obs=rollout.obs[:rows].copy(),
        actions=rollout.actions[:rows].copy(),
        rewards=rollout.rewards[:rows].copy(),
        episode=rollout.episode[:rows].copy(),
        states=rollout.states[:rows].copy(),
        success=rollout.success[:m].copy(),
        lengths=rollout.lengths[:m].copy(),
        starts=rollout.starts[:m].copy(),
    )


def _rollout_concat(parts: list[Rollout]) -> Rollout:
    """Rollouts one after another, episodes renumbered."""
    from startcurriculum.rl.rollout import Rollout

    offsets = np.cumsum([0] + [p.num_episodes for p in parts[:-1]])
    return Rollout(
        obs=np.concatenate([p.obs for p in parts]),
        actions=np.concatenate([p.actions for p in parts]),
        rewards=np.concatenate([p.rewards for p in parts]),
        episode=np.concatenate([p.episode + o for p, o in zip(parts, offsets, strict=True)]),
        states=np.concatenate([p.states for p in parts]),
        success=np.concatenate([p.success for p in parts]),
        lengths=np.concatenate([p.lengths for p in parts]),
        starts=np.concatenate([p.starts for p in parts]),
    )


@dataclass
class SelfPlayEpisodes:
    """Self-play episodes: episode e of ``alice`` is followed by episode e of ``bob``.

    ``alice`` rows are her decisions (moves, then the STOP decision if she chose it), with the
    STOP dimension in ``actions``; her reward max(0, t_B − t_A) sits on her last row and her
    ``success`` marks episodes with a positive reward (Bob needed longer than she did).
    ``bob`` rows are Bob's steps from her end state, reward −t_B on his last row, ``success``
    where he reached the goal within his budget; ``bob.starts`` are Alice's end states.
    """

    alice: Rollout
    bob: Rollout
    alice_steps: np.ndarray  # (E,) t_A: Alice's moves
    stopped: np.ndarray  # (E,) bool: Alice chose STOP (else she used all 2T moves)
    end_states: np.ndarray  # (E, d) Alice's end states = Bob's starts
    budgets: np.ndarray  # (E,) Bob's steps allowed, max(2T − t_A, 5)
    bob_steps: np.ndarray  # (E,) t_B
    alice_rewards: np.ndarray  # (E,) max(0, t_B − t_A)

    @property
    def num_episodes(self) -> int:
        return int(self.alice_steps.shape[0])

    def head(self, m: int) -> SelfPlayEpisodes:
        """The first ``m`` episodes."""
        return SelfPlayEpisodes(
            alice=_rollout_head(self.alice, m),
            bob=_rollout_head(self.bob, m),
            alice_steps=self.alice_steps[:m].copy(),
            stopped=self.stopped[:m].copy(),
            end_states=self.end_states[:m].copy(),
            budgets=self.budgets[:m].copy(),
            bob_steps=self.bob_steps[:m].copy(),
            alice_rewards=self.alice_rewards[:m].copy(),
        )

    @staticmethod
    def concatenate(parts: list[SelfPlayEpisodes]) -> SelfPlayEpisodes:
        return SelfPlayEpisodes(
            alice=_rollout_concat([p.alice for p in parts]),
            bob=_rollout_concat([p.bob for p in parts]),
            **{
                name: np.concatenate([getattr(p, name) for p in parts])
                for name in (
                    "alice_steps",
                    "stopped",
                    "end_states",
                    "budgets",
                    "bob_steps",
                    "alice_rewards",
                )
            },
        )


def _check_env(env: Any, space: GridStartSpace, name: str) -> None:
    required = ("reset", "step")
    missing = [a for a in required if not callable(getattr(env, a, None))]
    missing += [a for a in ("controllable", "horizon", "observation_dim") if not hasattr(env, a)]
    if missing:
        raise ValueError(
            f"{name} must be a vectorized environment with reset(starts), step(actions), "
            f"controllable, horizon and observation_dim; {type(env).__name__} lacks {missing}"
        )
    attribute = "n_actions" if getattr(env, "discrete_actions", False) else "action_dim"
    if not isinstance(getattr(env, attribute, None), numbers.Integral):
        raise ValueError(f"{name} {type(env).__name__} must define an integer {attribute}")
    env_space = getattr(env, "start_space", None)
    if env_space is not None and env_space.shape != space.shape:
        raise ValueError(
            f"{name}'s start space has grid {env_space.shape}, the generator's {space.shape}: "
            "self-play must run in the task's maze"
        )


class AsymmetricSelfPlay:
    """ASP (Sukhbaatar et al. 2018) as a start generator plus a self-play hook
    (:class:`~startcurriculum.baselines.base.StartGenerator`; reference §9 "ASP").

    Hook contract with the training loop: at the start of every iteration ``i`` (0, 1, …) the
    loop calls :meth:`self_play` ``(i, learner_policy, loop_rng)``. When ``i % l == 0`` it runs
    a self-play round — Alice is updated here, with her own policy, critic and TRPO — and
    returns Bob's self-play :class:`~startcurriculum.rl.rollout.Rollout` (whole episodes, at
    least ``trpo_config.batch_size`` steps, reward −t_B at Bob's last step); the loop must use
    it as that iteration's batch (one TRPO step of the learner on it, counted as training
    steps, then :meth:`observe` on it as on any batch). Otherwise it returns None and the loop
    collects its task batch from :meth:`sample`: uniform over the feasible space.

    Parameters
    ----------
    space:
        The start space S̄ (feasibility, goal cell).
    env:
        A vectorized environment of the task used only for self-play (not the training env):
        :class:`~startcurriculum.envs.DiscreteMaze` or
        :class:`~startcurriculum.envs.ContinuousMaze`.
    policy_hidden:
        Hidden layers of Alice's policy and critic (paper: three of 64, as Bob's).
    update_every:
        l: one self-play iteration per l training iterations (paper: 5).
    trpo_config:
        Alice's TRPO settings; its ``batch_size`` is also the number of Bob steps a round
        collects (default: the paper's maze settings, batch 3200).
    rng:
        The generator's own random numbers: Alice's actions, her in-cell start offsets, her
        networks' initial weights. Bob's actions draw from the loop's generator passed to
        :meth:`self_play`, as in his training rollouts. Default ``np.random.default_rng(0)``.
    max_parallel:
        The most self-play episodes stepped together in one wave.

    Attributes
    ----------
    alice_policy, alice_value, alice_trpo:
        Alice's networks and optimiser (replace ``alice_policy`` with any object that has
        ``act(obs, rng)`` to script her, as the tests do; :meth:`play` needs nothing else).
    updates:
        Self-play rounds so far (Alice's TRPO updates). The start distribution itself is
        always uniform.
    extra_steps:
        Environment steps not in a batch the learner trains on: every move of Alice, and Bob's
        steps in episodes dropped past the batch (the tail of the last wave).
    """

    def __init__(
        self,
        space: GridStartSpace,
        env: Any,
        policy_hidden: Sequence[int] = (64, 64, 64),
        update_every: int = 5,
        trpo_config: TRPOConfig | None = None,
        rng: np.random.Generator | None = None,
        max_parallel: int = 1024,
    ):
        import torch

        from startcurriculum.rl import TRPO, TRPOConfig, ValueFunction
        from startcurriculum.rl.policies import CategoricalPolicy, GaussianPolicy

        self.update_every = check_integer("update_every (l)", update_every, 1)
        self.max_parallel = check_integer("max_parallel", max_parallel, 1)
        self.policy_hidden = _hidden(policy_hidden)
        if trpo_config is None:
            trpo_config = TRPOConfig()
        elif not isinstance(trpo_config, TRPOConfig):
            raise ValueError(f"trpo_config must be a TRPOConfig, got {type(trpo_config).__name__}")
        self.trpo_config = trpo_config.validate()
        if not isinstance(space, GridStartSpace):
            raise ValueError(f"space must be a GridStartSpace, got {type(space).__name__}")
        _check_env(env, space, "env")
        self.space = space
        self.env = env
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.discrete = bool(getattr(env, "discrete_actions", False))
        self.double_horizon = 2 * int(env.horizon)

        obs_dim = int(env.observation_dim)
        # Alice's initial weights come from the generator's own stream, and the global torch
        # stream is left as it was: the learner's networks do not depend on whether (or when)
        # an ASP generator was built.
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(int(self.rng.integers(1 << 62)))
            if self.discrete:
                self.alice_policy: Any = CategoricalPolicy(
                    obs_dim, int(env.n_actions) + 1, self.policy_hidden
                )
            else:
                self.alice_policy = GaussianPolicy(
                    obs_dim, int(env.action_dim) + 1, self.policy_hidden
                )
            self.alice_value = ValueFunction(obs_dim, self.policy_hidden)
        self.alice_trpo = TRPO(self.alice_policy, self.alice_value, self.trpo_config)

        self.iteration = 0  # batches observed
        self.updates = 0
        self.extra_steps = 0
        self._bob_length = math.nan  # mean t_B of the last round: sizes the next first wave
        self._last = self._summary(None)

    # -- self-play episodes -------------------------------------------------------------------
    def _alice_starts(self, n: int) -> np.ndarray:
        return self.space.sample_in_cells(np.full(n, self.space.goal_index), self.rng)

    def _split_alice(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(stop flags, environment actions) of Alice's raw actions."""
        if self.discrete:
            actions = np.asarray(actions, dtype=np.int64)
            return actions == int(self.env.n_actions), actions
        actions = np.asarray(actions, dtype=np.float32)
        return np.tanh(actions[:, -1]) > STOP_TANH, actions[:, :-1]

    def play(self, bob_policy: Any, n: int, rng: np.random.Generator) -> SelfPlayEpisodes:
        """``n`` self-play episodes stepped together; updates nothing, counts nothing.

        Alice draws from the generator's own ``rng``, Bob (``bob_policy.act(obs, rng)``) from
        ``rng``. See the module docstring for the episode's rules.
        """
        from startcurriculum.rl.rollout import Rollout

        n = check_integer("n", n, 1)
        env, horizon2 = self.env, self.double_horizon

        # Alice's phase: decisions t = 0 … 2T−1 of the episodes that have neither stopped nor
        # made 2T moves; one policy call per decision for all of them.
        starts = self._alice_starts(n)
        obs = env.reset(starts)
        alive = np.arange(n)
        moves = np.zeros(n, dtype=np.int64)
        stopped = np.zeros(n, dtype=bool)
        end = starts.copy()
        log: dict[str, list[np.ndarray]] = {k: [] for k in ("ep", "t", "obs", "act", "state")}
        env_actions: np.ndarray | None = None
        for t in range(horizon2):
            positions = env.controllable[alive]
            alice_obs = obs[alive]
            actions = np.asarray(self.alice_policy.act(alice_obs, self.rng))
            stop, move = self._split_alice(actions)
            log["ep"].append(alive)
            log["t"].append(np.full(alive.shape[0], t))
            log["obs"].append(np.asarray(alice_obs, dtype=np.float32))
            log["act"].append(actions.astype(np.int64 if self.discrete else np.float32))
            log["state"].append(positions)
            if stop.any():
                # STOP ends the episode where she stands: no move is applied.
                end[alive[stop]] = positions[stop]
                stopped[alive[stop]] = True
            movers = alive[~stop]
            if movers.shape[0] == 0:
                alive = movers
                break
            if env_actions is None:
                env_actions = np.zeros((n, *move.shape[1:]), dtype=move.dtype)
            # Every slot steps; the actions of finished episodes are stale and ignored.
            env_actions[movers] = move[~stop]
            obs = env.step(env_actions)[0]
            moves[movers] += 1
            alive = movers
        if alive.shape[0]:
            end[alive] = env.controllable[alive]  # 2T moves: stopped by the limit
        alice_lengths = moves + stopped

        # Bob's phase: from Alice's end states, velocity 0, until success or his budget.
        budgets = np.maximum(horizon2 - moves, MIN_BOB_STEPS)
        obs = env.reset(end)
        alive = np.arange(n)
        bob_steps = np.zeros(n, dtype=np.int64)
        success = np.zeros(n, dtype=bool)
        bob_log: dict[str, list[np.ndarray]] = {k: [] for k in ("ep", "t", "obs", "act", "state")}
        if self.discrete:
            bob_buf = np.zeros(n, dtype=np.int64)
        else:
            bob_buf = np.zeros((n, int(env.action_dim)), dtype=np.float32)
        for t in range(int(budgets.max())):
            positions = env.controllable[alive]
            bob_obs = obs[alive]
            actions = np.asarray(bob_policy.act(bob_obs, rng)).astype(bob_buf.dtype)
            bob_buf[alive] = actions
            obs, _, terminated, reached_goal = env.step(bob_buf)
            bob_log["ep"].append(alive)
            bob_log["t"].append(np.full(alive.shape[0], t))
            bob_log["obs"].append(np.asarray(bob_obs, dtype=np.float32))
            bob_log["act"].append(actions)
            bob_log["state"].append(positions)
            bob_steps[alive] += 1
            success[alive] |= np.asarray(reached_goal, dtype=bool)[alive]
            reached = np.asarray(terminated, dtype=bool)[alive]
            alive = alive[~(reached | (bob_steps[alive] >= budgets[alive]))]
            if alive.shape[0] == 0:
                break

        alice_rewards = np.maximum(0, bob_steps - moves)

        def assemble(
            parts: dict[str, list[np.ndarray]],
            lengths: np.ndarray,
            rewards: np.ndarray,
            won: np.ndarray,
        ) -> Rollout:
            # Every episode has at least one row: Alice decides at least once (2T ≥ 2), Bob's
            # budget is at least MIN_BOB_STEPS.
            episode = np.concatenate(parts["ep"]).astype(np.int64)
            t = np.concatenate(parts["t"]).astype(np.int64)
            states = _episode_major(episode, t, lengths, np.concatenate(parts["state"]))
            step_rewards = np.zeros(int(lengths.sum()), dtype=np.float32)
            # Each owner's reward sits on its episode's last row.
            step_rewards[np.cumsum(lengths) - 1] = rewards
            return Rollout(
                obs=_episode_major(episode, t, lengths, np.concatenate(parts["obs"])),
                actions=_episode_major(episode, t, lengths, np.concatenate(parts["act"])),
                rewards=step_rewards,
                episode=np.repeat(np.arange(n, dtype=np.int64), lengths),
                states=states.astype(np.float64),
                success=won,
                lengths=lengths.astype(np.int64),
                starts=states[np.cumsum(lengths) - lengths].astype(np.float64),
            )

        return SelfPlayEpisodes(
            alice=assemble(log, alice_lengths, alice_rewards, alice_rewards > 0),
            bob=assemble(bob_log, bob_steps, -bob_steps, success),
            alice_steps=moves,
            stopped=stopped,
            end_states=end,
            budgets=budgets,
            bob_steps=bob_steps,
            alice_rewards=alice_rewards,
        )

    def collect(
        self, bob_policy: Any, rng: np.random.Generator, min_episodes: int = 1
    ) -> tuple[SelfPlayEpisodes, int]:
        """Self-play episodes until Bob's steps reach ``trpo_config.batch_size`` (and at least
        ``min_episodes`` episodes): the shortest such prefix in start order.

        Returns the kept episodes and the environment steps of everything run (Alice's moves
        and Bob's steps, dropped episodes included). The waves are sized from the mean t_B seen
        so far (this round, else the last one, else 2T) so that one wave usually suffices;
        the prefix rule keeps the batch unbiased whatever the wave sizes.
        """
        target = int(self.trpo_config.batch_size)
        waves: list[SelfPlayEpisodes] = []
        bob_total, episodes, run_steps = 0, 0, 0
        while bob_total < target or episodes < min_episodes:
            if episodes:
                estimate = bob_total / episodes
            elif math.isfinite(self._bob_length):
                estimate = self._bob_length
            else:
                estimate = float(self.double_horizon)
            # A 10 % margin: a second wave costs another 2T policy calls.
            need = math.ceil(1.1 * max(target - bob_total, 0) / max(estimate, 1.0))
            n = min(self.max_parallel, max(need, min_episodes - episodes, 1))
            wave = self.play(bob_policy, n, rng)
            waves.append(wave)
            episodes += n
            bob_total += int(wave.bob_steps.sum())
            run_steps += int(wave.alice_steps.sum() + wave.bob_steps.sum())
        played = waves[0] if len(waves) == 1 else SelfPlayEpisodes.concatenate(waves)
        cumulative = np.cumsum(played.bob_steps)
        keep = max(int(np.searchsorted(cumulative, target)) + 1, min_episodes)
        kept = played.head(keep) if keep < played.num_episodes else played
        return kept, run_steps

    def play_round(
        self, bob_policy: Any, rng: np.random.Generator, min_episodes: int = 1
    ) -> SelfPlayEpisodes:
        """One self-play round: collect, one TRPO step of Alice on her episodes, statistics.

        Counts every environment step of the round in :attr:`extra_steps` except the kept
        episodes' Bob steps, which belong to the learner's batch when it trains on them (ASP-RC
        adds those itself).
        """
        kept, run_steps = self.collect(bob_policy, rng, min_episodes)
        stats = self.alice_trpo.update(kept.alice)
        self.extra_steps += run_steps - int(kept.bob_steps.sum())
        self._bob_length = float(kept.bob_steps.mean())
        self.updates += 1
        self._last = self._summary(kept, stats)
        return kept

    def _summary(
        self, episodes: SelfPlayEpisodes | None, stats: dict[str, float] | None = None
    ) -> dict[str, float]:
        if episodes is None:
            nan = math.nan
            return dict.fromkeys(
                (
                    "asp_episodes",
                    "asp_alice_steps",
                    "asp_alice_stopped",
                    "asp_alice_reward",
                    "asp_alice_kl",
                    "asp_bob_steps",
                    "asp_bob_success",
                ),
                nan,
            )
        return {
            "asp_episodes": float(episodes.num_episodes),
            "asp_alice_steps": float(episodes.alice_steps.mean()),
            "asp_alice_stopped": float(episodes.stopped.mean()),
            "asp_alice_reward": float(episodes.alice_rewards.mean()),
            "asp_alice_kl": float((stats or {}).get("kl", math.nan)),
            "asp_bob_steps": float(episodes.bob_steps.mean()),
            "asp_bob_success": float(episodes.bob.success.mean()),
        }

    # -- the hook -----------------------------------------------------------------------------
    def self_play(
        self, iteration: int, bob_policy: Any, rng: np.random.Generator
    ) -> Rollout | None:
        """At iterations 0, l, 2l, …: a self-play round, and Bob's self-play rollout for the
        loop to train the learner on; at the others None (train on the task)."""
        iteration = check_integer("iteration", iteration, 0)
        if iteration % self.update_every:
            return None
        return self.play_round(bob_policy, rng).bob

    # -- StartGenerator -----------------------------------------------------------------------
    def begin(self) -> None:
        """Nothing to prepare: the task starts are uniform from the first iteration."""

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """n starts uniform over the feasible space (Bob's task iterations)."""
        return self.space.sample_uniform(int(n), rng)

    def observe(self, batch: TrajectoryBatch) -> bool:
        """Count the batch (its content is not used); True after iterations l, 2l, …, the
        cadence on which the loop evaluates and checkpoints."""
        self.iteration += 1
        return self.iteration % self.update_every == 0

    def stats(self) -> dict[str, float]:
        """The last self-play round (NaN before the first): ``asp_episodes``,
        ``asp_alice_steps`` (mean t_A), ``asp_alice_stopped`` (fraction ended by STOP),
        ``asp_alice_reward``, ``asp_alice_kl`` (her TRPO step's KL), ``asp_bob_steps`` (mean
        t_B), ``asp_bob_success`` (fraction Bob solved)."""
        return dict(self._last)

    # -- checkpointing ------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        # Cloned: TRPO writes the parameters in place, which would change a saved reference.
        return {
            "iteration": self.iteration,
            "updates": self.updates,
            "extra_steps": self.extra_steps,
            "bob_length": self._bob_length,
            "last": dict(self._last),
            "alice_policy": {k: v.clone() for k, v in self.alice_policy.state_dict().items()},
            "alice_value": {k: v.clone() for k, v in self.alice_value.state_dict().items()},
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.alice_policy.load_state_dict(state["alice_policy"])
        self.alice_value.load_state_dict(state["alice_value"])
        self.iteration = int(state["iteration"])
        self.updates = int(state["updates"])
        self.extra_steps = int(state["extra_steps"])
        self._bob_length = float(state["bob_length"])
        self._last = {k: float(v) for k, v in state["last"].items()}
        self.rng.bit_generator.state = state["rng"]


class AsymmetricSelfPlayRC:
    """ASP-RC (the paper's [9]; reference §9 "ASP"): Alice's end states are RC's starts.

    Composition, not a copy of either algorithm:

    - an inner :class:`AsymmetricSelfPlay` (:attr:`asp`) runs the self-play rounds and trains
      Alice (its :meth:`~AsymmetricSelfPlay.play_round`); Bob acts in them but is not trained
      on them: :meth:`self_play` always returns None;
    - an inner :class:`~startcurriculum.baselines.reverse_curriculum.ReverseCurriculum`
      (:attr:`rc`) holds the start set (:meth:`sample` is RC's uniform draw from it), counts
      the task episodes per start (:meth:`observe` passes every batch to ``rc.observe``),
      labels them (``rc.labels``), and keeps the replay buffer (``rc.admit``). RC's own rounds
      — Brownian expansion from good starts and its no-good-start fallbacks — are switched
      off (its ``update_every`` is set beyond reach): here Alice proposes the new starts.

    One round, every l iterations: after iteration k·l (:meth:`observe`) the starts seen twice
    are labelled and the good ones (``low < p < high``) enter RC's replay buffer; at iteration
    k·l (:meth:`self_play`, before that iteration's batch) Alice plays a round (Bob steps ≥
    the batch size and at least ``n_new`` episodes), takes one TRPO step, and the new start
    set is ``n_new`` of her end states (distinct episodes) plus ``n_old`` starts replayed from
    the buffer (none while it is empty), installed with ``rc.set_starts``. :meth:`begin`
    fills the start set with ``n_new`` starts in the goal cell so that nothing walks before
    training; the training loop calls :meth:`self_play` before its first batch, so in a run
    the first l iterations already train on the end states of the untrained Alice.

    Reading of the paper. §9 of the reference (Alice's end states *are* the starts) is
    followed by default. The paper's wording "used as the good states in the RC algorithm"
    also admits seeding RC's Brownian expansion with them: ``expand_alice=True`` does that
    (an expansion of ``walk_states`` states from her end states, ``n_new`` of them kept).

    Parameters are those of :class:`AsymmetricSelfPlay` and of
    :class:`~startcurriculum.baselines.reverse_curriculum.ReverseCurriculum` (``walk_env``,
    ``walk_steps`` and ``walk_states`` matter only with ``expand_alice``).

    :attr:`extra_steps` counts every self-play step (Alice's and Bob's: the learner never
    trains on them) and RC's walks.
    """

    def __init__(
        self,
        space: GridStartSpace,
        env: Any,
        walk_env: Any,
        policy_hidden: Sequence[int] = (64, 64, 64),
        update_every: int = 5,
        n_new: int = 50,
        n_old: int = 25,
        low: float = 0.1,
        high: float = 0.9,
        replay_distance: float = 0.1,
        walk_steps: int = 20,
        walk_states: int = 1000,
        expand_alice: bool = False,
        trpo_config: TRPOConfig | None = None,
        rng: np.random.Generator | None = None,
        max_parallel: int = 1024,
    ):
        rng = rng if rng is not None else np.random.default_rng(0)
        self.asp = AsymmetricSelfPlay(
            space,
            env,
            policy_hidden=policy_hidden,
            update_every=update_every,
            trpo_config=trpo_config,
            rng=rng,
            max_parallel=max_parallel,
        )
        self.rc = ReverseCurriculum(
            space,
            walk_env,
            update_every=_NEVER,
            n_new=n_new,
            n_old=n_old,
            walk_steps=walk_steps,
            walk_states=walk_states,
            low=low,
            high=high,
            replay_distance=replay_distance,
            # RC's subsampling and walks get a stream of their own, derived once.
            rng=np.random.default_rng(int(rng.integers(1 << 62))),
        )
        if not isinstance(expand_alice, bool):
            raise ValueError(f"expand_alice must be True or False, got {expand_alice!r}")
        self.expand_alice = expand_alice
        self.space = space
        self.update_every = self.asp.update_every
        self.n_new = self.rc.n_new
        self.n_old = self.rc.n_old
        self.iteration = 0
        self.updates = 0
        self.bob_self_play_steps = 0
        self.last_labelled = 0
        self.last_good = 0
        self._begun = False

    @property
    def extra_steps(self) -> int:
        return self.asp.extra_steps + self.bob_self_play_steps + self.rc.extra_steps

    @property
    def alice_policy(self) -> Any:
        return self.asp.alice_policy

    # -- the hook -----------------------------------------------------------------------------
    def self_play(self, iteration: int, bob_policy: Any, rng: np.random.Generator) -> None:
        """At iterations 0, l, 2l, …: a self-play round (Alice trained, Bob not) and a new RC
        start set from her end states. Always None: the loop trains Bob on the task."""
        iteration = check_integer("iteration", iteration, 0)
        if iteration % self.update_every:
            return None
        self.begin()
        kept = self.asp.play_round(bob_policy, rng, min_episodes=self.n_new)
        self.bob_self_play_steps += int(kept.bob_steps.sum())
        proposals = kept.end_states
        if self.expand_alice:
            proposals = self.rc.expand(proposals)
        rc_rng = self.rc.rng
        parts = [proposals[balanced_choice(proposals.shape[0], self.n_new, rc_rng)]]
        buffer = self.rc.buffer
        if self.n_old and buffer.shape[0]:
            parts.append(buffer[balanced_choice(buffer.shape[0], self.n_old, rc_rng)])
        self.rc.set_starts(np.concatenate(parts))
        self.updates += 1
        return None

    # -- StartGenerator -----------------------------------------------------------------------
    def begin(self) -> None:
        """The start set before the first self-play round: ``n_new`` starts in the goal cell."""
        if self._begun:
            return
        self._begun = True
        goal = np.full(self.n_new, self.space.goal_index)
        self.rc.set_starts(self.space.sample_in_cells(goal, self.rc.rng))

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """RC's draw: n starts uniform, with replacement, from the current start set."""
        self.begin()
        return self.rc.sample(n, rng)

    def observe(self, batch: TrajectoryBatch) -> bool:
        """RC counts the batch's episodes per start; after iterations l, 2l, … the labelled
        good starts enter the replay buffer and True is returned (the next :meth:`self_play`
        makes the new start set)."""
        self.begin()
        self.rc.observe(batch)
        self.asp.observe(batch)  # keeps the inner counter in step (nothing else)
        self.iteration += 1
        if self.iteration % self.update_every:
            return False
        states, p = self.rc.labels()
        good = states[(p > self.rc.low) & (p < self.rc.high)]
        self.last_labelled = int(states.shape[0])
        self.last_good = int(good.shape[0])
        if good.shape[0]:
            self.rc.admit(good)
        return True

    def stats(self) -> dict[str, float]:
        """RC's ``rc_starts`` and ``rc_buffer``; ``rc_labelled`` and ``rc_good`` of the last
        labelling (made here, RC's own rounds being off; its ``rc_fallback`` is dropped, as no
        fallback exists); the ``asp_*`` keys of :meth:`AsymmetricSelfPlay.stats`."""
        rc = self.rc.stats()
        return {
            "rc_starts": rc["rc_starts"],
            "rc_labelled": self.last_labelled,
            "rc_good": self.last_good,
            "rc_buffer": rc["rc_buffer"],
            **self.asp.stats(),
        }

    # -- checkpointing ------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        return {
            "asp": self.asp.state_dict(),
            "rc": self.rc.state_dict(),
            "iteration": self.iteration,
            "updates": self.updates,
            "bob_self_play_steps": self.bob_self_play_steps,
            "last_labelled": self.last_labelled,
            "last_good": self.last_good,
            "begun": self._begun,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.asp.load_state_dict(state["asp"])
        self.rc.load_state_dict(state["rc"])
        self.iteration = int(state["iteration"])
        self.updates = int(state["updates"])
        self.bob_self_play_steps = int(state["bob_self_play_steps"])
        self.last_labelled = int(state["last_labelled"])
        self.last_good = int(state["last_good"])
        self._begun = bool(state["begun"])
