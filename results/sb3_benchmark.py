"""The start-curriculum benchmark's continuous tasks: SB3 PPO through the Gymnasium wrapper.

    .venv/bin/python results/sb3_benchmark.py run [--tasks T ...] [--methods M ...]
        [--seeds 4] [--steps 150000] [--workers 2] [--out results/sb3-benchmark]
    .venv/bin/python results/sb3_benchmark.py report [--out results/sb3-benchmark]

Small 2-D point tasks a user might bring (none of them used to choose any default):
``u-corridor`` (a U-shaped corridor, the goal at the end of one arm: the far arm is ~39 steps
away), ``wall-room`` (the README's room with a wall to go round) and ``open-room`` (an open
room, easy: uniform starts solve it quickly); and ``s-corridor``, added on 2026-12-24 as a
harder task of the same kind (two walls make a corridor that turns twice, the goal at the end
of its top arm: the far end of the bottom arm is ~33 steps away, a third of the horizon, but
the way there turns twice). The point moves up to 0.5 per step, succeeds within 1 of the goal,
and has 100 steps. Each run trains Stable-Baselines3's PPO (8 envs, ``n_steps`` 128: a
curriculum update per 1,024 steps) through :class:`CurriculumWrapper` with one of: ``ust``
(uniform starts through the same wrapper, no curriculum), ``sg-pmm`` (the paper's SG over a PMM
on 1 × 1 cells) and ``sg-pmm-u0.5`` (the same with half its starts uniform,
``uniform_share=0.5``; ``sg-pmm-uadaptive``: the share following the PMM's mean Ĵ,
``uniform_share="adaptive"``); or, asked for by ``--methods``, one of the methods since the
paper at its defaults (:data:`NEWER`: learnability and SG on a graph over the same PMM,
ALP-GMM, reverse along the shortest path from the farthest cell, PLR scored by the empirical
value loss the callback sees, VDS), each updated every rollout. Every 10,000 steps the policy
is evaluated (deterministic actions) from 200 fixed uniform starts; each run writes
``OUT/TASK/METHOD/seed_K.csv`` (steps, success) and, once finished, ``seed_K.done``. A run
without its ``.done`` starts over, so ``run`` resumes a stopped study.

``report`` writes ``OUT/summary.md``: per task and method the mean success at each
evaluation budget with a percentile-bootstrap bracket over seeds (a 95 % CI with 5 seeds or
more, else the seeds' range, marked †), and the budgets where UST first
reaches ≥ 0.9 and where it is still < 0.5.
"""

from __future__ import annotations

import argparse
import csv
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

EVAL_EVERY = 10_000
EVAL_STARTS = 200
#: method → (curriculum: None for uniform starts, else SG PMM's uniform share; the
#: curriculum's update_every in PPO rollouts; PPO's n_steps per env). The first three are the
#: benchmark's; the others measure the cadence (docs/benchmark.md, "Rollouts and updates"):
#: an update every 4 or 16 rollouts of 8 × 128 steps, and PPO's own default rollout of
#: 8 × 2048 = 16,384 steps with an update after each, UST beside it at the same n_steps.
METHOD_SETTINGS: dict[str, tuple[float | str | None, int, int]] = {
    "ust": (None, 1, 128),
    "sg-pmm": (0.0, 1, 128),
    "sg-pmm-u0.5": (0.5, 1, 128),
    # ε following the PMM's mean Ĵ at each update (``uniform_share="adaptive"``)
    "sg-pmm-uadaptive": ("adaptive", 1, 128),
    "sg-pmm-u0.5-every4": (0.5, 4, 128),
    "sg-pmm-u0.5-every16": (0.5, 16, 128),
    "ust-n2048": (None, 1, 2048),
    "sg-pmm-u0.5-n2048": (0.5, 1, 2048),
}
#: the start curricula since the paper (docs/methods.md) at their own defaults, through the same
#: wrapper and callback, updated every rollout of 8 × 128 steps as the benchmark's SG PMM is
NEWER = ("learnability", "sg-graph", "alp-gmm", "demo-reverse", "plr", "vds")
METHODS = (*METHOD_SETTINGS, *NEWER)
#: the methods ``run`` trains unless told (the benchmark's own)
DEFAULT_METHODS = ("ust", "sg-pmm", "sg-pmm-u0.5")
STEP = 0.5
HORIZON = 100
GOAL_RADIUS = 1.0


def _u_corridor(states: np.ndarray) -> np.ndarray:
    """[0, 10]² without the block 2 < x < 8, y > 2: a corridor down, across and up."""
    x, y = states[:, 0], states[:, 1]
    return ~((x > 2) & (x < 8) & (y > 2))


def _wall_room(states: np.ndarray) -> np.ndarray:
    """[0, 10]² without the wall 4 < x < 6, y < 7 (the README's room)."""
    x, y = states[:, 0], states[:, 1]
    return ~((x > 4) & (x < 6) & (y < 7))


def _s_corridor(states: np.ndarray) -> np.ndarray:
    """[0, 10]² without two walls, 3 < y < 4 for x < 7 and 6 < y < 7 for x > 3: a corridor
    that turns twice (right along the bottom, left through the middle, right along the top)."""
    x, y = states[:, 0], states[:, 1]
    return ~(((y > 3) & (y < 4) & (x < 7)) | ((y > 6) & (y < 7) & (x > 3)))


def _open_room(states: np.ndarray) -> np.ndarray:
    return np.ones(states.shape[0], dtype=bool)


#: task name → (feasibility over [0, 10]², goal)
TASKS = {
    "u-corridor": (_u_corridor, (9.0, 9.0)),
    "wall-room": (_wall_room, (9.0, 1.0)),
    "open-room": (_open_room, (9.0, 9.0)),
    "s-corridor": (_s_corridor, (9.0, 9.0)),
}


def make_task(name: str):  # noqa: ANN201  (gymnasium is imported here, in the worker)
    """(make_env, space, goal) of a task: a Gymnasium env class and its start space."""
    import gymnasium as gym

    from startcurriculum import BoxStartSpace

    feasible, goal_xy = TASKS[name]
    goal = np.array(goal_xy)

    class Point(gym.Env):
        observation_space = gym.spaces.Box(0.0, 10.0, (2,), np.float32)
        action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)

        def reset(self, *, seed=None, options=None):
            super().reset(seed=seed)
            self.pos = np.asarray(options["start"], np.float32)
            self.t = 0
            return self.pos.copy(), {}

        def step(self, action):
            moved = np.clip(self.pos + STEP * np.clip(action, -1, 1), 0, 10)
            if feasible(moved[None].astype(float))[0]:
                self.pos = moved.astype(np.float32)
            self.t += 1
            success = bool(np.linalg.norm(self.pos - goal) < GOAL_RADIUS)
            return (
                self.pos.copy(),
                float(success),
                success,
                self.t >= HORIZON,
                {"is_success": success},
            )

    space = BoxStartSpace([0, 0], [10, 10], feasible, cell_size=1.0, goal=goal)
    return Point, space


def train(task: str, method: str, seed: int, steps: int, out: Path) -> str:
    """One run; its curve goes to ``out`` (CSV) and ``out.with_suffix('.done')`` marks it."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList
    from stable_baselines3.common.env_util import make_vec_env

    from startcurriculum import (
        PerformanceMap,
        SpatialGradient,
        StartCurriculum,
        StartDistribution,
    )
    from startcurriculum.integrations import CurriculumWrapper
    from startcurriculum.integrations.sb3 import CurriculumCallback

    torch.set_num_threads(1)
    point, space = make_task(task)
    share, update_every, n_steps = METHOD_SETTINGS.get(method, (0.0, 1, 128))
    uniform = share is None

    def to_start(env, obs):
        return np.asarray(obs, dtype=float)

    def make_env():
        distribution = StartDistribution("uniform") if uniform else None
        return CurriculumWrapper(point(), space, to_start=to_start, distribution=distribution)

    starts = space.sample_uniform(EVAL_STARTS, np.random.default_rng(12345)).astype(np.float32)
    feasible, goal_xy = TASKS[task]
    goal = np.array(goal_xy)
    rows: list[tuple[int, float]] = []

    def evaluate(model) -> float:
        """The share of the fixed starts whose episode (the env's dynamics, every start
        stepped at once, deterministic actions) reaches the goal."""
        pos = starts.copy()
        done = np.zeros(len(pos), dtype=bool)
        for _ in range(HORIZON):
            action, _ = model.predict(pos, deterministic=True)
            moved = np.clip(pos + STEP * np.clip(action, -1, 1), 0, 10).astype(np.float32)
            move = ~done & feasible(moved.astype(float))
            pos[move] = moved[move]
            done |= np.linalg.norm(pos - goal, axis=1) < GOAL_RADIUS
        return float(done.mean())

    class Evaluate(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next = 0

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next:
                rows.append((self.next, evaluate(self.model)))
                self.next += EVAL_EVERY
            return True

    envs = make_vec_env(make_env, n_envs=8, seed=seed)
    model = PPO("MlpPolicy", envs, n_steps=n_steps, seed=seed, verbose=0)
    callbacks: list[BaseCallback] = [Evaluate()]
    if method in NEWER:
        callbacks.insert(0, CurriculumCallback(_newer(method, space, seed), seed=seed))
    elif share is not None:
        curriculum = StartCurriculum(
            space,
            PerformanceMap(space),
            SpatialGradient(),
            update_every=update_every,
            uniform_share=share,
        )
        callbacks.insert(0, CurriculumCallback(curriculum, seed=seed))
    model.learn(steps, callback=CallbackList(callbacks))
    if rows[-1][0] < steps:
        rows.append((steps, evaluate(model)))
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_suffix(".csv.tmp")
    with partial.open("w", newline="") as handle:
        csv.writer(handle).writerows([("steps", "success"), *rows])
    partial.replace(out)
    out.with_suffix(".done").touch()
    return f"{task} {method} seed {seed}: final {rows[-1][1]:.3f}"


def _newer(method: str, space, seed: int):  # noqa: ANN001, ANN202  (imported in the worker)
    """One of :data:`NEWER` on ``space`` at its defaults, updated every PPO rollout."""
    from startcurriculum import PerformanceMap, StartCurriculum
    from startcurriculum.baselines import AlpGmm, DemoReverse, PrioritizedReplay, ValueDisagreement
    from startcurriculum.selection import make_selector

    if method in ("learnability", "sg-graph"):
        return StartCurriculum(space, PerformanceMap(space), make_selector(method), update_every=1)
    rng = np.random.default_rng(seed)
    if method == "alp-gmm":
        return AlpGmm(space, update_every=1, rng=rng)
    if method == "vds":
        return ValueDisagreement(space, update_every=1, seed=seed, rng=rng)
    if method == "plr":
        return PrioritizedReplay(space, update_every=1)
    return DemoReverse(space, update_every=1)  # the shortest path from the farthest cell


def _run(args: argparse.Namespace) -> None:
    jobs = [
        (task, method, seed, args.steps, args.out / task / method / f"seed_{seed}.csv")
        for seed in range(args.seeds)
        for task in args.tasks
        for method in args.methods
    ]
    todo = [job for job in jobs if not job[-1].with_suffix(".done").exists()]
    print(f"{len(todo)} of {len(jobs)} runs to train", flush=True)
    with ProcessPoolExecutor(args.workers) as pool:
        for line in pool.map(train, *zip(*todo, strict=True)) if todo else []:
            print(line, flush=True)


def _curves(out: Path, task: str, method: str) -> tuple[np.ndarray, np.ndarray] | None:
    runs = sorted((out / task / method).glob("seed_*.done"))
    if not runs:
        return None
    curves = []
    for done in runs:
        with done.with_suffix(".csv").open() as handle:
            table = np.array([[float(v) for v in row] for row in list(csv.reader(handle))[1:]])
        curves.append(table)
    length = min(c.shape[0] for c in curves)
    return curves[0][:length, 0], np.stack([c[:length, 1] for c in curves])


def _report(args: argparse.Namespace) -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    from startcurriculum.report.stats import (
        FEW_SEEDS_NOTE,
        bootstrap_ci,
        bootstrap_difference_ci,
        format_interval,
        is_confidence_interval,
    )

    lines = ["# SB3 PPO through the wrapper: success from 200 uniform starts", ""]
    few = False
    for task in TASKS:
        found = {m: _curves(args.out, task, m) for m in METHODS}
        found = {m: c for m, c in found.items() if c is not None}
        if "ust" not in found:
            continue
        steps, ust = found["ust"]
        mean = ust.mean(axis=0)
        high = next((int(s) for s, v in zip(steps, mean, strict=True) if v >= 0.9), None)
        low = [int(s) for s, v in zip(steps, mean, strict=True) if v < 0.5 and s > 0]
        lines += [
            f"## {task}",
            "",
            f"UST first reaches a mean of ≥ 0.9 at {high if high is not None else 'no'} steps; "
            f"its mean is below 0.5 up to {max(low) if low else 'no'} steps.",
            "",
            "| steps | " + " | ".join(f"{m} ({found[m][1].shape[0]} seeds)" for m in found) + " |",
            "|---|" + "---|" * len(found),
        ]
        for index, step in enumerate(steps):
            if step == 0:
                continue
            cells = []
            for method in found:
                values = found[method][1][:, index] if index < found[method][1].shape[1] else None
                if values is None:
                    cells.append("–")
                    continue
                lo, hi = bootstrap_ci(values)
                spread = (values.min(), values.max())
                cells.append(format_interval(values.mean(), lo, hi, values.size, spread=spread))
                few = few or not is_confidence_interval(values.size)
            lines.append(f"| {int(step)} | " + " | ".join(cells) + " |")
        lines += ["", *_areas(found), ""]
        for method in (m for m in found if not m.startswith("ust")):
            # a PPO of another rollout size is held against UST of the same rollout size
            reference = "ust-n2048" if method.endswith("-n2048") else "ust"
            if reference not in found:
                continue
            lines += _against_ust(
                *found[reference], *found[method], method, bootstrap_difference_ci, reference
            )
    if few:
        lines += ["", FEW_SEEDS_NOTE, ""]
    (args.out / "summary.md").write_text("\n".join(lines), encoding="utf-8")
    print(args.out / "summary.md")


def _areas(found: dict[str, tuple[np.ndarray, np.ndarray]]) -> list[str]:
    """Per method: the mean over seeds (and the seeds' range) of the normalised area under the
    success curve (trapezoids over the evaluations) up to the length of UST's runs, and of the
    success at the last evaluation up to it; a method whose runs are shorter is listed apart."""
    from startcurriculum.report.stats import area_under_curve  # src/ is on the path

    up_to = int(found["ust"][0][-1])
    lines = [
        f"| method (to {up_to:,} steps) | seeds | AUC, mean (range) | final, mean (range) |",
        "|---|---|---|---|",
    ]
    shorter = [method for method, (steps, _) in found.items() if steps[-1] < up_to]
    for method, (steps, curves) in found.items():
        if method in shorter:
            continue
        keep = steps <= up_to
        areas = np.array([area_under_curve(steps[keep], curve[keep]) for curve in curves])
        finals = curves[:, keep][:, -1]
        lines.append(
            f"| {method} | {curves.shape[0]} | {areas.mean():.3f} ({areas.min():.3f}–"
            f"{areas.max():.3f}) | {finals.mean():.3f} ({finals.min():.3f}–{finals.max():.3f}) |"
        )
    if shorter:
        lines += ["", f"Runs shorter than UST's, no AUC to {up_to:,}: " + ", ".join(shorter)]
    return lines


def _against_ust(
    steps, ust, method_steps, curves, method, difference_ci, reference="ust"
) -> list[str]:
    """The method's success minus UST's (``reference``'s) at the budgets where UST's mean is
    ≥ 0.9 and where it is < 0.5 (evaluations after step 0), the mean over those budgets of the
    per-seed differences of means, with a bootstrap interval per budget."""
    from startcurriculum.report.stats import is_confidence_interval  # src/ is on the path

    reference = {"ust": "UST", "ust-n2048": "UST (n_steps 2048)"}.get(reference, reference)
    length = min(len(steps), len(method_steps))
    lines = []
    for name, chosen in (
        (f"{reference}'s mean ≥ 0.9", [i for i in range(1, length) if ust[:, i].mean() >= 0.9]),
        (f"{reference}'s mean < 0.5", [i for i in range(1, length) if ust[:, i].mean() < 0.5]),
    ):
        if not chosen:
            lines.append(f"- {method} − {reference} where {name}: no such budget")
            continue
        parts = []
        mark = "" if is_confidence_interval(min(len(curves), len(ust))) else " †"
        for i in chosen:
            low, high = difference_ci(curves[:, i], ust[:, i])
            parts.append(
                f"{int(steps[i])}: {curves[:, i].mean() - ust[:, i].mean():+.3f} "
                f"[{low:+.3f}, {high:+.3f}]{mark}"
            )
        mean = np.mean([curves[:, i].mean() - ust[:, i].mean() for i in chosen])
        lines.append(
            f"- {method} − {reference} where {name}: mean {mean:+.3f}; " + "; ".join(parts)
        )
    return [*lines, ""]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="train the runs not yet finished")
    run.add_argument("--tasks", nargs="+", choices=list(TASKS), default=list(TASKS))
    run.add_argument("--methods", nargs="+", choices=METHODS, default=list(DEFAULT_METHODS))
    run.add_argument("--seeds", type=int, default=4)
    run.add_argument("--steps", type=int, default=150_000)
    run.add_argument("--workers", type=int, default=2)
    run.add_argument("--out", type=Path, default=Path("results/sb3-benchmark"))
    report = sub.add_parser("report", help="write OUT/summary.md")
    report.add_argument("--out", type=Path, default=Path("results/sb3-benchmark"))
    args = parser.parse_args()
    _run(args) if args.command == "run" else _report(args)


if __name__ == "__main__":
    main()
