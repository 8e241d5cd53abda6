"""Whose episodes fill the learner's batch? A uniform share ε is a share of *episodes*, but
TRPO's batch is a number of *steps*, and an episode that fails runs to the horizon while one
that succeeds stops at the goal. This measures, from a run's final checkpoint, how much of the
batch each half of a mixed start distribution takes.

    .venv/bin/python results/batch_share.py results/benchmark-point/*/seed_*

Per run: the final policy's episode length and success from every free cell of the start
space's grid (``--rollouts`` episodes each, default 4), weighted by the curriculum's last
distribution split into its parts — the selector's p_sel and the uniform u, where the stored
distribution is p = (1 − ε) · p_sel + ε · u — gives the mean episode length of each part and
the share of the batch's steps that comes from the uniform part; and the frontier — the free
cells the final policy succeeds from with a probability strictly inside (0.1, 0.9) — with the
share of the selector's starts and of the batch's steps that start there; and how the PM
model's Ĵ (the map the selector last read) reads the cells the policy solves (success ≥ 0.9),
with its mean absolute difference from the measured success over the free cells. ε = 0 (the
paper's SG) and UST are the two ends. The frontier is a threshold on ``--rollouts`` episodes a
cell, so with few of them a cell of true success 0.95 lands on it now and then. Needs each
run's ``checkpoint.pt`` (written by training, not committed but for unfinished campaign runs).
Prints one markdown table.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from startcurriculum.curriculum import ADAPTIVE
from startcurriculum.experiments.components import make_env
from startcurriculum.experiments.config import TrainConfig
from startcurriculum.experiments.rundir import RunDirectory
from startcurriculum.report import method_label
from startcurriculum.rl import make_policy, run_episodes

#: a cell is on the frontier when the final policy's success from it lies strictly inside
FRONTIER = (0.1, 0.9)


def measure(path: Path, rollouts: int) -> str:
    import torch

    config = TrainConfig.load(path / "config.json")
    loaded = RunDirectory(path).load_checkpoint(purpose="measure")
    if loaded is None:
        raise SystemExit(f"{path}: no checkpoint.pt (train the run first)")
    state = loaded.state
    env = make_env(config)
    grid = env.start_space.cells
    if grid is None:
        raise SystemExit(f"{path}: its start space has no cells to measure over")
    policy = make_policy(env, hidden=config.trpo.hidden)
    policy.load_state_dict(state["policy"])

    curriculum = state["curriculum"]
    if config.baseline or curriculum.get("candidates") is not None:
        raise SystemExit(
            f"{path}: a baseline or a network PM model's distribution over proposals; this "
            "measures a selector's distribution over the grid's cells (a map PM model)"
        )
    free = np.flatnonzero(grid.free.ravel())
    uniform = np.zeros(grid.n_cells)
    uniform[free] = 1.0 / free.size
    values = np.asarray(curriculum["values"], dtype=float).ravel()
    if config.curriculum == "ust":
        share = 1.0
    elif config.uniform_share == ADAPTIVE:  # the ε of the last update: the map's mean Ĵ
        share = float(values[free].mean())
    else:
        share = float(config.uniform_share)
    mixed = np.asarray(curriculum["probabilities"], dtype=float).ravel()
    mixed = mixed / mixed.sum()
    if share < 1.0:
        selector = np.clip((mixed - share * uniform) / (1.0 - share), 0.0, None)
        selector /= selector.sum()
    else:
        selector = uniform

    rng = np.random.default_rng(0)
    cells = np.repeat(free, rollouts)
    with torch.no_grad():
        episodes = run_episodes(env, policy, grid.sample_in_cells(cells, rng), rng)
    length = np.zeros(grid.n_cells)
    success = np.zeros(grid.n_cells)
    length[free] = np.bincount(cells, episodes.lengths, grid.n_cells)[free] / rollouts
    success[free] = (
        np.bincount(cells, episodes.success.astype(float), grid.n_cells)[free] / rollouts
    )

    sel_length, uni_length = float(selector @ length), float(uniform @ length)
    uni_steps = share * uni_length
    step_share = uni_steps / (uni_steps + (1.0 - share) * sel_length)
    frontier = (success > FRONTIER[0]) & (success < FRONTIER[1])
    frontier_steps = float(mixed[frontier] @ length[frontier]) / float(mixed @ length)
    solved = free[success[free] >= FRONTIER[1]]
    read_solved = float(values[solved].mean()) if solved.size else float("nan")
    error = float(np.abs(values[free] - success[free]).mean())
    return (
        f"| {method_label(config.to_dict())} | {config.seed} | {state['iteration']} "
        f"| {share:.2f} | {selector @ success:.2f} | {sel_length:.0f} "
        f"| {uniform @ success:.2f} | {uni_length:.0f} | {step_share:.2f} "
        f"| {frontier[free].mean():.2f} | {selector[frontier].sum():.2f} | {frontier_steps:.2f} "
        f"| {solved.size / free.size:.2f} | {read_solved:.2f} | {error:.2f} |"
    )


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run directories")
    parser.add_argument("--rollouts", type=int, default=4, help="episodes from each free cell")
    args = parser.parse_args(argv)
    if args.rollouts < 1:
        parser.error(f"--rollouts must be at least 1, got {args.rollouts}")
    import torch

    torch.set_num_threads(1)
    print(
        "| method | seed | iteration | ε (episodes) | selector's starts: success | "
        "their mean length | uniform starts: success | their mean length "
        "| uniform share of the batch's steps | frontier cells | selector's starts there "
        "| batch's steps from there | solved cells (≥ 0.9) | Ĵ there | mean abs. Ĵ − success |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for run in args.runs:
        print(measure(run, args.rollouts), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
