"""How peaked is each run's start distribution, and how well does TRPO's critic, probed at zero
velocity (the paper's SG PMN), track the policy's real goal-reaching probability?

    .venv/bin/python results/diagnose_sg.py results/fig3/*/seed_*

Reads each run's final ``checkpoint.pt`` (written by training, not committed: run the sweep
first). Per run: the curriculum's last start distribution over its choices (the 475 free cells
for a PMM, the 100 proposals for a PMN) — its entropy against the uniform one's and the share
of starts its top 10 % of choices receive — and, from 10 rollouts of the final policy out of
every free cell, the success per cell against the critic at (cell, v = 0): their means, their
correlation and the mean absolute difference; and the frontier — the share of free cells whose
success lies in (0.1, 0.9) — against the share of the curriculum's starts that land there.
Prints one markdown table.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import torch

from startcurriculum.envs import ContinuousMaze
from startcurriculum.report import method_label
from startcurriculum.rl import ValueFunction, make_policy, run_episodes

ROLLOUTS_PER_CELL = 10
#: a cell is on the frontier when the final policy's success from it lies strictly inside
FRONTIER = (0.1, 0.9)


def entropy(p: np.ndarray) -> float:
    p = p[p > 0] / p[p > 0].sum()
    return float(-(p * np.log(p)).sum())


def diagnose(run: Path) -> str:
    config = json.loads((run / "config.json").read_text())
    env = ContinuousMaze(asymmetric=bool(config.get("asymmetric", False)))
    space = env.start_space
    state = torch.load(run / "checkpoint.pt", weights_only=False)
    curriculum = state["curriculum"]
    p = np.asarray(curriculum["probabilities"], dtype=float).ravel()
    p = p / p.sum()
    if p.size == space.free.size:  # a map over all cells: keep the free ones
        p = p[space.free_cells]
        start_cells = np.arange(space.free_cells.size)
    else:  # over proposals: the free cell each proposal lies in
        candidates = np.asarray(curriculum["candidates"], dtype=float)
        start_cells = np.searchsorted(space.free_cells, space.cell_index(candidates))
    top = np.sort(p)[::-1][: max(1, p.size // 10)].sum()

    policy = make_policy(env)
    policy.load_state_dict(state["policy"])
    critic = ValueFunction(env.observation_dim)
    critic.load_state_dict(state["value_fn"])
    rng = np.random.default_rng(0)
    cells = np.repeat(np.arange(space.free_cells.size), ROLLOUTS_PER_CELL)
    starts = space.sample_in_cells(space.free_cells[cells], rng)
    episodes = run_episodes(env, policy, starts, rng)
    success = np.bincount(cells, weights=episodes.success.astype(float)) / ROLLOUTS_PER_CELL
    with torch.no_grad():
        obs = torch.as_tensor(env.observe(starts[::ROLLOUTS_PER_CELL]), dtype=torch.float32)
        value = critic(obs).numpy().astype(float)
    corr = np.corrcoef(value, success)[0, 1]
    frontier = (success > FRONTIER[0]) & (success < FRONTIER[1])
    on_frontier = float(p[frontier[start_cells]].sum())
    return (
        f"| {method_label(config)} | {config['seed']} | {state['iteration']} | {p.size} "
        f"| {entropy(p):.2f} / {np.log(p.size):.2f} | {top:.2f} | {success.mean():.2f} "
        f"| {value.mean():.2f} | {corr:.2f} | {np.abs(value - success).mean():.2f} "
        f"| {frontier.mean():.2f} | {on_frontier:.2f} |"
    )


def main(paths: list[str]) -> int:
    if not paths:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    torch.set_num_threads(1)
    print(
        "| method | seed | iteration | choices | entropy / uniform | top-10 % share "
        "| success | critic at v=0 | correlation | mean abs. difference "
        "| frontier cells | starts on the frontier |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for path in paths:
        run = Path(path)
        if not (run / "checkpoint.pt").exists():
            print(f"skipped {run}: no checkpoint.pt", file=sys.stderr)
            continue
        print(diagnose(run))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
