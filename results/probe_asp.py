"""Where ASP's Alice stops, and what Bob does there: a probe of trained fig6a ASP runs.

For each run given, loads its newest intact checkpoint (Alice, Bob and Bob's critic), plays
``--episodes`` self-play episodes with both agents as they stand (Alice's actions sampled as in
training, Bob's too), and then runs Bob from the same end states as ordinary task episodes
(horizon T, velocity 0). It prints, as a markdown table per run:

- Alice's moves t_A (median), the share of her episodes that chose STOP;
- where her end states lie: the straight-line distance from the goal (median) and the cells
  holding most of them;
- Bob's success on those tasks, in self-play (his budget) and as task episodes;
- Bob's mean action (the Gaussian's mean, no noise) at a few positions around the goal.

Nothing in the run directories is changed. The checkpoints are needed (git does not keep
them), so this runs only on the machine that trained the runs::

    python results/probe_asp.py results/fig6a/asp/seed_0 results/fig6a/asp/seed_1
"""

from __future__ import annotations

import argparse
import tempfile

import numpy as np
import torch

from startcurriculum.experiments.config import TrainConfig
from startcurriculum.experiments.rundir import RunDirectory
from startcurriculum.experiments.train import Trainer
from startcurriculum.rl import run_episodes


def _point(values: np.ndarray) -> str:
    return "(" + ", ".join(f"{float(v):g}" for v in np.round(values, 2)) + ")"


def probe(run_dir: str, episodes: int, seed: int, positions: np.ndarray) -> None:
    run = RunDirectory(run_dir)
    config = TrainConfig.load(run.config_path)
    checkpoint = run.load_checkpoint(purpose="probe")
    if checkpoint is None:
        raise SystemExit(f"{run_dir} has no checkpoint; git does not keep them")
    # A throwaway directory: building a Trainer writes nothing into the probed run.
    trainer = Trainer(config, RunDirectory(tempfile.mkdtemp()))
    trainer.load_state_dict(checkpoint.state)
    torch.set_num_threads(1)
    space, generator = trainer.space, trainer.curriculum
    played = generator.play(trainer.policy, episodes, np.random.default_rng([seed, 0]))
    ends = played.end_states
    task = run_episodes(trainer.eval_env, trainer.policy, ends, np.random.default_rng([seed, 1]))
    goal = np.asarray(space.goal_state, dtype=float)
    cells, counts = np.unique(space.cells.cell_coords(ends), axis=0, return_counts=True)
    order = np.argsort(-counts)[:3]
    print(f"\n### {run_dir}, iteration {checkpoint.state['iteration']}\n")
    print("| what | value |\n|---|---|")
    print(f"| Alice's moves t_A, median | {np.median(played.alice_steps):.0f} |")
    print(f"| her episodes ending in STOP | {played.stopped.mean():.2f} |")
    print(
        f"| end state's distance from the goal {_point(goal)}, median | "
        f"{np.median(np.linalg.norm(ends - goal, axis=1)):.2f} |"
    )
    origin = np.asarray(space.cells.origin, dtype=float)
    size = np.asarray(space.cells.cell_size, dtype=float)
    held = ", ".join(
        f"{_point(origin + (c - 0.5) * size)}–{_point(origin + (c + 0.5) * size)}: "
        f"{n / len(ends):.2f}"
        for c, n in zip(cells[order], counts[order], strict=True)
    )
    print(f"| cells holding most end states (corners, share) | {held} |")
    print(f"| end states outside the feasible starts | {1 - space.is_feasible(ends).mean():.2f} |")
    solved = np.asarray(played.bob.success, dtype=bool).mean()
    print(f"| Bob solves them in self-play (his budget) | {solved:.2f} |")
    print(f"| Bob solves them as task episodes (T) | {np.asarray(task.success).mean():.2f} |")
    means = trainer.policy.mean_action(trainer.eval_env.reset(positions))
    for position, mean in zip(positions, means, strict=True):
        print(f"| Bob's mean action at {_point(position)} | {_point(mean)} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", help="ASP run directories (with their checkpoints)")
    parser.add_argument("--episodes", type=int, default=300, help="self-play episodes per run")
    parser.add_argument("--seed", type=int, default=0, help="draws of the probe's episodes")
    parser.add_argument(
        "--at",
        type=float,
        nargs=2,
        action="append",
        metavar=("X", "Y"),
        help="positions at which to print Bob's mean action (repeatable); default: the goal, "
        "0.45 behind it along x, along y and along both, and 0.5 / 1.0 before it in the "
        "corridor",
    )
    args = parser.parse_args()
    default = [[10.0, 10.0], [10.45, 10.0], [10.0, 10.45], [10.45, 10.45], [9.5, 10.0], [9.0, 10.0]]
    positions = np.asarray(args.at if args.at else default, dtype=float)
    for run in args.runs:
        probe(run, args.episodes, args.seed, positions)


if __name__ == "__main__":
    main()
