"""A curriculum on environments and learners that are not ours: the Gymnasium wrapper under
vector envs with autoreset (one process and four), Stable-Baselines3's callback, and the
FrozenLake example."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from startcurriculum import (
    GridStartSpace,
    PerformanceMap,
    SpatialGradient,
    StartCurriculum,
    StartDistribution,
    UserError,
)
from startcurriculum.envs.grid.gym_envs import DiscreteMazeEnv
from startcurriculum.integrations import CurriculumWrapper, EpisodeCollector

LAYOUT = "....\n.#..\n...G\n"
ROOT = Path(__file__).resolve().parents[1]


def _maze(tmp_path: Path) -> Path:
    path = tmp_path / "maze.txt"
    path.write_text(LAYOUT)
    return path


def _factory(layout: Path, horizon: int = 6):
    def make() -> gym.Env:
        env = DiscreteMazeEnv(layout=str(layout), horizon=horizon)
        return CurriculumWrapper(env, env.start_space)

    return make


def test_the_wrapper_starts_from_the_distribution_and_returns_each_episode(tmp_path):
    make = _factory(_maze(tmp_path))
    env = make()
    space = env.start_space
    # every start in cell (0, 2), the top-left corner
    p = np.zeros(space.n_cells)
    p[space.cell_index(np.array([[0.0, 2.0]]))[0]] = 1.0
    env.set_start_distribution(StartDistribution("cells", p))
    obs, _ = env.reset(seed=0)
    assert obs[:2].tolist() == [0.0, 2.0]
    episode = None
    for action in [1, 1, 1, 2, 2]:  # right ×3 to (3, 2), down ×2 to the goal (3, 0)
        obs, reward, terminated, truncated, info = env.step(action)
        episode = info.get("curriculum_episode", episode)
    assert terminated and reward == 1.0
    np.testing.assert_array_equal(
        episode.states, [[0, 2], [1, 2], [2, 2], [3, 2], [3, 1]]
    )  # s_0 … s_{T-1}, not the goal
    assert episode.success and episode.number == 0
    with pytest.raises(UserError, match="StartDistribution"):
        env.set_start_distribution({"cells": p})


def test_under_gymnasium_autoreset_every_episode_reaches_the_collector_once(tmp_path):
    envs = gym.vector.SyncVectorEnv([_factory(_maze(tmp_path)) for _ in range(3)])
    for index, env in enumerate(envs.envs):
        env.set_source(index)
    space = envs.envs[0].start_space
    collector = EpisodeCollector(space)
    curriculum = StartCurriculum(space, PerformanceMap(space), SpatialGradient(), update_every=2)
    rng = np.random.default_rng(0)
    envs.reset(seed=1)
    for step in range(120):
        _, _, _, _, infos = envs.step(rng.integers(4, size=3))
        collector.add_infos(infos)
        if step % 30 == 29 and curriculum.observe(collector.batch()):
            envs.call("set_start_distribution", curriculum.distribution())
    assert curriculum.updates >= 1
    for index, env in enumerate(envs.envs):
        assert collector.received[index] == list(range(env.finished))
    assert sum(env.finished for env in envs.envs) > 20


@pytest.mark.slow
def test_four_processes_give_the_curriculum_every_episode_exactly_once(tmp_path):
    make = _factory(_maze(tmp_path))
    envs = gym.vector.AsyncVectorEnv([make for _ in range(4)])
    try:
        envs.reset(seed=0)
        space = GridStartSpace(
            free=np.array([[1, 1, 1], [1, 1, 0], [1, 1, 1], [1, 1, 1]], bool), goal=(3, 0)
        )
        collector = EpisodeCollector(space)
        rng = np.random.default_rng(0)
        for _ in range(200):
            _, _, _, _, infos = envs.step(rng.integers(4, size=4))
            collector.add_infos(infos)
        finished = envs.get_attr("finished")
        sources = envs.get_attr("source")
    finally:
        envs.close()
    # four sub-envs, four names; each one's episodes 0 .. finished-1 arrived once, in order
    assert len(set(sources)) == 4 and sorted(collector.received) == sorted(sources)
    for source, count in zip(sources, finished, strict=True):
        assert collector.received[source] == list(range(count))
    assert sum(finished) > 50
    batch = collector.batch()
    assert batch.num_episodes == sum(finished)


def test_misconfigured_wrappers_fail_with_one_clear_line(tmp_path):
    layout = _maze(tmp_path)
    with pytest.raises(UserError, match="set_start must be 'options' or a callable"):
        CurriculumWrapper(DiscreteMazeEnv(layout=str(layout)), None, set_start="qpos")
    wrong = CurriculumWrapper(
        DiscreteMazeEnv(layout=str(layout)),
        GridStartSpace(free=np.ones((4, 3), bool), goal=(3, 0)),
        to_start=lambda env, obs: obs[:3],
    )
    with pytest.raises(UserError, match="3 coordinates; the start space has 2"):
        wrong.reset(seed=0)
    frozen = gym.make("FrozenLake-v1", map_name="4x4", is_slippery=False)
    space = GridStartSpace(free=np.ones((4, 4), bool), goal=(3, 3))
    with pytest.raises(UserError, match="not a startcurriculum task: pass to_start"):
        CurriculumWrapper(frozen, space).reset(seed=0)
    silent = CurriculumWrapper(
        frozen, space, set_start=lambda env, s: 0, to_start=lambda env, obs: np.zeros(2)
    )
    silent.reset(seed=0)
    with pytest.raises(UserError, match=r"without info\['is_success'\]"):
        for _ in range(100):
            silent.step(0)


@pytest.mark.parametrize(
    ("vec", "learner"), [("dummy", "ppo"), ("subproc", "ppo"), ("dummy", "trpo")]
)
def test_sb3_learners_drive_the_curriculum(tmp_path, vec, learner):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from startcurriculum.integrations.sb3 import CurriculumCallback

    make = _factory(_maze(tmp_path), horizon=8)
    space = make().start_space
    curriculum = StartCurriculum(space, PerformanceMap(space), SpatialGradient(), update_every=2)
    cls = DummyVecEnv if vec == "dummy" else SubprocVecEnv
    envs = make_vec_env(make, n_envs=2 if vec == "dummy" else 4, seed=0, vec_env_cls=cls)
    try:
        if learner == "ppo":
            model = PPO("MlpPolicy", envs, n_steps=64, batch_size=64, n_epochs=1, seed=0)
        else:
            trpo = pytest.importorskip("sb3_contrib").TRPO
            model = trpo("MlpPolicy", envs, n_steps=64, batch_size=64, seed=0)
        model.set_logger(configure(str(tmp_path / "log"), ["csv"]))
        callback = CurriculumCallback(curriculum)
        model.learn(total_timesteps=64 * envs.num_envs * 6, callback=callback)
        finished = envs.get_attr("finished")
    finally:
        envs.close()
    assert curriculum.updates == 3 and callback.updates == 3
    received = callback.collector.received
    assert sorted(received) == list(range(envs.num_envs))
    for index, count in enumerate(finished):
        # every finished episode arrived once (those of the last, unfinished rollout pending)
        assert received[index] == list(range(count))
    # the curriculum's statistics went through SB3's logger (TensorBoard reads the same)
    header = (tmp_path / "log" / "progress.csv").read_text().splitlines()[0].split(",")
    assert {"curriculum/start_entropy", "curriculum/pm_coverage", "curriculum/updates"} <= set(
        header
    )


def test_the_callback_refuses_unwrapped_envs(tmp_path):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from startcurriculum.integrations.sb3 import CurriculumCallback

    layout = _maze(tmp_path)
    envs = make_vec_env(lambda: DiscreteMazeEnv(layout=str(layout)), n_envs=2)
    space = DiscreteMazeEnv(layout=str(layout)).start_space
    curriculum = StartCurriculum(space, PerformanceMap(space), SpatialGradient())
    model = PPO("MlpPolicy", envs, n_steps=32, batch_size=32)
    with pytest.raises(UserError, match="not wrapped in CurriculumWrapper"):
        model.learn(total_timesteps=64, callback=CurriculumCallback(curriculum))


@pytest.mark.slow
def test_the_frozen_lake_example_runs():
    pytest.importorskip("stable_baselines3")
    result = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "frozen_lake.py"), "--steps", "3000"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert "curriculum updates" in result.stdout


@pytest.mark.slow
def test_the_cleanrl_style_example_runs():
    result = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "cleanrl_ppo.py"), "--steps", "4096"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert "curriculum updates" in result.stdout


def test_wrapped_envs_pass_gymnasiums_and_sb3s_env_checkers(tmp_path):
    from gymnasium.utils.env_checker import check_env

    from startcurriculum.envs.grid.gym_envs import ContinuousMazeEnv

    for inner in (DiscreteMazeEnv(layout=str(_maze(tmp_path))), ContinuousMazeEnv(horizon=20)):
        env = CurriculumWrapper(inner, inner.start_space)
        space = env.start_space
        # starts spread over every free cell: a seeded reset must still pick the same one
        free = np.zeros(space.n_cells)
        free[space.free_cells] = 1.0 / space.free_cells.size
        env.set_start_distribution(StartDistribution("cells", free))
        first = [env.reset(seed=123)[0] for _ in range(3)]
        assert all(np.array_equal(first[0], obs) for obs in first)
        unseeded = [env.reset()[0] for _ in range(8)]  # the stream goes on without a seed
        assert len({tuple(np.round(obs, 6)) for obs in unseeded}) > 1
        check_env(env, skip_render_check=True)
        sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
        sb3_checker.check_env(env, warn=False)


def _ppo_with(tmp_path, make_generator, rollouts: int):
    """SB3 PPO on 2 wrapped sub-envs for ``rollouts`` rollouts of 64 steps each, the
    generator ``make_generator(space)`` driving the starts; returns it and the sub-envs'
    last start distributions."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from startcurriculum.integrations.sb3 import CurriculumCallback

    make = _factory(_maze(tmp_path), horizon=8)
    generator = make_generator(make().start_space)
    envs = make_vec_env(make, n_envs=2, seed=0)
    try:
        model = PPO("MlpPolicy", envs, n_steps=64, batch_size=64, n_epochs=1, seed=0)
        model.learn(total_timesteps=64 * 2 * rollouts, callback=CurriculumCallback(generator))
        distributions = envs.get_attr("distribution")
    finally:
        envs.close()
    return generator, distributions


@pytest.mark.parametrize("name", ["learnability", "sg-graph"])
def test_the_newer_selectors_drive_a_curriculum_through_sb3(tmp_path, name):
    from startcurriculum.selection import make_selector

    curriculum, _ = _ppo_with(
        tmp_path,
        lambda space: StartCurriculum(
            space, PerformanceMap(space), make_selector(name), update_every=1
        ),
        4,
    )
    assert curriculum.updates == 4
    p = curriculum.probabilities
    assert np.isclose(p.sum(), 1.0) and np.all(p[~curriculum.space.free] == 0)


def test_alp_gmm_drives_its_starts_through_sb3(tmp_path):
    from startcurriculum.baselines import AlpGmm

    generator, distributions = _ppo_with(
        tmp_path,
        lambda space: AlpGmm(space, update_every=1, fit_window=50, rng=np.random.default_rng(0)),
        4,
    )
    assert generator.updates >= 3 and generator.mixture is not None  # fitted from SB3's episodes
    assert generator.window.shape[0] == 50
    # the sub-envs draw from the starts the generator sampled after its last fit
    for distribution in distributions:
        assert distribution.kind == "states"
        assert generator.space.is_feasible(distribution.states).all()


def test_demo_reverse_moves_its_window_through_sb3(tmp_path):
    from startcurriculum.baselines import DemoReverse

    # a window of the goal's neighbour and the goal: short episodes, success at once
    generator, _ = _ppo_with(
        tmp_path, lambda space: DemoReverse(space, update_every=1, window=2, threshold=0.3), 4
    )
    assert generator.updates == 4
    assert generator.far < generator.demo.shape[0] - 2  # it moved back from the goal


def test_plr_scores_its_starts_through_sb3_without_the_learners_values(tmp_path):
    from startcurriculum.baselines import PrioritizedReplay

    generator, _ = _ppo_with(
        tmp_path, lambda space: PrioritizedReplay(space, update_every=1, buffer_size=6), 4
    )
    assert generator.updates == 4 and generator.scores.size == 6  # the buffer filled
    assert np.isclose(generator.probabilities.sum(), 1.0)


def test_vds_samples_by_its_ensemble_through_sb3(tmp_path):
    from startcurriculum.baselines import ValueDisagreement

    generator, _ = _ppo_with(
        tmp_path,
        lambda space: ValueDisagreement(space, update_every=1, ensemble=2, fit_steps=3),
        3,
    )
    assert generator.updates == 3
    assert generator.probabilities.size == int(generator.space.free.sum())
    assert np.isclose(generator.probabilities.sum(), 1.0)
