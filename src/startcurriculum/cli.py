"""The ``startcurriculum`` command line: train, report, maps, evaluate, reproduce, bench, maze."""

from __future__ import annotations

import argparse
import copy
import json
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import NoReturn

from startcurriculum.errors import UserError, one_line

PROG = "startcurriculum"


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Help that shows each option's default, and descriptions whose line breaks are kept
    (each line wrapped on its own; an indented line wraps under its own indentation), so that
    ``reproduce --help`` can list the presets one per entry.

    A default is left out where the help already states it, and where it says nothing (see
    :meth:`_shows_default`). Descriptions are printed as written — argparse expands
    ``%`` only in option help — so they spell a percent sign ``%``, not ``%%``.
    """

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if "default" in text.lower() or not self._shows_default(action):
            return text
        return super()._get_help_string(action) or ""

    def _format_action(self, action: argparse.Action) -> str:
        if action.help is None and self._shows_default(action):
            # argparse prints nothing after an option without help, not even its default
            action = copy.copy(action)
            action.help = "default: %(default)s"
        return super()._format_action(action)

    @staticmethod
    def _shows_default(action: argparse.Action) -> bool:
        """Whether an option's default says something: not for --help, flags (off unless
        given), required options, or None (the help says what happens then)."""
        return not (
            action.default is None
            or action.default is argparse.SUPPRESS
            or action.required
            or (action.nargs == 0 and isinstance(action.default, bool))
            or not action.option_strings
        )

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        lines = []
        for line in text.splitlines():
            body = line.lstrip()
            own = line[: len(line) - len(body)]
            hanging = own + "  " if own else ""
            lines.append(
                textwrap.fill(
                    body,
                    width,
                    initial_indent=indent + own,
                    subsequent_indent=indent + hanging,
                    break_on_hyphens=False,
                )
                if body
                else ""
            )
        return "\n".join(lines)


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage mistake is one line on stderr (no usage dump) and exit 2; help
    shows defaults (:class:`_HelpFormatter`)."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        kwargs.setdefault("formatter_class", _HelpFormatter)
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {one_line(message)} (see --help)\n")


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value}")
    return value


def _non_negative_int(text: str) -> int:
    value = _int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a non-negative integer, got {value}")
    return value


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None


def _seed(text: str) -> int:
    value = _int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a non-negative integer, got {value}")
    return value


#: the subcommands of the command line, each added by its ``_add_<name>``
_Subcommands = argparse._SubParsersAction  # argparse names no public type for it


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog=PROG,
        description="Performance-based start-state curricula for reinforcement learning.",
    )
    parser.add_argument(
        "--import",
        dest="imports",
        action="append",
        default=[],
        metavar="MODULE",
        help="import a module that registers tasks (startcurriculum.envs.register_task) "
        "before anything else; repeatable, recorded in the run's config",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    _add_train(sub)
    _add_report(sub)
    _add_maps(sub)
    _add_evaluate(sub)
    _add_reproduce(sub)
    _add_bench(sub)
    _add_maze(sub)
    return parser


def _add_train(sub: _Subcommands) -> None:
    """``train``: one run."""
    from startcurriculum.experiments.options import add_train_options

    train = sub.add_parser(
        "train",
        help="train one run (TRPO with a start-state curriculum)",
        description="Train TRPO with a start-state curriculum; writes a run directory. Every "
        "setting is an option below; the task's own options apply to the tasks named in "
        "brackets. --from reruns a saved config.json (options given as well override it).",
    )
    train.add_argument("--out", type=Path, required=True, help="run directory to write")
    train.add_argument(
        "--from",
        dest="from_config",
        type=Path,
        default=None,
        metavar="CONFIG",
        help="start from this config.json (e.g. RUN/config.json) instead of the defaults",
    )
    add_train_options(train)
    train.add_argument("--resume", action="store_true", help="continue the run found in --out")
    train.add_argument("--overwrite", action="store_true", help="replace a run already in --out")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")
    train.add_argument(
        "--tensorboard",
        type=Path,
        default=None,
        metavar="DIR",
        help="also write every metrics row to TensorBoard in DIR (success, start entropy, "
        "coverage, mean J, timings)",
    )


def _add_report(sub: _Subcommands) -> None:
    """``report``: curves and tables over runs."""
    report = sub.add_parser(
        "report",
        help="learning curves and tables over all runs under a directory",
        description="Learning curves (mean ± s.e. over seeds) and a table of final and "
        "area-under-curve success with 95% bootstrap CIs (with fewer than 5 seeds the runs' "
        "range, marked †), over all runs under DIR (several DIRs are drawn together, e.g. "
        "fig5a next to fig5b).",
    )
    report.add_argument("dir", type=Path, nargs="+")
    report.add_argument(
        "--out", type=Path, default=None, help="default: DIR/report (required for several DIRs)"
    )
    report.add_argument(
        "--finished-only",
        action="store_true",
        help="leave out runs still training (no done.json), which would cut their method's "
        "curves to the shortest run",
    )
    report.add_argument(
        "--group-by",
        metavar="KEY[,KEY...]",
        action="append",
        default=None,
        help="also group runs by these config keys (dotted, e.g. task_options.layout, or a "
        "unique name such as layout; repeatable); default: by task and method only. The runs "
        "of a group must agree in every other setting but the seed",
    )
    report.add_argument(
        "--label",
        metavar="TEMPLATE",
        default=None,
        help="name of each group in tables and legends, with {method}, {task} and {KEY} for "
        "config keys, e.g. '{method} on {layout}'; default: the method, plus (key=value) for "
        "--group-by keys that vary",
    )


def _add_maps(sub: _Subcommands) -> None:
    """``maps``: the PM map and its SG score."""
    maps = sub.add_parser(
        "maps",
        help="draw the PM map and its SG score (the paper's Fig. 1b/1c)",
        description="Heatmaps of the performance map and its spatial-gradient score.",
    )
    maps.add_argument("run", type=Path, help="a run directory")
    maps.add_argument("--iteration", type=_int, default=None, help="default: the latest")
    maps.add_argument("--out", type=Path, default=None, help="PNG path")


def _add_evaluate(sub: _Subcommands) -> None:
    """``evaluate``: a trained policy from every evaluation start."""
    evaluate = sub.add_parser(
        "evaluate",
        help="where a trained run's policy succeeds: every evaluation start, by cell and by "
        "distance from the goal",
        description="Roll the run's latest checkpointed policy out from every evaluation start "
        "of its start space (each free cell of a grid, a finite set's fixed subset), ROLLOUTS "
        "episodes each, and write every outcome (.npz), a picture of success per cell and by "
        "distance from the goal (.png), and a table of the distance bands. The run is only "
        "read; it needs its checkpoint.pt, which git does not keep.",
    )
    evaluate.add_argument("run", type=Path, help="a run directory")
    evaluate.add_argument(
        "--rollouts",
        type=_positive_int,
        default=None,
        help="episodes from each start (default: the run's eval_rollouts)",
    )
    evaluate.add_argument("--seed", type=_seed, default=0, help="seed of the draws")
    evaluate.add_argument(
        "--out",
        type=Path,
        default=None,
        help="directory for the .npz and .png (default: RUN/evaluation)",
    )
    evaluate.add_argument(
        "--redraw",
        type=Path,
        metavar="NPZ",
        default=None,
        help="draw a saved evaluation of RUN (an .npz of an earlier evaluate) again, next to "
        "it, without rolling anything out (no checkpoint needed)",
    )


def _add_reproduce(sub: _Subcommands) -> None:
    """``reproduce``: a preset sweep."""
    from startcurriculum.experiments.presets import PRESETS, describe_presets

    reproduce = sub.add_parser(
        "reproduce",
        help="run one of the paper's experiments (a preset sweep) and write its report",
        description="Run a preset (the paper's grid of methods × seeds) in a local process "
        "pool, or one Ray task per run with --backend ray, resumable with --resume, then "
        "write the report into OUT/report. Each run's progress and any failure's traceback go "
        "to OUT/sweep.log.\n\n"
        "presets (times: measured seconds per iteration of the committed runs, see "
        "experiments/timings.json; more workers than cores will not be faster):\n"
        + describe_presets(),
    )
    reproduce.add_argument("preset", choices=list(PRESETS))
    reproduce.add_argument("--seeds", type=_positive_int, default=None, help="default: preset's")
    reproduce.add_argument(
        "--iterations", type=_positive_int, default=None, help="default: the preset's"
    )
    reproduce.add_argument(
        "--workers",
        type=_positive_int,
        default=2,
        help="parallel runs (default: 2); with --backend ray, the CPUs of the local Ray "
        "instance (unused with --address)",
    )
    reproduce.add_argument(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help="where runs train: a local process pool, or Ray (one task per run; needs "
        'pip install "startcurriculum[ray]" and, on a cluster, --out on a filesystem every '
        "node sees)",
    )
    reproduce.add_argument(
        "--address",
        default=None,
        metavar="ADDR",
        help="with --backend ray: the cluster to join (auto, HOST:6379, ray://HOST:10001); "
        "default: start a local Ray instance",
    )
    reproduce.add_argument("--out", type=Path, required=True, help="sweep directory")
    reproduce.add_argument("--resume", action="store_true", help="continue a stopped sweep")
    reproduce.add_argument(
        "--only",
        action="append",
        default=None,
        metavar="METHOD",
        help="train only this method of the preset (repeatable; its names are the sweep's "
        "directories, e.g. sg-pmm); the others' runs are left as they are",
    )
    reproduce.add_argument(
        "--layout",
        type=Path,
        default=None,
        help="run the grid on this ASCII maze (default: the paper's maze)",
    )
    reproduce.add_argument(
        "--batch-size",
        type=_positive_int,
        default=None,
        help="TRPO batch of every run (default: each run's own: 3200 on the grid mazes, the "
        "paper's per task on the MuJoCo ones)",
    )
    speed = reproduce.add_argument_group(
        "opt-in speed settings (docs/benchmarks.md: what each costs in learning; default: the "
        "paper's)"
    )
    speed.add_argument(
        "--fisher-subsample",
        type=_positive_int,
        default=None,
        metavar="K",
        help="Fisher-vector products on every K-th sample of every run (5 as OpenAI baselines)",
    )
    speed.add_argument(
        "--critic-iters",
        type=_positive_int,
        default=None,
        metavar="K",
        help="L-BFGS iterations of every run's critic fit (the paper's: 25)",
    )
    speed.add_argument(
        "--eval-every",
        type=_positive_int,
        default=None,
        metavar="K",
        help="evaluate (a metrics row and a checkpoint) at every K-th curriculum update only",
    )
    reproduce.add_argument("--no-progress", action="store_true", help="no progress bar")


def _add_bench(sub: _Subcommands) -> None:
    """``bench``: the benchmarks, or one iteration's profile."""
    bench = sub.add_parser(
        "bench",
        help="run the benchmarks and print their figures as JSON",
        description="Run the benchmark suite of a source checkout (its benchmarks/ folder, "
        "as `python benchmarks` does) and print medians as JSON.",
    )
    bench.add_argument("--repeats", type=_positive_int, default=10)
    bench.add_argument("--only", action="append", default=None, help="benchmark name(s)")
    bench.add_argument(
        "--dir",
        type=Path,
        default=Path("benchmarks"),
        help="the suite's folder (default: benchmarks/ here, run from a checkout)",
    )
    bench.add_argument(
        "--profile",
        metavar="TASK",
        default=None,
        help="instead of the benchmarks, time every part of a training iteration of TASK's "
        "paper configuration and print the table (maze-discrete, maze-continuous, maze-point, "
        "maze-ant, key-insertion)",
    )
    bench.add_argument(
        "--iterations",
        type=_positive_int,
        default=None,
        help="--profile: iterations timed (default: 2 curriculum updates' worth)",
    )
    bench.add_argument(
        "--warmup",
        type=_non_negative_int,
        default=None,
        help="--profile: iterations trained untimed first (default: one update's worth)",
    )
    bench.add_argument(
        "--options",
        metavar="JSON",
        default=None,
        help="--profile: a JSON object merged into the profiled config (blocks such as trpo "
        'key by key), e.g. \'{"trpo": {"fisher_subsample": 5, "critic_iters": 5}}\'',
    )


def _add_maze(sub: _Subcommands) -> None:
    """``maze``: generated layouts, their statistics and the study's tables."""
    from startcurriculum.envs.generate import GOAL_RULES, KINDS

    maze = sub.add_parser(
        "maze",
        help="generate maze layouts (perfect, braided, rooms, open) and print their statistics",
        description="Generate a maze layout file for --layout, or print a layout's statistics "
        "(free cells, mean and maximum path distance to the goal, dead-end fraction, mean "
        "corridor width) as one JSON line. The kinds and goal rules are described in "
        "src/startcurriculum/envs/generate.py.",
    )
    maze_sub = maze.add_subparsers(dest="maze_command", required=True, parser_class=_Parser)
    generate = maze_sub.add_parser(
        "generate",
        help="write a generated layout and print its statistics",
        description="Write a generated maze layout (deterministic from --seed) and print its "
        "statistics as one JSON line. perfect, braided and rooms need odd sides.",
    )
    generate.add_argument("--kind", choices=KINDS, required=True)
    generate.add_argument("--size", required=True, metavar="WxH", help="layout cells, e.g. 29x19")
    generate.add_argument("--seed", type=_seed, default=0)
    generate.add_argument(
        "--goal",
        choices=GOAL_RULES,
        default=None,
        help="goal placement rule; default: corner (the free cell nearest the bottom-right "
        "corner) for every kind",
    )
    generate.add_argument("--out", type=Path, required=True, help="layout file to write")
    generate.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    stats = maze_sub.add_parser(
        "stats",
        help="print a layout file's statistics",
        description="Print the statistics of any layout file as one JSON line.",
    )
    stats.add_argument("file", type=Path, help="an ASCII layout file, or a gen:KIND:WxH:SEED spec")
    study = maze_sub.add_parser(
        "report",
        help="per-maze and across-maze tables of runs on many mazes (the generality preset)",
        description="Tables and a figure over the finished maze-discrete runs under DIR, grouped "
        "by layout and success rule: each method's final success and AUC per maze with 95% "
        "intervals and its change against UST, IQM and P(> UST) across mazes (per kind and goal "
        "rule too), the success-rule factor, and where the start distributions sat (from the "
        "map snapshots). See src/startcurriculum/report/mazes.py.",
    )
    study.add_argument("dir", type=Path, nargs="+")
    study.add_argument("--out", type=Path, default=None, help="default: DIR/report")


def _cmd_train(args: argparse.Namespace) -> int:
    from startcurriculum.experiments.config import TrainConfig
    from startcurriculum.experiments.options import config_from_args
    from startcurriculum.experiments.rundir import RunDirectory
    from startcurriculum.experiments.train import train

    if args.resume and not RunDirectory(args.out).holds_run():
        raise UserError(
            f"--resume: {args.out} holds no run to continue; leave out --resume to start one"
        )
    base = TrainConfig.load(args.from_config) if args.from_config is not None else None
    config = config_from_args(args, base)
    for module in args.imports:
        if module not in config.imports:
            config.imports.append(module)
    result = train(
        config,
        args.out,
        resume=args.resume,
        overwrite=args.overwrite,
        progress=not args.no_progress and sys.stderr.isatty(),
        tensorboard=args.tensorboard,
    )
    from startcurriculum.report.groups import FINAL_ROWS

    rows = RunDirectory(result.run_dir).read_metrics()[-FINAL_ROWS:]
    final = sum(float(row["success_rate"]) for row in rows) / max(1, len(rows))
    print(
        f"trained {result.iterations} iterations in {result.wall_time:.1f} s; success "
        f"{result.success_rate:.3f} at the last evaluation, final success {final:.3f} (the "
        f"mean of the last {len(rows)} evaluations, as reports give it); run in "
        f"{result.run_dir}"
    )
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from startcurriculum.report import write_report

    for directory in args.dir:
        if not directory.is_dir():
            raise UserError(f"{directory} is not a directory")
    try:
        group_by = [key for keys in args.group_by or [] for key in keys.split(",") if key.strip()]
        paths = write_report(
            args.dir,
            args.out,
            finished_only=args.finished_only,
            group_by=group_by,
            label=args.label,
        )
    except ValueError as exc:
        raise UserError(str(exc)) from None
    for path in paths:
        print(path)
    return 0


def _cmd_maps(args: argparse.Namespace) -> int:
    from startcurriculum.report import plot_maps

    if not (args.run / "maps").is_dir():
        raise UserError(f"{args.run} has no map snapshots (expected {args.run / 'maps'})")
    try:
        path = plot_maps(args.run, iteration=args.iteration, out=args.out)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    print(path)
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from startcurriculum.experiments.evaluate import evaluate_run
    from startcurriculum.experiments.rundir import EVALUATION
    from startcurriculum.report.evaluation import plot_evaluation
    from startcurriculum.report.maps import run_title

    if args.redraw is not None:
        return _redraw_evaluation(args.run, args.redraw)
    evaluation = evaluate_run(args.run, rollouts=args.rollouts, seed=args.seed)
    out = args.run / EVALUATION if args.out is None else args.out
    stem = f"iter_{evaluation.iteration:06d}_seed_{args.seed}"
    if args.rollouts is not None:
        stem += f"_rollouts_{args.rollouts}"
    try:
        data = evaluation.save(out / f"{stem}.npz")
        picture = plot_evaluation(evaluation, out / f"{stem}.png", run_title(args.run))
    except OSError as exc:
        raise UserError(f"cannot write to {out}: {exc.strerror or exc}") from None
    starts = evaluation.success.size // evaluation.per_start
    print(
        f"iteration {evaluation.iteration}: success {evaluation.success_rate:.3f} over "
        f"{evaluation.success.size} new episodes, {evaluation.per_start} from each of {starts} "
        "starts (a fresh evaluation of the checkpointed policy, not the run's own rows)"
    )
    for name, (count, rate) in evaluation.group_success().items():
        print(f"  starts {name.replace('_', ' ')}: success {rate:.3f} over {count} episodes")
    unit = "cells" if evaluation.distance_unit == "cells" else "distance"
    print(f"{unit + ' from the goal, [low, high)':>30}  episodes  success")
    for low, high, count, rate in evaluation.by_distance():
        print(f"{low:>13.4g} – {high:<14.4g}  {count:>8}  {rate:7.3f}")
    unplaced = int((evaluation.distance < 0).sum())
    if unplaced:
        print(
            f"({unplaced} episodes from starts outside every free cell or not joined to the goal)"
        )
    print(data)
    print(picture)
    return 0


def _redraw_evaluation(run: Path, saved: Path) -> int:
    """``evaluate RUN --redraw NPZ``: the picture of a saved evaluation, drawn again beside
    it (cells placed in the task's units: the file's own geometry, else the run's task's)."""
    import numpy as np

    from startcurriculum.experiments.evaluate import load_evaluation
    from startcurriculum.report.evaluation import plot_evaluation
    from startcurriculum.report.maps import run_geometry, run_title

    evaluation = load_evaluation(saved)
    grid = evaluation.cell_success
    if grid is not None and grid.ndim == 2 and evaluation.cell_origin is None:
        geometry = run_geometry(run, grid.shape)
        evaluation.cell_origin = np.asarray(geometry.origin)
        evaluation.cell_size = np.asarray(geometry.size)
    try:
        print(plot_evaluation(evaluation, saved.with_suffix(".png"), run_title(run)))
    except OSError as exc:
        raise UserError(f"cannot write beside {saved}: {exc.strerror or exc}") from None
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from startcurriculum.experiments.presets import get_preset
    from startcurriculum.experiments.sweep import SweepError, run_sweep
    from startcurriculum.report import write_report

    preset = get_preset(args.preset)
    overrides: dict[str, object] = {}
    if args.layout is not None:
        from startcurriculum.envs.layout import load_layout

        load_layout(args.layout)  # fail early, before anything is written
        overrides["task_options"] = {"layout": str(args.layout)}
    learner = {
        key: value
        for key, value in (
            ("batch_size", args.batch_size),
            ("fisher_subsample", args.fisher_subsample),
            ("critic_iters", args.critic_iters),
        )
        if value is not None
    }
    if learner:
        overrides["trpo"] = learner
    if args.eval_every is not None:
        overrides["eval_every"] = args.eval_every
    if args.address is not None and args.backend != "ray":
        raise UserError("--address names a Ray cluster; it needs --backend ray")
    executor = None
    if args.backend == "ray":
        from startcurriculum.experiments.ray_backend import RayExecutor

        executor = RayExecutor(
            address=args.address, num_cpus=args.workers if args.address is None else None
        )
        if args.address is not None:
            executor.start()  # an unreachable cluster fails before anything is written
    try:
        jobs = run_sweep(
            preset,
            args.out,
            seeds=args.seeds,
            iterations=args.iterations,
            workers=args.workers,
            resume=args.resume,
            progress=not args.no_progress and sys.stderr.isatty(),
            executor=executor,
            only=args.only,
            announce=lambda line: print(line, file=sys.stderr),
            **overrides,
        )
    except SweepError as exc:  # the tracebacks are in the sweep's log, which exc names
        print(f"{PROG} reproduce: error: {exc}", file=sys.stderr)
        return 1
    finally:
        if executor is not None:
            executor.shutdown()
    print(f"{len(jobs)} runs of {preset.name} finished in {args.out}")
    if preset.report == "mazes":
        from startcurriculum.report.mazes import write_maze_report

        paths = write_maze_report([args.out], args.out / "report")
    else:  # with --only, the other methods' runs may be part-trained
        paths = write_report(
            args.out,
            finished_only=args.only is not None,
            group_by=preset.group_by,
            skip_missing=True,  # a preset's keys that only some of its methods have
        )
    for path in paths:
        print(path)
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    if args.profile is not None:
        from startcurriculum.experiments.profile import (
            profile_config,
            profile_training,
            with_options,
        )

        preset, method, config = profile_config(args.profile)
        if args.options is not None:
            config = with_options(config, args.options)
        every = config.update_every
        profile = profile_training(
            config,
            iterations=args.iterations or 2 * every,
            warmup=every if args.warmup is None else args.warmup,
            preset=preset,
            method=method,
        )
        print(profile.table())
        return 0
    if not (args.dir / "__main__.py").is_file():
        raise UserError(
            f"no benchmark suite at {args.dir}/ (it needs a __main__.py): run from a source "
            "checkout of startcurriculum, or pass --dir"
        )
    command = [sys.executable, str(args.dir), "--repeats", str(args.repeats)]
    for name in args.only or []:
        command += ["--only", name]
    return subprocess.run(command, check=False).returncode


def _cmd_maze(args: argparse.Namespace) -> int:
    from startcurriculum.envs.generate import (
        DEFAULT_GOAL,
        generate_maze,
        maze_stats,
        parse_size,
    )
    from startcurriculum.envs.layout import load_layout

    if args.maze_command == "report":
        from startcurriculum.report.mazes import write_maze_report

        for directory in args.dir:
            if not directory.is_dir():
                raise UserError(f"{directory} is not a directory")
        if args.out is None and len(args.dir) > 1:
            raise UserError("several DIRs need --out, the directory to write the report into")
        for path in write_maze_report(args.dir, args.out or args.dir[0] / "report"):
            print(path)
        return 0
    if args.maze_command == "stats":
        print(json.dumps({"file": str(args.file), **maze_stats(load_layout(args.file))}))
        return 0
    width, height = parse_size(args.size)
    layout = generate_maze(args.kind, width, height, args.seed, goal=args.goal)
    if args.out.is_dir():
        raise UserError(f"{args.out} is a directory; --out names the layout file to write")
    if args.out.exists() and not args.overwrite:
        raise UserError(f"{args.out} exists; pass --overwrite to replace it")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(layout.to_ascii(), encoding="utf-8")
    rule = args.goal or DEFAULT_GOAL[args.kind]
    info = {"file": str(args.out), "kind": args.kind, "seed": args.seed, "goal_rule": rule}
    print(json.dumps({**info, **maze_stats(layout)}))
    return 0


COMMANDS = {
    "train": _cmd_train,
    "report": _cmd_report,
    "maps": _cmd_maps,
    "evaluate": _cmd_evaluate,
    "reproduce": _cmd_reproduce,
    "bench": _cmd_bench,
    "maze": _cmd_maze,
}


def _preimport(argv: list[str]) -> None:
    """Import --import modules before the parser is built: their tasks add options."""
    from startcurriculum.envs.registry import import_task_modules

    modules = [argv[i + 1] for i, arg in enumerate(argv[:-1]) if arg == "--import"] + [
        arg.split("=", 1)[1] for arg in argv if arg.startswith("--import=")
    ]
    try:
        import_task_modules(modules)
    except UserError as exc:
        print(f"{PROG}: error: {one_line(str(exc))}", file=sys.stderr)
        raise SystemExit(2) from None


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    _preimport(argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except UserError as exc:
        # one line, whatever the message quotes (a path or key with a line break in it)
        print(f"{PROG} {args.command}: error: {one_line(str(exc))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG} {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
