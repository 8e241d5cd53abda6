"""Rollouts assembled by hand: rows logged time step by time step, heads and concatenations.

:func:`~startcurriculum.rl.rollout.collect` and :func:`~startcurriculum.rl.rollout.run_episodes`
build their :class:`~startcurriculum.rl.rollout.Rollout` themselves. Code that steps a task its
own way (asymmetric self-play's Alice and Bob, whose episodes have per-episode budgets and
rewards of their own) logs one block of rows per time step, for the episodes still running,
and turns the log into a rollout with these functions:

- :func:`episode_major` reorders one logged column episode after episode, each in time order;
- :func:`rollout_from_log` builds a whole rollout from such a log (rewards per row, or one
  reward per episode on its last row);
- :func:`rollout_head` keeps the first m episodes, :func:`concat_rollouts` puts rollouts one
  after another.

Numpy only (the :class:`Rollout` dataclass is imported from ``rl.rollout``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from startcurriculum.rl.rollout import Rollout


def episode_major(
    episode: np.ndarray, t: np.ndarray, lengths: np.ndarray, column: np.ndarray
) -> np.ndarray:
    """Rows logged time step by time step, reordered episode after episode, each in time order.

    Row k belongs to episode ``episode[k]`` at time ``t[k]`` (0 … lengths[e] − 1, each pair
    exactly once), so its place is ``offset[episode] + t``: one scatter instead of a sort.
    ``column`` may have any trailing shape; its dtype is kept.
    """
    episode = np.asarray(episode, dtype=np.int64)
    lengths = np.asarray(lengths, dtype=np.int64)
    column = np.asarray(column)
    if episode.shape[0] != column.shape[0] or np.shape(t) != episode.shape:
        raise ValueError(
            f"episode {episode.shape}, t {np.shape(t)} and column {column.shape} need one "
            "entry per logged row"
        )
    if column.shape[0] != int(lengths.sum()):
        raise ValueError(
            f"the log holds {column.shape[0]} rows, the episode lengths add up to "
            f"{int(lengths.sum())}"
        )
    dest = (np.cumsum(lengths) - lengths)[episode] + np.asarray(t, dtype=np.int64)
    out = np.empty_like(column)
    out[dest] = column
    return out


def last_step_rewards(lengths: np.ndarray, rewards: np.ndarray) -> np.ndarray:
    """Per-row float32 rewards (N,) with ``rewards[e]`` on episode e's last row, 0 elsewhere.

    Every episode needs at least one row."""
    lengths = np.asarray(lengths, dtype=np.int64)
    if lengths.size and lengths.min() <= 0:
        raise ValueError("every episode needs at least one row to carry its reward")
    out = np.zeros(int(lengths.sum()), dtype=np.float32)
    out[np.cumsum(lengths) - 1] = rewards
    return out


def rollout_from_log(
    episode: np.ndarray,
    t: np.ndarray,
    lengths: np.ndarray,
    *,
    states: np.ndarray,
    obs: np.ndarray,
    actions: np.ndarray,
    success: np.ndarray,
    rewards: np.ndarray | None = None,
    final_rewards: np.ndarray | None = None,
    terminated: np.ndarray | None = None,
    truncated: np.ndarray | None = None,
    final_obs: np.ndarray | None = None,
    horizon_is_terminal: bool = True,
) -> Rollout:
    """A :class:`Rollout` of episodes 0 … E − 1 (E = ``len(lengths)``) from a time-major log.

    ``episode``, ``t`` and the per-row columns ``states``, ``obs``, ``actions`` (and
    ``rewards``) are in log order (see :func:`episode_major`). Give exactly one of
    ``rewards`` (per row) and ``final_rewards`` (one per episode, put on its last row,
    :func:`last_step_rewards`). ``success``, ``terminated``, ``truncated`` and ``final_obs``
    are per episode. States become float64, obs and rewards float32; actions keep their dtype.
    Each episode's start is its first state.
    """
    if (rewards is None) == (final_rewards is None):
        raise ValueError("give exactly one of rewards (per row) and final_rewards (per episode)")
    lengths = np.asarray(lengths, dtype=np.int64)
    n_episodes = int(lengths.shape[0])
    offsets = np.cumsum(lengths) - lengths
    states = episode_major(episode, t, lengths, np.asarray(states)).astype(np.float64)
    if rewards is not None:
        step_rewards = episode_major(episode, t, lengths, np.asarray(rewards, np.float32))
    else:
        step_rewards = last_step_rewards(lengths, np.asarray(final_rewards))
    success = np.asarray(success, dtype=bool)
    if success.shape != (n_episodes,):
        raise ValueError(f"success needs one entry per episode ({n_episodes}), got {success.shape}")
    return Rollout(
        obs=episode_major(episode, t, lengths, np.asarray(obs, dtype=np.float32)),
        actions=episode_major(episode, t, lengths, np.asarray(actions)),
        rewards=step_rewards,
        episode=np.repeat(np.arange(n_episodes, dtype=np.int64), lengths),
        states=states,
        success=success,
        lengths=lengths.copy(),
        starts=states[offsets].copy(),
        terminated=None if terminated is None else np.asarray(terminated, dtype=bool),
        truncated=None if truncated is None else np.asarray(truncated, dtype=bool),
        final_obs=None if final_obs is None else np.asarray(final_obs, dtype=np.float32),
        horizon_is_terminal=bool(horizon_is_terminal),
    )


def _head_or_none(array: np.ndarray | None, m: int) -> np.ndarray | None:
    return None if array is None else array[:m].copy()


def rollout_head(rollout: Rollout, m: int) -> Rollout:
    """The first ``m`` episodes of a rollout (a copy; per-episode outcomes kept)."""
    m = int(m)
    if not 0 <= m <= rollout.num_episodes:
        raise ValueError(f"cannot keep {m} of {rollout.num_episodes} episodes")
    rows = int(rollout.lengths[:m].sum())
    # obs and actions may be unrecorded (0 rows): slicing keeps them empty.
    return Rollout(
        obs=rollout.obs[:rows].copy(),
        actions=rollout.actions[:rows].copy(),
        rewards=rollout.rewards[:rows].copy(),
        episode=rollout.episode[:rows].copy(),
        states=rollout.states[:rows].copy(),
        success=rollout.success[:m].copy(),
        lengths=rollout.lengths[:m].copy(),
        starts=rollout.starts[:m].copy(),
        terminated=_head_or_none(rollout.terminated, m),
        truncated=_head_or_none(rollout.truncated, m),
        final_obs=_head_or_none(rollout.final_obs, m),
        horizon_is_terminal=rollout.horizon_is_terminal,
    )


def _concat_or_none(parts: Sequence[Rollout], name: str) -> np.ndarray | None:
    arrays = [getattr(p, name) for p in parts]
    if all(a is None for a in arrays):
        return None
    if any(a is None for a in arrays):
        raise ValueError(f"cannot concatenate rollouts of which only some record {name}")
    return np.concatenate(arrays)


def concat_rollouts(parts: Sequence[Rollout]) -> Rollout:
    """Rollouts one after another, episodes renumbered (all must agree on
    ``horizon_is_terminal`` and on which optional per-episode arrays they record)."""
    parts = list(parts)
    if not parts:
        raise ValueError("concat_rollouts needs at least one rollout")
    terminal = {p.horizon_is_terminal for p in parts}
    if len(terminal) != 1:
        raise ValueError("cannot concatenate rollouts that disagree on horizon_is_terminal")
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
        terminated=_concat_or_none(parts, "terminated"),
        truncated=_concat_or_none(parts, "truncated"),
        final_obs=_concat_or_none(parts, "final_obs"),
        horizon_is_terminal=terminal.pop(),
    )
