"""The curriculum's cost under RLlib (new API stack, PPO) on Gymnasium-Robotics'
PointMaze_UMaze-v3, measured side by side with the same algorithm on the bare env, alternating,
medians. Both algorithms sample in the driver's own EnvRunner (no remote runners: no actor
start-up or transfer in the figures), 8 envs in one vector env, observations flattened.

- ``rllib_sample_overhead``: (wrapped − bare) / bare seconds per env step of
  ``EnvRunner.sample`` — the wrapper's reset and step, and the callback's ``on_episode_end``,
  against RLlib's own sampling (connectors, the RLModule's forward pass, the env); target
  ≤ 0.10;
- ``rllib_train_ratio``: ``Algorithm.train()`` env steps/s with wrapper + callback (which also
  fetches the episodes and updates the curriculum after every iteration) / without.

The curriculum is UST over every free cell from the first iteration on, as the bare env
resets, so that both sample the same kind of episodes (see ``bench_wrapper``). Needs RLlib's
dependencies and gymnasium-robotics; reports ``skipped`` without them.
"""

from __future__ import annotations

import json
import statistics
import time

#: env steps per ``sample`` call, and PPO's train batch (one ``train()`` = one batch)
SAMPLE_STEPS = 2000
TRAIN_BATCH = 2000


def _algorithm(curriculum: bool):
    from gymnasium.wrappers import FlattenObservation
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.tune.registry import register_env

    from bench_wrapper import _env, everywhere_curriculum
    from startcurriculum.integrations.rllib import curriculum_callback

    name = f"bench-point-maze-{'curriculum' if curriculum else 'bare'}"
    register_env(name, lambda config: FlattenObservation(_env(curriculum)))
    config = (
        PPOConfig()
        .environment(env=name)
        .env_runners(num_env_runners=0, num_envs_per_env_runner=8, rollout_fragment_length=250)
        .training(train_batch_size=TRAIN_BATCH, minibatch_size=500, num_epochs=1)
        .debugging(seed=0)
    )
    if curriculum:
        space = _env(True).get_wrapper_attr("start_space")
        config = config.callbacks(curriculum_callback(everywhere_curriculum(space, 1), seed=0))
    return config.build_algo()


def _sample_seconds_per_step(algorithm) -> float:
    runner = algorithm.env_runner
    start = time.perf_counter()
    episodes = runner.sample(num_timesteps=SAMPLE_STEPS, explore=True)
    seconds = time.perf_counter() - start
    return seconds / sum(len(episode) for episode in episodes)


def _train_steps_per_second(algorithm) -> float:
    start = time.perf_counter()
    result = algorithm.train()
    seconds = time.perf_counter() - start
    steps = result["env_runners"]["num_env_steps_sampled"]
    return float(steps) / seconds


def run(repeats: int = 10) -> dict:
    try:
        import gymnasium as gym
        import gymnasium_robotics
        import ray
        import ray.rllib  # noqa: F401
    except ImportError as exc:
        return {"skipped": f"needs RLlib and gymnasium-robotics ({exc})"}
    gym.register_envs(gymnasium_robotics)
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        bare, wrapped = _algorithm(False), _algorithm(True)
        for algorithm in (bare, wrapped):  # warm-up: first forward passes, first episodes
            _sample_seconds_per_step(algorithm)
            algorithm.train()
        sample = {"bare": [], "wrapped": []}
        train = {"bare": [], "wrapped": []}
        for _ in range(max(repeats, 3)):
            for key, algorithm in (("bare", bare), ("wrapped", wrapped)):
                sample[key].append(_sample_seconds_per_step(algorithm))
        for _ in range(max(1, min(repeats, 5))):
            for key, algorithm in (("bare", bare), ("wrapped", wrapped)):
                train[key].append(_train_steps_per_second(algorithm))
        updates = wrapped.callbacks
        driver = updates[0] if isinstance(updates, list) else updates
        curriculum_updates = driver.updates
        bare.stop()
        wrapped.stop()
    finally:
        ray.shutdown()
    bare_s, wrapped_s = statistics.median(sample["bare"]), statistics.median(sample["wrapped"])
    return {
        "rllib_sample_seconds_per_step": bare_s,
        "rllib_wrapped_sample_seconds_per_step": wrapped_s,
        "rllib_sample_overhead": (wrapped_s - bare_s) / bare_s,
        "target_rllib_sample_overhead": 0.10,
        "rllib_train_steps_per_second": statistics.median(train["bare"]),
        "rllib_curriculum_train_steps_per_second": statistics.median(train["wrapped"]),
        "rllib_train_ratio": statistics.median(train["wrapped"]) / statistics.median(train["bare"]),
        "curriculum_updates": curriculum_updates,
    }


if __name__ == "__main__":
    print(json.dumps(run(), indent=2))
