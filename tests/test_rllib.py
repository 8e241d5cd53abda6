"""RLlib (new API stack) drives a curriculum: episodes from 2 EnvRunners reach the driver's
curriculum, and its start distribution goes back to them."""

from __future__ import annotations

import sys

import numpy as np
import pytest

pytest.importorskip("ray.rllib")


class PointRoom:
    """The README's room: a point that moves up to 0.5 per step, goal within 1 of (9, 1)."""

    GOAL = np.array([9.0, 1.0])

    @staticmethod
    def feasible(states: np.ndarray) -> np.ndarray:
        x, y = states[:, 0], states[:, 1]
        return ~((x > 4) & (x < 6) & (y < 7))


def make_env(config=None):
    import gymnasium as gym

    from startcurriculum.integrations import CurriculumWrapper

    class Point(gym.Env):
        observation_space = gym.spaces.Box(0.0, 10.0, (2,), np.float32)
        action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)

        def reset(self, *, seed=None, options=None):
            super().reset(seed=seed)
            self.pos = np.asarray(options["start"], np.float32)
            self.t = 0
            return self.pos.copy(), {}

        def step(self, action):
            moved = np.clip(self.pos + 0.5 * np.clip(action, -1, 1), 0, 10)
            if PointRoom.feasible(moved[None])[0]:
                self.pos = moved.astype(np.float32)
            self.t += 1
            success = bool(np.linalg.norm(self.pos - PointRoom.GOAL) < 1.0)
            return self.pos.copy(), float(success), success, self.t >= 30, {"is_success": success}

    return CurriculumWrapper(Point(), space(), to_start=lambda env, obs: np.asarray(obs, float))


def space():
    from startcurriculum import BoxStartSpace

    return BoxStartSpace([0, 0], [10, 10], PointRoom.feasible, cell_size=1.0, goal=PointRoom.GOAL)


@pytest.mark.slow
def test_rllib_ppo_on_two_env_runners_drives_the_curriculum():
    import ray
    from ray.rllib.algorithms.ppo import PPOConfig

    from startcurriculum import PerformanceMap, SpatialGradient, StartCurriculum
    from startcurriculum.integrations.rllib import curriculum_callback

    start_space = space()
    curriculum = StartCurriculum(
        start_space, PerformanceMap(start_space), SpatialGradient(), update_every=1
    )
    first = curriculum.distribution().probabilities.copy()
    from ray import cloudpickle
    from ray.tune.registry import register_env

    # the env is defined here, in a test module the EnvRunners cannot import: ship it by value
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        register_env("startcurriculum-point-room", make_env)
        config = (
            PPOConfig()
            .environment(env="startcurriculum-point-room")
            .env_runners(num_env_runners=2, num_envs_per_env_runner=2, rollout_fragment_length=60)
            .training(train_batch_size=240, minibatch_size=60, num_epochs=1)
            .callbacks(curriculum_callback(curriculum, seed=0))
            .debugging(seed=0)
        )
        algorithm = config.build_algo()
        results = [algorithm.train() for _ in range(3)]
        callbacks = algorithm.callbacks
        driver = callbacks[0] if isinstance(callbacks, list) else callbacks
        sources = set(driver.collector.received)
        algorithm.stop()
    finally:
        ray.shutdown()
    assert len(sources) == 4  # every sub-env of both EnvRunners sent its episodes
    assert curriculum.iteration == 3 and curriculum.updates == 3
    stats = results[-1]["curriculum"]
    assert stats["updates"] == 3 and stats["episodes"] > 0
    # the first starts were the cells around the goal's; SG has moved them since
    assert not np.allclose(curriculum.distribution().probabilities, first)
    assert curriculum.performance.values.max() > 0  # the PMM saw successes near the goal
