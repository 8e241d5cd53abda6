"""A single-file PPO (CleanRL style) with a start-state curriculum, on a Gymnasium vector env.

The whole loop is here, top to bottom: a ``SyncVectorEnv`` of the paper's discrete maze, each
sub-env wrapped in ``CurriculumWrapper`` (it draws its starts from the curriculum's last
distribution at every autoreset and returns finished episodes through ``info``); after each
rollout the episodes go to the curriculum, and a new distribution goes back to the sub-envs
when it changed. Nothing else about PPO changes.

    python examples/cleanrl_ppo.py --steps 200000 [--uniform]
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np
import torch
from torch import nn

import startcurriculum  # noqa: F401 - registers startcurriculum/DiscreteMaze-v0
from startcurriculum import PerformanceMap, SpatialGradient, StartCurriculum, Uniform
from startcurriculum.integrations import CurriculumWrapper, EpisodeCollector


def make_env() -> gym.Env:
    env = gym.make("startcurriculum/DiscreteMaze-v0").unwrapped  # our TaskEnv, no wrappers
    return CurriculumWrapper(env, env.start_space)


class Agent(nn.Module):
    def __init__(self, obs_dim: int, n_actions: int):
        super().__init__()
        self.critic = nn.Sequential(nn.Linear(obs_dim, 64), nn.Tanh(), nn.Linear(64, 1))
        self.actor = nn.Sequential(nn.Linear(obs_dim, 64), nn.Tanh(), nn.Linear(64, n_actions))

    def act(self, obs: torch.Tensor, action: torch.Tensor | None = None):
        dist = torch.distributions.Categorical(logits=self.actor(obs))
        action = dist.sample() if action is None else action
        return action, dist.log_prob(action), dist.entropy(), self.critic(obs).squeeze(-1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200_000)
    parser.add_argument("--envs", type=int, default=8)
    parser.add_argument("--rollout", type=int, default=128, help="steps per env per update")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--uniform", action="store_true")
    args = parser.parse_args()
    torch.manual_seed(args.seed)
    torch.set_num_threads(1)
    gamma, lam, clip, epochs, minibatches = 0.99, 0.95, 0.2, 4, 4

    envs = gym.vector.SyncVectorEnv([make_env for _ in range(args.envs)])
    space = envs.envs[0].start_space
    selector = Uniform() if args.uniform else SpatialGradient()
    curriculum = StartCurriculum(space, PerformanceMap(space), selector, update_every=2)
    collector = EpisodeCollector(space)
    envs.call("set_start_distribution", curriculum.distribution())
    agent = Agent(envs.single_observation_space.shape[0], envs.single_action_space.n)
    optimizer = torch.optim.Adam(agent.parameters(), lr=2.5e-4, eps=1e-5)

    n, t = args.envs, args.rollout
    obs_buf = torch.zeros((t, n, envs.single_observation_space.shape[0]))
    act_buf, logp_buf, rew_buf, done_buf, val_buf = (torch.zeros((t, n)) for _ in range(5))
    obs, _ = envs.reset(seed=args.seed)
    obs, done = torch.as_tensor(obs), torch.zeros(n)
    steps = 0
    while steps < args.steps:
        for k in range(t):
            obs_buf[k], done_buf[k] = obs, done
            with torch.no_grad():
                action, logp, _, value = agent.act(obs)
            act_buf[k], logp_buf[k], val_buf[k] = action, logp, value
            obs, reward, terminated, truncated, infos = envs.step(action.numpy())
            collector.add_infos(infos)  # finished episodes, with their s̄ and outcome
            rew_buf[k] = torch.as_tensor(reward, dtype=torch.float32)
            obs = torch.as_tensor(obs)
            done = torch.as_tensor(np.logical_or(terminated, truncated), dtype=torch.float32)
        steps += n * t
        if collector.pending and curriculum.observe(collector.batch()):  # Algorithm 1, l. 4–7
            envs.call("set_start_distribution", curriculum.distribution())

        # GAE and PPO's clipped update, as in CleanRL
        with torch.no_grad():
            next_value = agent.act(obs)[3]
            advantages, last = torch.zeros((t, n)), torch.zeros(n)
            for k in reversed(range(t)):
                nonterminal = 1.0 - (done if k == t - 1 else done_buf[k + 1])
                following = next_value if k == t - 1 else val_buf[k + 1]
                delta = rew_buf[k] + gamma * following * nonterminal - val_buf[k]
                last = delta + gamma * lam * nonterminal * last
                advantages[k] = last
            returns = advantages + val_buf
        b_obs, b_act = obs_buf.reshape(t * n, -1), act_buf.reshape(-1)
        b_logp, b_adv, b_ret = logp_buf.reshape(-1), advantages.reshape(-1), returns.reshape(-1)
        for _ in range(epochs):
            for index in torch.randperm(t * n).chunk(minibatches):
                _, logp, entropy, value = agent.act(b_obs[index], b_act[index].long())
                ratio = (logp - b_logp[index]).exp()
                adv = b_adv[index]
                adv = (adv - adv.mean()) / (adv.std() + 1e-8)
                policy_loss = -torch.min(ratio * adv, ratio.clamp(1 - clip, 1 + clip) * adv).mean()
                value_loss = 0.5 * ((value - b_ret[index]) ** 2).mean()
                loss = policy_loss + 0.5 * value_loss - 0.01 * entropy.mean()
                optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), 0.5)
                optimizer.step()
    stats = curriculum.stats()
    print(
        f"{steps} steps, {curriculum.updates} curriculum updates; start support "
        f"{stats['start_support']} cells, mean J {stats['pm_mean']:.3f}"
    )
    envs.close()


if __name__ == "__main__":
    main()
