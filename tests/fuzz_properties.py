"""Hostile-input properties, shared by the suite (tests/test_fuzz.py, a few hundred cases) and
benchmarks/fuzz_long.py (10⁵ and more): every generated input either works or ends in a
:class:`~startcurriculum.errors.UserError` whose message is one line — never another exception.

Each property is a Hypothesis test without settings; the caller applies ``settings``.
:data:`CASES` counts the cases each property ran.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import tempfile
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from startcurriculum.errors import UserError

CASES: Counter = Counter()
#: how the command lines ended: "usage" (argparse), "user error", "ran", "help"
CLI_OUTCOMES: Counter = Counter()


def one_line(exc: UserError) -> None:
    message = str(exc)
    assert message and "\n" not in message and "\r" not in message, repr(message)


# -- layouts --------------------------------------------------------------------------------
layout_chars = st.sampled_from("#.GS\n") | st.sampled_from("\r\t x#..") | st.characters()
layout_texts = st.text(layout_chars, max_size=120) | st.builds(
    lambda rows: "\n".join(rows),
    st.lists(st.text(st.sampled_from("#..G"), min_size=1, max_size=8), min_size=1, max_size=6),
)


@given(text=layout_texts)
def fuzz_parse_layout(text: str) -> None:
    from startcurriculum.envs.layout import parse_layout

    CASES["parse_layout"] += 1
    try:
        layout = parse_layout(text)
    except UserError as exc:
        one_line(exc)
        return
    # a layout that parses is a maze: its goal is free, every free cell reaches it, and it
    # writes back to a text that parses to the same maze
    assert layout.free[layout.goal]
    again = parse_layout(layout.to_ascii())
    assert np.array_equal(again.free, layout.free) and again.goal == layout.goal
    assert again.start == layout.start


# -- configs --------------------------------------------------------------------------------
json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(2**70), 2**70)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.text(max_size=8),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=6,
)


def _config_fields() -> dict[str, list[Any]]:
    """Per config key, values that are valid somewhere (so that deep checks are reached)."""
    return {
        "task": ["maze-discrete", "maze-continuous", "maze-point", "nope", ""],
        "curriculum": ["ust", "gs", "spcrl", "tpg", "sg", "rc", "asp", "asp-rc", "sagg-riac"],
        "performance": ["pmm", "truth", "visited", "pmn", "critic"],
        "iterations": [1, 5, 0, -1],
        "seed": [0, 3, -1, 2**64],
        "update_every": [1, 5, 0],
        "eval_protocol": ["grid", "paper"],
        "selector_options": [
            {},
            {"low": 0.95, "high": 0.05},
            {"temperature": 0.0},
            {"temperature": math.inf},
            {"delta": -1.0},
            {"nope": 1},
            [],
        ],
        "performance_options": [{}, {"goal_value": 2.0}, {"unvisited": "forget"}, {"unvisited": 1}],
        "baseline_options": [{}, {"n_new": 0}, {"new_starts": 3}],
        "map_every": [1, 100],
        "imports": [[], ["startcurriculum"], ["no_such_module_xyz"], [""], ["..x"], "os"],
    }


def _trpo_fields() -> dict[str, list[Any]]:
    return {
        "batch_size": [100, 0, -5, 1.5],
        "max_kl": [0.01, 0.0, -1.0],
        "discount": [1.0, 0.99, 1.5],
        "gae_lambda": [1.0, 0.0, -0.1],
        "hidden": [[8], [8, 8], [], [0], "8"],
        "cg_iters": [10, 0],
        "critic_iters": [5, 0],
    }


@st.composite
def config_dicts(draw: Any) -> Any:
    if draw(st.integers(0, 9)) == 0:
        return draw(json_values)  # not even a mapping
    data: dict[str, Any] = {}
    for key, values in _config_fields().items():
        if draw(st.booleans()):
            data[key] = draw(st.sampled_from(values) | json_values)
    trpo: dict[str, Any] = {}
    for key, values in _trpo_fields().items():
        if draw(st.booleans()):
            trpo[key] = draw(st.sampled_from(values) | json_values)
    if trpo or draw(st.booleans()):
        data["trpo"] = trpo if draw(st.integers(0, 9)) else draw(json_values)
    options = draw(
        st.dictionaries(
            st.sampled_from(["layout", "horizon", "asymmetry", "mass", "walls"]),
            st.sampled_from([20, 0, -3, "x", None, 1.5, [1]]) | json_values,
            max_size=2,
        )
    )
    if options or draw(st.booleans()):
        data["task_options"] = options
    if draw(st.integers(0, 4)) == 0:
        data[draw(st.text(min_size=1, max_size=6))] = draw(json_values)  # a stray key
    return data


@given(data=config_dicts())
def fuzz_config_from_dict(data: Any) -> None:
    from startcurriculum.experiments.config import TrainConfig

    CASES["config_from_dict"] += 1
    try:
        config = TrainConfig.from_dict(data).validate()
    except UserError as exc:
        one_line(exc)
        return
    # a config that validates survives its JSON form unchanged
    text = json.dumps(config.to_dict())
    again = TrainConfig.from_dict(json.loads(text)).validate()
    assert again.to_dict() == config.to_dict()


@given(
    content=st.binary(max_size=200)
    | st.builds(lambda v: json.dumps(v).encode(), json_values)
    | st.builds(lambda d: json.dumps(d).encode(), config_dicts())
)
def fuzz_config_load(content: bytes) -> None:
    from startcurriculum.experiments.config import TrainConfig

    CASES["config_load"] += 1
    with tempfile.TemporaryDirectory() as directory:
        path = Path(directory) / "config.json"
        path.write_bytes(content)
        try:
            TrainConfig.load(path)
        except UserError as exc:
            one_line(exc)
            assert str(path) in str(exc)


# -- trajectory batches ---------------------------------------------------------------------
def _space() -> Any:
    from startcurriculum.envs.layout import parse_layout
    from startcurriculum.spaces import GridStartSpace

    layout = parse_layout("....\n.#.G\n")
    return GridStartSpace(free=layout.free, goal=layout.goal)


_SPACE: Any = None


def space() -> Any:
    global _SPACE
    if _SPACE is None:
        _SPACE = _space()
    return _SPACE


dtypes = st.sampled_from(
    [np.float64, np.float32, np.int64, np.int32, np.bool_, np.uint8, np.complex128, np.str_]
)


def arrays(max_dims: int = 2) -> Any:
    return dtypes.flatmap(
        lambda dtype: hnp.arrays(
            dtype, hnp.array_shapes(min_dims=0, max_dims=max_dims, min_side=0, max_side=4)
        )
    )


@st.composite
def batches(draw: Any) -> Any:
    """Mostly near-valid batches (a real batch with one part replaced), some wholly random."""
    lengths = np.array(draw(st.lists(st.integers(1, 3), max_size=4)), dtype=np.int64)
    e, n = lengths.shape[0], int(lengths.sum())
    coords = st.floats(-1, 5, allow_nan=False) | st.sampled_from([np.nan, np.inf, 1e300, -0.0])
    states = np.array(draw(st.lists(st.tuples(coords, coords), min_size=n, max_size=n)))
    states = states.reshape(n, 2).astype(float)
    parts = {
        "states": states,
        "episode": np.repeat(np.arange(e), lengths),
        "success": np.array(draw(st.lists(st.booleans(), min_size=e, max_size=e)), dtype=bool),
        "lengths": lengths,
        "starts": states[np.cumsum(lengths) - lengths] if e else np.zeros((0, 2)),
    }
    for name in draw(st.lists(st.sampled_from(sorted(parts)), max_size=2, unique=True)):
        parts[name] = draw(arrays())
    return parts


@given(parts=batches(), with_space=st.booleans())
def fuzz_check_batch(parts: dict[str, np.ndarray], with_space: bool) -> None:
    from startcurriculum.episodes import TrajectoryBatch, check_batch

    CASES["check_batch"] += 1
    batch = TrajectoryBatch(**parts)
    try:
        checked = check_batch(batch, space() if with_space else None)
    except UserError as exc:
        one_line(exc)
        return
    # what passes is consistent enough for every model update to index it
    assert checked.num_steps == checked.states.shape[0]
    if with_space and checked.num_steps:
        assert space().contains(checked.states).all()
    _ = checked.success_rate


recorder_ops = st.lists(
    st.one_of(
        st.tuples(
            st.just("step"),
            st.integers(-1, 3),
            st.lists(st.floats(-2, 6) | st.sampled_from([np.nan, np.inf]), max_size=3)
            | arrays(max_dims=2),
        ),
        st.tuples(st.just("step_all"), st.integers(0, 0), arrays(max_dims=3)),
        st.tuples(st.just("end"), st.integers(-1, 3), st.booleans()),
        st.tuples(st.just("discard"), st.integers(-1, 3), st.none()),
        st.tuples(st.just("batch"), st.integers(0, 0), st.none()),
    ),
    max_size=12,
)


@given(ops=recorder_ops, num_envs=st.integers(1, 3))
def fuzz_episode_recorder(ops: list[tuple[str, int, Any]], num_envs: int) -> None:
    from startcurriculum.episodes import EpisodeRecorder

    CASES["episode_recorder"] += 1
    recorder = EpisodeRecorder(space(), num_envs)
    ended = 0
    for op, index, value in ops:
        try:
            if op == "step":
                recorder.step(index, value)
            elif op == "step_all":
                recorder.step_all(value)
            elif op == "end":
                recorder.end(index, value)
                ended += 1
            elif op == "discard":
                recorder.discard(index)
            else:
                batch = recorder.batch()
                assert batch.num_episodes == ended
                ended = 0
        except UserError as exc:
            one_line(exc)


# -- the command line -----------------------------------------------------------------------
_WORDS = [
    "train", "report", "maps", "reproduce", "maze", "generate", "stats", "fig2b", "fig2a",
    "--out", "--from", "--task", "--curriculum", "--performance", "--iterations", "--seed",
    "--layout", "--batch-size", "--hidden", "--resume", "--overwrite", "--no-progress",
    "--update-every", "--gs-low", "--gs-high", "--pmm-goal-value", "--eval-protocol",
    "--tpg-temperature", "--horizon", "--asymmetry", "--mass", "--seeds", "--workers",
    "--kind", "--size", "--goal", "--iteration", "--import", "--finished-only", "--group-by",
    "--label", "--tensorboard", "--backend", "--address", "--max-kl", "--discount", "--help",
    "maze-discrete", "maze-continuous", "maze-point", "sg", "tpg", "gs", "rc", "asp", "pmm",
    "truth", "pmn", "critic", "perfect", "braided", "rooms", "grid", "paper",
    "5", "0", "-1", "1.5", "nan", "inf", "1e309", "", "x", "3x3", "9x7", "1000000x1000000",
    "8,8", "0,8", "RUN", "RUN/sub", "LAYOUT", "BADLAYOUT", "CONFIG", "BADCONFIG", "MISSING",
    "/dev/null", "os", "no_such_module",
]  # fmt: skip


_VALUES = [w for w in _WORDS if not w.startswith("-") or w.lstrip("-").isdigit()]
_VALUES += ["-5", "1e-9", "0.5", "2", "100", "RUN/new", "fig2a", "fig6a", "tpg-gains", "8"]


def _command_options() -> dict[tuple[str, ...], list[tuple[str, bool]]]:
    """Per (sub)command, its options and whether each takes a value, read from the parser."""
    from startcurriculum.cli import build_parser

    def options(parser: Any) -> list[tuple[str, bool]]:
        return [
            (action.option_strings[-1], action.nargs != 0)
            for action in parser._actions
            if action.option_strings and "--help" not in action.option_strings
        ]

    commands = build_parser()._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    table = {
        (name,): options(parser)
        for name, parser in commands.items()
        if name not in ("bench", "maze")  # bench takes minutes; maze has subcommands
    }
    for name, parser in commands["maze"]._subparsers._group_actions[0].choices.items():
        table["maze", name] = options(parser)
    return table


_COMMANDS: dict[tuple[str, ...], list[tuple[str, bool]]] | None = None


@st.composite
def _structured(draw: Any) -> list[str]:
    """A command with some of its own options, each with a value from the vocabulary."""
    global _COMMANDS
    if _COMMANDS is None:
        _COMMANDS = _command_options()
    command = draw(st.sampled_from(sorted(_COMMANDS)))
    argv = list(command)
    if command in (("report",), ("maps",), ("maze", "stats")):
        argv.append(draw(st.sampled_from(["RUN", "LAYOUT", "MISSING", "/dev/null", "."])))
    if command == ("reproduce",):
        argv.append(draw(st.sampled_from(["fig2a", "fig2b", "tpg-gains", "fig9"])))
    value = st.sampled_from(_VALUES) | st.text(max_size=5)
    own = _COMMANDS[command]
    chosen = draw(st.lists(st.sampled_from(own), max_size=6)) if own else []
    for flag, takes_value in chosen:
        argv.append(flag)
        if takes_value:
            argv.append(draw(value))
    return argv


def _arguments() -> Any:
    word = st.sampled_from(_WORDS)
    return _structured() | st.lists(word | st.text(max_size=6), max_size=10)


class _Trained(Exception):
    """Raised by the stand-in for training: the arguments got as far as a built Trainer."""


def _fake_train(config: Any, out: Any, **kwargs: Any) -> Any:
    """Everything ``train`` checks before its loop (config, resumability, directory, build)."""
    from startcurriculum.experiments import train as train_module

    config.validate()
    run = train_module.RunDirectory(out)
    if run.holds_run() and not (kwargs.get("resume") or kwargs.get("overwrite")):
        raise UserError(f"{run.path} already holds a run")
    if kwargs.get("resume") and run.config_path.exists():
        saved = train_module.TrainConfig.load(run.config_path)
        train_module._check_resumable(run, saved, config)
    train_module.Trainer(config, run)
    raise _Trained


def _fake_sweep(preset: Any, out: Any, **kwargs: Any) -> Any:
    from startcurriculum.experiments import sweep

    seeds = kwargs.get("seeds") or 1
    iterations = kwargs.get("iterations") or 1
    overrides = {
        k: v
        for k, v in kwargs.items()
        if k not in ("seeds", "iterations", "workers", "resume", "progress", "executor")
    }
    sweep.plan(preset, seeds, iterations, Path(out), **overrides)
    raise _Trained


@contextlib.contextmanager
def _cli_sandbox() -> Any:
    """A scratch working directory holding the files the words name; training stubbed."""
    from startcurriculum.experiments import sweep, train

    with tempfile.TemporaryDirectory() as directory:
        root = Path(directory)
        (root / "LAYOUT").write_text("......\n.##...\n....#G\n")
        (root / "BADLAYOUT").write_text("..X\n")
        (root / "CONFIG").write_text(json.dumps({"iterations": 5, "trpo": {"batch_size": 100}}))
        (root / "BADCONFIG").write_text('{"iterations": "five"')
        (root / "RUN").mkdir()
        (root / "RUN" / "metrics.csv").write_text("iteration,success_rate\n5,0.5\n10,0.")
        (root / "RUN" / "maps").mkdir()
        (root / "RUN" / "maps" / "iter_000005.npz").write_bytes(b"PK\x03\x04broken")
        saved = os.getcwd(), train.train, sweep.run_sweep
        os.chdir(root)
        train.train, sweep.run_sweep = _fake_train, _fake_sweep
        try:
            yield root
        finally:
            os.chdir(saved[0])
            train.train, sweep.run_sweep = saved[1], saved[2]


@given(argv=_arguments())
def fuzz_cli(argv: list[str]) -> None:
    from startcurriculum.cli import main

    CASES["cli"] += 1
    assume("bench" not in argv)
    err = io.StringIO()
    with _cli_sandbox(), contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as exit_:  # argparse: usage errors (2) and --help (0)
            code = exit_.code
        except _Trained:
            code = 0
    lines = err.getvalue().strip().splitlines()
    if code in (0, None):
        CLI_OUTCOMES["ran (training stubbed) or --help"] += 1
    elif lines and lines[0].startswith(("startcurriculum: error:", "startcurriculum maze: error:")):
        CLI_OUTCOMES["refused by argparse or --import"] += 1
    else:
        CLI_OUTCOMES["UserError from a command"] += 1
    if code not in (0, None):
        assert len(lines) == 1 and "error:" in lines[0], (argv, err.getvalue())
    else:
        assert not any("Traceback" in line for line in lines), (argv, err.getvalue())


# -- a run directory read back by the report ------------------------------------------------
_METRIC_CELLS = ["5", "10", "0.5", "", "nan", "inf", "-1", "x", "1e309", '"', "10,"]


@st.composite
def metrics_texts(draw: Any) -> bytes:
    header = draw(
        st.sampled_from(
            [
                "iteration,env_steps,extra_steps,success_rate",
                "iteration,env_steps,success_rate,wall_time",
                "iteration,success_rate",
                "",
            ]
        )
    )
    width = header.count(",") + 1
    cell = st.sampled_from(_METRIC_CELLS) | st.text(max_size=3)
    rows = draw(st.lists(st.lists(cell, min_size=width - 1, max_size=width + 1), max_size=5))
    text = "\n".join([header, *(",".join(row) for row in rows)])
    text = text[: draw(st.integers(0, len(text)))] if draw(st.booleans()) else text + "\n"
    data = text.encode("utf-8", "surrogatepass")
    return data if draw(st.integers(0, 9)) else data + draw(st.binary(min_size=1, max_size=4))


@given(metrics=metrics_texts(), config=st.builds(json.dumps, config_dicts()))
def fuzz_load_run(metrics: bytes, config: str) -> None:
    from startcurriculum.report.runs import load_run

    CASES["load_run"] += 1
    with tempfile.TemporaryDirectory() as directory:
        (Path(directory) / "metrics.csv").write_bytes(metrics)
        (Path(directory) / "config.json").write_text(config)
        try:
            run = load_run(directory)
        except UserError as exc:
            one_line(exc)
            return
        except UnicodeDecodeError:  # a ValueError: the report command says it in one line
            return
    if run.metrics:
        iterations = run.metrics["iteration"]
        assert len(set(iterations.tolist())) == len(iterations)  # one row per iteration


PROPERTIES = {
    "parse_layout": fuzz_parse_layout,
    "config_from_dict": fuzz_config_from_dict,
    "config_load": fuzz_config_load,
    "check_batch": fuzz_check_batch,
    "episode_recorder": fuzz_episode_recorder,
    "cli": fuzz_cli,
    "load_run": fuzz_load_run,
}
