"""The training loop drives any StartGenerator through the same seam as the PM curricula."""

from __future__ import annotations

import csv
from dataclasses import dataclass

import numpy as np
import pytest

from startcurriculum.baselines import BASELINES, StartGenerator
from startcurriculum.experiments.components import build_context, make_env
from startcurriculum.experiments.config import TrainConfig
from startcurriculum.experiments.train import train
from startcurriculum.rl.config import TRPOConfig

OBSERVED: list[int] = []


@dataclass
class NoSettings:
    pass


class CornerStarts:
    """A toy baseline: starts in the bottom-left cell, pretends to walk 7 steps per update."""

    def __init__(self, settings, context):
        self.space, self.updates, self.extra_steps = context.space, 0, 0
        self.update_every, self.seen = context.update_every, 0
        self.walk_env = context.make_env()

    def begin(self):
        pass

    def sample(self, n, rng):
        return np.repeat(self.space.cell_center(np.array([1]))[None, 0], n, axis=0)

    def observe(self, batch):
        assert np.all(batch.starts == self.space.cell_center(np.array([1])))
        OBSERVED.append(batch.num_episodes)
        self.seen += 1
        if self.seen % self.update_every:
            return False
        self.updates += 1
        self.extra_steps += 7
        return True

    def stats(self):
        return {"toy_updates": self.updates}

    def state_dict(self):
        return {"seen": self.seen, "updates": self.updates, "extra": self.extra_steps}

    def load_state_dict(self, state):
        self.seen, self.updates, self.extra_steps = state["seen"], state["updates"], state["extra"]


@pytest.fixture
def toy_baseline():
    BASELINES.register("toy", NoSettings)(CornerStarts)
    yield
    BASELINES.remove("toy")


def test_a_baseline_trains_through_the_seam(tmp_path, toy_baseline):
    layout = tmp_path / "maze.txt"
    layout.write_text("....\n...G\n")
    config = TrainConfig(
        curriculum="toy", iterations=10, task_options={"layout": str(layout)},
        trpo=TRPOConfig(batch_size=100),
    )  # fmt: skip
    train(config, tmp_path / "run")
    with (tmp_path / "run" / "metrics.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [r["iteration"] for r in rows] == ["5", "10"]
    assert [r["curriculum_steps"] for r in rows] == ["7", "14"]
    assert [r["toy_updates"] for r in rows] == ["1", "2"]
    extra = [int(r["extra_steps"]) - int(r["eval_steps"]) - int(r["truth_steps"]) for r in rows]
    assert extra == [7, 14]
    snapshot = np.load(tmp_path / "run" / "maps" / "iter_000010.npz")
    assert snapshot["probabilities"][0, 1] == 1.0  # every start in cell (0, 1)
    context = build_context(config.validate(), make_env(config).start_space)
    assert isinstance(CornerStarts(NoSettings(), context), StartGenerator)


class SelfPlayToy(CornerStarts):
    """Every second iteration hands the learner a batch of its own (one-step episodes)."""

    def self_play(self, iteration, policy, rng):
        if iteration % 2:
            return None
        from startcurriculum.rl import run_episodes

        env = self.walk_env
        starts = self.space.cell_center(np.full(120, 1))
        return run_episodes(env, policy, starts, rng, record_obs=True)


def test_a_self_play_hook_can_supply_the_learners_batch(tmp_path):
    BASELINES.register("toy-self-play", NoSettings)(SelfPlayToy)
    OBSERVED.clear()
    try:
        layout = tmp_path / "maze.txt"
        layout.write_text("....\n...G\n")
        config = TrainConfig(
            curriculum="toy-self-play", iterations=4, update_every=2,
            task_options={"layout": str(layout), "horizon": 5}, trpo=TRPOConfig(batch_size=100),
        )  # fmt: skip
        train(config, tmp_path / "run")
        with (tmp_path / "run" / "metrics.csv").open() as handle:
            rows = list(csv.DictReader(handle))
        # the hook's batches (iterations 0 and 2) have exactly 120 episodes of ≤ 5 steps;
        # the collected ones (≥ 100 steps of ≤ 5-step episodes) between 20 and 100
        assert [r["iteration"] for r in rows] == ["2", "4"]
        assert OBSERVED[0] == OBSERVED[2] == 120
        assert 20 <= OBSERVED[1] <= 100 and 20 <= OBSERVED[3] <= 100
        assert int(rows[-1]["env_steps"]) > 0
    finally:
        BASELINES.remove("toy-self-play")


def test_the_built_in_learner_hands_its_advantages_to_the_generator(tmp_path, toy_baseline):
    """The batch a generator observes carries TRPO's GAE of every state (PLR scores by it)."""
    seen: list[np.ndarray] = []
    original = CornerStarts.observe

    def observe(self, batch):
        assert batch.advantages is not None and batch.advantages.shape == (batch.num_steps,)
        seen.append(batch.advantages)
        return original(self, batch)

    layout = tmp_path / "maze.txt"
    layout.write_text("....\n...G\n")
    config = TrainConfig(
        curriculum="toy", iterations=3, task_options={"layout": str(layout)},
        trpo=TRPOConfig(batch_size=100),
    )  # fmt: skip
    CornerStarts.observe = observe
    try:
        train(config, tmp_path / "run")
    finally:
        CornerStarts.observe = original
    assert len(seen) == 3 and all(np.isfinite(a).all() and np.any(a != 0) for a in seen)


@pytest.mark.parametrize("task", ["maze-discrete", "maze-continuous"])
@pytest.mark.parametrize(
    ("name", "flags", "columns"),
    [
        ("alp-gmm", ["--alp-gmm-fit-window", "100", "--alp-gmm-outcome", "competence"],
         {"alp_components", "alp_mean", "alp_fallbacks", "alp_fits"}),
        ("demo-reverse", ["--demo-reverse-window", "4"], {"demo_back", "demo_success"}),
        ("plr", ["--plr-score", "l1-value-loss"],
         {"plr_buffer", "plr_mean_score", "plr_replayed"}),
        ("vds", ["--vds-ensemble", "2"], {"vds_disagreement"}),
    ],
)  # fmt: skip
def test_the_newer_generators_train_from_the_command_line(tmp_path, task, name, flags, columns):
    from startcurriculum.cli import main

    out = tmp_path / "run"
    argv = ["train", "--task", task, "--curriculum", name, "--iterations", "6",
            "--batch-size", "200", *flags, "--out", str(out)]  # fmt: skip
    if task == "maze-discrete":
        layout = tmp_path / "maze.txt"
        layout.write_text("......\n.##...\n....#G\n")
        argv += ["--layout", str(layout)]
    assert main(argv) == 0
    lines = (out / "metrics.csv").read_text().splitlines()
    last = dict(zip(lines[0].split(","), lines[-1].split(","), strict=True))
    assert columns <= set(last) and (out / "done.json").exists()
    if name == "plr":  # TRPO's advantages scored the buffer's starts
        assert float(last["plr_buffer"]) > 0 and float(last["plr_mean_score"]) > 0
