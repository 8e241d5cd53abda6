"""Pictures of the two MuJoCo tasks (the paper's Fig. 4) and a trained policy's path (Fig. 6a).

Writes, under ``docs/results/`` (or ``--out``):

- ``fig4_point_maze.png``: the point mass in the G-maze (``maze-point``) seen from straight
  above, the ball at its default start (6, 6), the goal (10, 10) marked by a green disc of the
  goal tolerance's radius (0.5);
- ``fig4_ant_maze.png``: the ant in the U-maze (``maze-ant``) from above at an angle, the ant
  at its default start (3, 3) in its rest pose, the goal (3, 9) marked the same way;
- ``fig6a_trajectory.png``: one episode of a trained point-maze policy (its mean action at
  every step, no noise) from the default start (6, 6), and one from each ``--also-from``
  start (default (8, 2), for contrast), their (x, y) paths drawn over the run's PMM
  performance map (the map snapshot nearest the checkpoint's iteration).

The goal marks are visual-only geoms added to the rendered scene (``mjv_initGeom``): the
tasks' models are not changed. Rendering is offscreen with ``mujoco.Renderer``; it needs an
OpenGL backend, which this script does not install:

    apt-get install -y libosmesa6         # MUJOCO_GL=osmesa (the default here), or
    apt-get install -y libegl1 libgl1     # MUJOCO_GL=egl

Run (from the repository root, with the package importable)::

    MUJOCO_GL=osmesa python results/render_fig4.py \
        --run results/fig6a/sg-pmm/seed_0

``--run`` needs the run's ``checkpoint.pt`` (git ignores checkpoints: it must exist locally)
and its ``maps/iter_*.npz``. ``--skip-render`` draws only the trajectory (no OpenGL needed).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "osmesa")

import numpy as np  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
GOAL_RGBA = np.array([0.1, 0.8, 0.2, 0.9], dtype=np.float32)
HINT = (
    "offscreen rendering failed: install an OpenGL backend "
    "(apt-get install -y libosmesa6 and MUJOCO_GL=osmesa, or libegl1 libgl1 and MUJOCO_GL=egl)"
)


def _add_geom(scene, kind, size, pos, rgba) -> None:
    """A visual-only geom appended to an ``MjvScene`` (after ``update_scene``)."""
    import mujoco

    if scene.ngeom >= scene.maxgeom:
        return
    mujoco.mjv_initGeom(
        scene.geoms[scene.ngeom],
        kind,
        np.asarray(size, dtype=np.float64),
        np.asarray(pos, dtype=np.float64),
        np.eye(3).flatten(),
        np.asarray(rgba, dtype=np.float32),
    )
    scene.ngeom += 1


def _save_png(pixels: np.ndarray, path: Path) -> None:
    from PIL import Image

    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(pixels).save(path, optimize=True)


def render_task(name: str, out: Path, camera: dict, size: int, floor: bool) -> Path:
    """Render task ``name`` at its default start with its goal marked, to ``out``."""
    import mujoco

    from startcurriculum.envs import make_task

    task = make_task(name, {})
    try:
        model = task.model
        data = mujoco.MjData(model)
        start = np.asarray(task.default_start, dtype=np.float64)
        goal = np.asarray(task.start_space.goal_state, dtype=np.float64)
        if name == "maze-point":
            data.qpos[:2] = start  # the two slide joints are the ball's (x, y)
        else:
            data.qpos[:] = model.qpos0  # the ant's rest pose, torso moved to the start
            data.qpos[:2] = start
        mujoco.mj_forward(model, data)
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = camera["lookat"]
        cam.distance = camera["distance"]
        cam.azimuth = camera["azimuth"]
        cam.elevation = camera["elevation"]
        # A brighter headlight (the models bring no lights of their own); visual only.
        model.vis.headlight.ambient[:] = 0.35
        model.vis.headlight.diffuse[:] = 0.65
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, size)
        model.vis.global_.offheight = max(model.vis.global_.offheight, size)
        with mujoco.Renderer(model, height=size, width=size) as renderer:
            renderer.update_scene(data, camera=cam)
            scene = renderer.scene
            if floor:  # the point maze has no floor geom: a flat visual box under it
                low, high = task.start_space.low, task.start_space.high
                centre = (low + high) / 2
                half = (high - low) / 2 + 1.0
                _add_geom(
                    scene, mujoco.mjtGeom.mjGEOM_BOX, [half[0], half[1], 0.02],
                    [centre[0], centre[1], -0.02], [0.85, 0.88, 0.82, 1.0],
                )  # fmt: skip
            # The goal: a disc of the success radius 0.5, a little above the floor.
            _add_geom(
                scene, mujoco.mjtGeom.mjGEOM_CYLINDER, [0.5, 0.5, 0.03],
                [goal[0], goal[1], 0.03], GOAL_RGBA,
            )  # fmt: skip
            pixels = renderer.render()
    finally:
        task.close()
    _save_png(pixels, out)
    return out


def _nearest_snapshot(run: Path, iteration: int) -> Path:
    snapshots = sorted((run / "maps").glob("iter_*.npz"))
    if not snapshots:
        raise SystemExit(f"no map snapshots under {run / 'maps'}")
    return min(snapshots, key=lambda p: abs(int(p.stem.split("_")[1]) - iteration))


def rollout_trajectory(task, policy, start: np.ndarray) -> tuple[np.ndarray, bool]:
    """One mean-action episode of ``policy`` from ``start``: the (x, y) path (including the
    start) and whether it reached the goal."""
    obs = task.reset(np.asarray(start, dtype=np.float64)[None])
    path = [task.controllable[0].copy()]
    success = False
    for _ in range(task.horizon):
        result = task.step(policy.mean_action(obs))
        obs = result.obs
        path.append(task.controllable[0].copy())
        if result.terminated[0]:
            success = bool(result.success[0])
            break
    return np.asarray(path), success


def plot_trajectory(run: Path, out: Path, also_from: list[np.ndarray]) -> Path:
    """The run's policy from the default start (and from each of ``also_from``, thinner)
    over its PMM performance map."""
    import matplotlib
    import torch

    from startcurriculum.envs import make_task
    from startcurriculum.rl import make_policy

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not (run / "checkpoint.pt").is_file():
        raise SystemExit(f"no {run / 'checkpoint.pt'} (git ignores checkpoints: pass --run)")
    checkpoint = torch.load(run / "checkpoint.pt", map_location="cpu", weights_only=False)
    iteration = int(checkpoint.get("iteration", -1))
    task = make_task("maze-point", {})
    try:
        policy = make_policy(task, hidden=(64, 64, 64))
        policy.load_state_dict(checkpoint["policy"])
        policy.eval()
        default = np.asarray(task.default_start, dtype=np.float64)
        goal = np.asarray(task.start_space.goal_state, dtype=np.float64)
        episodes = [rollout_trajectory(task, policy, s) for s in [default, *also_from]]
    finally:
        task.close()

    snapshot = _nearest_snapshot(run, iteration)
    maps = np.load(snapshot)
    performance = np.ma.masked_array(maps["performance"], mask=~maps["free"])
    cmap = matplotlib.colormaps["viridis"].with_extremes(bad="0.35")
    figure, axes = plt.subplots(figsize=(5.2, 4.4), layout="constrained")
    # Arrays are indexed [x, y]: the transpose puts x to the right and y up.
    image = axes.imshow(
        performance.T, origin="lower", extent=(-1, 13, -1, 13), cmap=cmap,
        vmin=0.0, vmax=1.0, interpolation="nearest",
    )  # fmt: skip
    figure.colorbar(image, ax=axes, shrink=0.85, label="PMM performance")
    colours = ["tab:red", "tab:blue", "tab:purple", "tab:cyan"]
    lines = []
    for k, (path, success) in enumerate(episodes):
        colour = colours[k % len(colours)]
        width = 1.4 if k == 0 else 1.0
        steps = len(path) - 1
        outcome = f"goal in {steps} steps" if success else f"no goal in {steps} steps"
        start = tuple(float(v) for v in np.round(path[0], 2))
        lines.append(f"from {start}: {outcome}, ends at {tuple(np.round(path[-1], 2).tolist())}")
        axes.plot(path[:, 0], path[:, 1], color="white", linewidth=width + 1.2)
        axes.plot(path[:, 0], path[:, 1], color=colour, linewidth=width,
                  label=f"from {start}: {outcome}")  # fmt: skip
        axes.plot(*path[0], marker="o", color=colour, markeredgecolor="white",
                  linestyle="none", markersize=7 if k == 0 else 5)  # fmt: skip
    axes.plot(*goal, marker="*", color="gold", markeredgecolor="black", linestyle="none",
              markersize=14, label="goal")  # fmt: skip
    axes.set_title(
        f"{run.parent.name} seed {run.name.split('_')[-1]}, iteration {iteration}: mean-action"
        f" episodes\nover the PMM map {snapshot.name}", fontsize=9,
    )  # fmt: skip
    axes.set_xlabel("x")
    axes.set_ylabel("y")
    axes.legend(loc="lower right", fontsize=6.5, framealpha=0.85)
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=100)
    plt.close(figure)
    for line in lines:
        print(f"trajectory {line}")
    return out


def _point(text: str) -> np.ndarray:
    x, y = (float(v) for v in text.split(","))
    return np.array([x, y])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--run", type=Path, default=Path("results/fig6a/sg-pmm/seed_0"),
        help="a maze-point run with checkpoint.pt and maps/ (default: %(default)s)",
    )  # fmt: skip
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "results")
    parser.add_argument("--size", type=int, default=400, help="rendered image side, pixels")
    parser.add_argument(
        "--also-from", type=_point, nargs="*", default=[_point("8,2")], metavar="X,Y",
        help="further starts to roll out, drawn thinner (default: 8,2; none: --also-from)",
    )  # fmt: skip
    parser.add_argument("--skip-render", action="store_true", help="only the trajectory")
    args = parser.parse_args(argv)

    written = []
    if not args.skip_render:
        try:
            written.append(render_task(
                "maze-point", args.out / "fig4_point_maze.png",
                {"lookat": [6.0, 6.0, 0.0], "distance": 24.0, "azimuth": 90.0,
                 "elevation": -90.0},
                args.size, floor=True,
            ))  # fmt: skip
            written.append(render_task(
                "maze-ant", args.out / "fig4_ant_maze.png",
                # Looking west (along -x) from above the east wall: the U's two arms lie
                # along x, so from here the start (3, 3) and the goal (3, 9) show between
                # the 6-high walls; the picture appears rotated (x up, y to the left).
                {"lookat": [5.0, 6.0, 0.0], "distance": 27.0, "azimuth": 180.0,
                 "elevation": -68.0},
                args.size, floor=False,
            ))  # fmt: skip
        except Exception as error:  # no GL context, missing library, ...
            print(f"{type(error).__name__}: {error}", file=sys.stderr)
            print(HINT, file=sys.stderr)
            return 1
    written.append(plot_trajectory(args.run, args.out / "fig6a_trajectory.png", args.also_from))
    for path in written:
        print(f"wrote {path} ({path.stat().st_size // 1024} KB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
