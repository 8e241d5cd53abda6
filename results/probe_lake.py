"""The policy's move probabilities at chosen cells of a discrete-maze run, from its checkpoint.

    .venv/bin/python results/probe_lake.py RUN [RUN ...] --cells 0,10 1,10 ...

For each run (its ``checkpoint.pt`` must be on this machine: git keeps no checkpoints), the
softmax of the policy's logits at each cell, one row per run: P(up), P(right), P(down),
P(left) in the maze's action order (``ACTION_MOVES``: +y, +x, −y, −x). docs/benchmark.md uses
it on the 12 × 12 lake, where SG PMM's frontier stalls.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np
import torch

from startcurriculum.experiments.checkpoint import loads
from startcurriculum.experiments.config import TrainConfig
from startcurriculum.experiments.rundir import RunDirectory
from startcurriculum.experiments.train import Trainer

MOVES = ("up", "right", "down", "left")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path, nargs="+")
    parser.add_argument("--cells", nargs="+", required=True, help="x,y of each cell")
    args = parser.parse_args()
    cells = np.array([[float(v) for v in cell.split(",")] for cell in args.cells])
    print("| run | " + " | ".join(f"({int(x)}, {int(y)})" for x, y in cells) + " |")
    print("|---|" + "---|" * len(cells))
    for run in args.runs:
        config = TrainConfig.from_dict(json.loads((run / "config.json").read_text()))
        scratch = RunDirectory(Path(tempfile.mkdtemp()) / "run")
        scratch.path.mkdir(parents=True)
        trainer = Trainer(config, scratch)
        trainer.load_state_dict(loads((run / "checkpoint.pt").read_bytes()))
        obs = np.asarray(trainer.env.observe(cells), dtype=np.float32)
        with torch.no_grad():
            logits = trainer.policy.distribution(torch.from_numpy(obs))[0]
            probabilities = torch.softmax(logits, dim=-1).numpy()
        row = [
            " ".join(f"{name} {p:.3f}" for name, p in zip(MOVES, cell, strict=True))
            for cell in probabilities
        ]
        print(f"| {run} | " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
