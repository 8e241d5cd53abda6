"""The paper's experiments as named grids over the one training loop (no per-method scripts).

A preset is a list of method variants — partial :class:`TrainConfig` settings — and the
budget the paper used, so that a report can state ours next to theirs.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

from startcurriculum.errors import UserError


def _measured_timings() -> dict[str, Any]:
    """Seconds per training iteration of one run, by task and by task and PM model, as
    measured over the committed runs: ``timings.json`` beside this module, written by the
    repository's ``results/timings.py`` (its docstring has the rule; docs/cluster.md the
    figures)."""
    text = (
        resources.files("startcurriculum.experiments")
        .joinpath("timings.json")
        .read_text(encoding="utf-8")
    )
    table: dict[str, Any] = json.loads(text)
    return table


_TIMINGS = _measured_timings()
#: wall-clock seconds per training iteration of one run, by task (2 workers on 2 cores),
#: for the sweeps' time estimates
SECONDS_PER_ITERATION: dict[str, float] = _TIMINGS["seconds_per_iteration"]
#: the same by task and PM model, for the tasks whose models differ in cost
SECONDS_PER_ITERATION_BY_MODEL: dict[str, dict[str, float]] = _TIMINGS.get("by_performance", {})
#: the same for each baseline's own runs (its proposals' cost), where measured
SECONDS_PER_ITERATION_BY_BASELINE: dict[str, dict[str, float]] = _TIMINGS.get("by_baseline", {})


def iteration_seconds(
    task: str, performance: str | None = None, curriculum: str | None = None
) -> float | None:
    """The measured seconds per iteration of a run of ``task`` whose selector uses the PM
    model ``performance`` (default: the registry's default model): the model's own figure
    where the task has one, else the task's. A baseline (``curriculum`` RC, ASP, ...) pays
    for its own proposals whatever side map it keeps, so it gets its own figure where the
    task has one, else the task's. None for a task never measured."""
    from startcurriculum.baselines.base import BASELINES
    from startcurriculum.performance import PERFORMANCE_MODELS

    if curriculum is not None and curriculum in BASELINES:
        own = SECONDS_PER_ITERATION_BY_BASELINE.get(task, {}).get(curriculum)
        return own if own is not None else SECONDS_PER_ITERATION.get(task)
    by_model = SECONDS_PER_ITERATION_BY_MODEL.get(task, {})
    model = PERFORMANCE_MODELS.default if performance is None else performance
    if model in by_model:
        return by_model[model]
    return SECONDS_PER_ITERATION.get(task)


#: what every fig8 run shares: the key task (its registration brings the paper's l, proposals
#: and learner, docs/paper-settings.md §6, §8) and one rollout per evaluation start
_KEY_COMMON: dict[str, Any] = {"task": "key-insertion", "eval_rollouts": 1}


#: what every fig6b run shares: the ant (its registration brings the paper's learner,
#: docs/paper-settings.md §4, §8) and the evaluation over 20 uniform starts (docs/settings.md)
_ANT_COMMON: dict[str, Any] = {"task": "maze-ant", "eval_protocol": "paper", "eval_starts": 20}


@dataclass(frozen=True)
class Preset:
    name: str
    description: str
    #: method slug → TrainConfig fields that define the method
    methods: dict[str, dict[str, object]]
    #: TrainConfig fields shared by every run of the preset (nested blocks such as
    #: ``task_options`` and ``trpo`` are merged key by key with a method's and the overrides)
    common: dict[str, object] = field(default_factory=dict)
    paper_seeds: int = 10
    paper_iterations: int = 5000
    default_seeds: int = 5
    default_iterations: int = 2000
    #: what ``reproduce`` writes at the end: "curves" (``report``: one curve per method and
    #: task) or "mazes" (``maze report``: per generated maze, and across them)
    report: str = "curves"
    #: config keys the "curves" report also groups runs by (methods that differ in more than
    #: their curriculum and PM model, e.g. a factor study's variants), named by their values
    group_by: tuple[str, ...] = ()

    @property
    def tasks(self) -> list[str]:
        """The tasks the preset's runs train on, in method order."""
        tasks = (
            settings.get("task", self.common.get("task")) for settings in self.methods.values()
        )
        return list(dict.fromkeys(str(task) for task in tasks))

    def estimated_seconds(
        self, seeds: int | None = None, iterations: int | None = None, workers: int = 2
    ) -> float | None:
        """Rough wall-clock time of the whole sweep on ``workers`` parallel runs, from
        :func:`iteration_seconds`; None if a task has no measured figure. Runs are assumed
        to share the workers evenly, which the measurement (2 workers) already reflects."""
        seeds = self.default_seeds if seeds is None else seeds
        iterations = self.default_iterations if iterations is None else iterations
        total = 0.0
        for settings in self.methods.values():
            task = settings.get("task", self.common.get("task"))
            performance = settings.get("performance", self.common.get("performance"))
            curriculum = settings.get("curriculum", self.common.get("curriculum"))
            rate = iteration_seconds(
                str(task),
                None if performance is None else str(performance),
                None if curriculum is None else str(curriculum),
            )
            if rate is None:
                return None
            total += seeds * iterations * rate
        return total / max(1, min(workers, seeds * len(self.methods)))


def format_duration(seconds: float) -> str:
    """``"50 min"``, ``"2.6 h"``: the precision a rough estimate deserves."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 90 * 60:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def _method_list(preset: Preset, most: int = 12) -> str:
    names = list(preset.methods)
    if len(names) <= most:
        return ", ".join(names)
    return f"{len(names)} method × setting variants ({', '.join(names[:3])}, …)"


def describe_presets(workers: int = 2) -> str:
    """One entry per preset for ``reproduce --help``: what it reproduces, its methods, its
    default budget next to the paper's, and how long it takes by :data:`SECONDS_PER_ITERATION`.
    """
    entries = []
    for preset in PRESETS.values():
        paper = (
            f"the paper: {preset.paper_seeds} × {preset.paper_iterations}"
            if preset.paper_seeds
            else "not in the paper"
        )
        estimate = preset.estimated_seconds(workers=workers)
        duration = "unknown" if estimate is None else f"about {format_duration(estimate)}"
        entries.append(
            f"  {preset.name}: {preset.description}\n"
            f"    methods: {_method_list(preset)}\n"
            f"    default: {preset.default_seeds} seeds × {preset.default_iterations} iterations "
            f"({paper}) on {', '.join(preset.tasks)}; {duration} with {workers} workers"
        )
    return "\n".join(entries)


PRESETS: dict[str, Preset] = {
    "fig2a": Preset(
        name="fig2a",
        description="Paper Fig. 2a (§5.1.1): start selection policies on the discrete maze, each "
        "with the ground-truth map (10 rollouts from every free cell, every l iterations). UST "
        "ignores J, so it is trained without the map and charged no extra steps.",
        methods={
            "ust": {"curriculum": "ust", "performance": "pmm"},
            "gs": {"curriculum": "gs", "performance": "truth"},
            "spcrl": {"curriculum": "spcrl", "performance": "truth"},
            "tpg": {"curriculum": "tpg", "performance": "truth"},
            "sg": {"curriculum": "sg", "performance": "truth"},
        },
        common={"task": "maze-discrete"},
    ),
    "fig2b": Preset(
        name="fig2b",
        description="Paper Fig. 2b (§5.1.2): SG with the ground-truth map, the PMM estimated "
        "from training rollouts, and the ground-truth map restricted to visited cells.",
        methods={
            "sg": {"curriculum": "sg", "performance": "truth"},
            "sg-pmm": {"curriculum": "sg", "performance": "pmm"},
            "sg-visited": {"curriculum": "sg", "performance": "visited"},
        },
        common={"task": "maze-discrete"},
    ),
    "fig3": Preset(
        name="fig3",
        description="Paper Fig. 3 (§5.2.1): PM model choice on the continuous maze — SG with the "
        "PMM against SG with TRPO's critic as PMN (probed at zero velocity, 100 proposals, "
        "Δ = 1), and UST.",
        methods={
            "ust": {"curriculum": "ust", "performance": "pmm"},
            "sg-pmm": {"curriculum": "sg", "performance": "pmm"},
            "sg-pmn": {"curriculum": "sg", "performance": "critic"},
        },
        common={"task": "maze-continuous"},
    ),
    "fig5a": Preset(
        name="fig5a",
        description="Paper Fig. 5a (§5.2.4): curriculum generation algorithms on the continuous "
        "maze — the PM-based curricula with the PMM and the baselines RC, ASP, ASP-RC and "
        "SAGG-RIAC.",
        methods={
            "ust": {"curriculum": "ust", "performance": "pmm"},
            "sg-pmm": {"curriculum": "sg", "performance": "pmm"},
            "tpg-pmm": {"curriculum": "tpg", "performance": "pmm"},
            "spcrl-pmm": {"curriculum": "spcrl", "performance": "pmm"},
            "rc": {"curriculum": "rc", "performance": "pmm"},
            "asp": {"curriculum": "asp", "performance": "pmm"},
            "asp-rc": {"curriculum": "asp-rc", "performance": "pmm"},
            "sagg-riac": {"curriculum": "sagg-riac", "performance": "pmm"},
        },
        common={"task": "maze-continuous"},
    ),
    "fig5b": Preset(
        name="fig5b",
        description="Paper Fig. 5b (§5.2.7): the continuous maze with asymmetric dynamics "
        "(non-positive accelerations × 0.25). Compare with the symmetric runs of fig5a.",
        methods={
            "ust": {"curriculum": "ust", "performance": "pmm"},
            "sg-pmm": {"curriculum": "sg", "performance": "pmm"},
            "tpg-pmm": {"curriculum": "tpg", "performance": "pmm"},
            "spcrl-pmm": {"curriculum": "spcrl", "performance": "pmm"},
            "rc": {"curriculum": "rc", "performance": "pmm"},
        },
        common={"task": "maze-continuous", "task_options": {"asymmetric": True}},
    ),
    "fig6a": Preset(
        name="fig6a",
        description="Paper Fig. 6a (§5.2.5): the MuJoCo point mass in the G-maze — the PM-based "
        "curricula with the PMM (TPG at η = 0.2 and at η = 1.0), RC, ASP, ASP-RC and SAGG-RIAC "
        "(their point-maze constants come with the task: RC N_new 200, N_old 100, T_B 50, "
        "M 10000; SAGG-RIAC 300 new starts). Evaluation: one rollout from every free cell.",
        methods={
            "ust": {"curriculum": "ust", "performance": "pmm"},
            "sg-pmm": {"curriculum": "sg", "performance": "pmm"},
            "tpg-pmm-0.2": {
                "curriculum": "tpg",
                "performance": "pmm",
                "selector_options": {"temperature": 0.2},
            },
            "tpg-pmm-1.0": {
                "curriculum": "tpg",
                "performance": "pmm",
                "selector_options": {"temperature": 1.0},
            },
            "spcrl-pmm": {"curriculum": "spcrl", "performance": "pmm"},
            "rc": {"curriculum": "rc", "performance": "pmm"},
            "asp": {"curriculum": "asp", "performance": "pmm"},
            "asp-rc": {"curriculum": "asp-rc", "performance": "pmm"},
            "sagg-riac": {"curriculum": "sagg-riac", "performance": "pmm"},
        },
        # the point maze's registration brings the paper's learner (docs/paper-settings.md §4)
        common={"task": "maze-point", "eval_rollouts": 1},
        paper_seeds=10,
        paper_iterations=1500,
        # 9 methods × 2 seeds × 500 iterations ≈ 3.9 h with 2 workers at 3.1 s per iteration
        default_seeds=2,
        default_iterations=500,
    ),
    "fig6b": Preset(
        name="fig6b",
        description="Paper Fig. 6b (§5.2.6): the MuJoCo ant in the U-maze — UST and the "
        "PM-based curricula with the PMM (TPG at η = 1.0), and RC (its ant constants come with "
        "the task: N_new 200, N_old 100, T_B 50, M 10000). Evaluation: 20 uniform starts, one "
        "rollout each (every free cell would cost up to 936,000 steps per evaluation).",
        methods={
            "ust": {"curriculum": "ust", "performance": "pmm"},
            "sg-pmm": {"curriculum": "sg", "performance": "pmm"},
            "tpg-pmm": {
                "curriculum": "tpg",
                "performance": "pmm",
                "selector_options": {"temperature": 1.0},
            },
            "spcrl-pmm": {"curriculum": "spcrl", "performance": "pmm"},
            "rc": {"curriculum": "rc", "performance": "pmm"},
        },
        common=_ANT_COMMON,
        paper_seeds=10,
        paper_iterations=2500,
        # The paper's budget is 2500 × 29.4 s ≈ 20.4 h per run on one core of 2026-12-25's
        # machine (fig6b-250's mean; 50 runs: about 510 h with 2 workers): a cluster's job.
        # The default, 5 methods × 2 seeds × 150 iterations, is ≈ 6 h with 2 workers at that
        # rate (timings.json's 37.2 s, which counts 2026-12-20's slower runs too: ≈ 7.7 h).
        default_seeds=2,
        default_iterations=150,
    ),
    "fig6b-reduced": Preset(
        name="fig6b-reduced",
        description="Paper Fig. 6b (§5.2.6) within a session on two cores: UST against SG PMM "
        "on the ant U-maze, fig6b's settings (batch 80,000, T = 2000, the same evaluation), "
        "2 seeds and a short run.",
        methods={
            "ust": {"curriculum": "ust", "performance": "pmm"},
            "sg-pmm": {"curriculum": "sg", "performance": "pmm"},
        },
        common=_ANT_COMMON,
        paper_seeds=10,
        paper_iterations=2500,
        # 2 methods × 2 seeds × 80 iterations (6.4 M env steps per run, 3.2 % of the paper's
        # 200 M). On 2026-12-20's slower machine, 2 workers: UST 72–73 s per iteration (beside
        # other work half the time), SG PMM 33 s; about 2.1 h of wall time for the 4 runs (a
        # larger --iterations extends finished runs).
        default_seeds=2,
        default_iterations=80,
    ),
    "fig8": Preset(
        name="fig8",
        description="Paper Fig. 8 (§5.3): the MuJoCo 7-DoF key insertion — UST, the PM-based "
        "curricula with a separate 7-input PMN (SG by central differences with Δ = 0.03 rad, "
        "1000 proposals every l = 2 iterations; TPG at η = 1.0) and RC (its key constants come "
        "with the task: N_new 600, N_old 300, T_B 50, M 10000). Evaluation: the fixed 100 "
        "evaluation starts, one rollout each.",
        methods={
            # UST ignores J; a PMN is still fit for its maps (a PMM needs cells, which a
            # finite start set has not)
            "ust": {"curriculum": "ust", "performance": "pmn"},
            "sg-pmn": {"curriculum": "sg", "performance": "pmn"},
            "tpg-pmn": {
                "curriculum": "tpg",
                "performance": "pmn",
                "selector_options": {"temperature": 1.0},
            },
            "spcrl-pmn": {"curriculum": "spcrl", "performance": "pmn"},
            "rc": {"curriculum": "rc", "performance": "pmm"},
        },
        common=_KEY_COMMON,
        paper_seeds=10,
        paper_iterations=4000,
        # The paper's budget: 4000 iterations × 17.4 s ≈ 19 h per run on 2026-12-20's machine,
        # × 5.3–8.5 s ≈ 6–9 h on 2026-12-25's (fig8-400, two runs at a time); 50 runs ≈ 400
        # core-hours or more: a cluster's job.
        default_seeds=10,
        default_iterations=4000,
    ),
    "fig8-reduced": Preset(
        name="fig8-reduced",
        description="Paper Fig. 8 (§5.3) within about two hours on two cores: UST against SG PMN "
        "on the key insertion, fig8's settings, 2 seeds and a short run.",
        methods={
            # UST ignores J; a PMN is still fit for its maps (a PMM needs cells, which a
            # finite start set has not)
            "ust": {"curriculum": "ust", "performance": "pmn"},
            "sg-pmn": {"curriculum": "sg", "performance": "pmn"},
        },
        common=_KEY_COMMON,
        paper_seeds=10,
        paper_iterations=4000,
        default_seeds=2,
        # 2 methods × 2 seeds × 200 iterations (10 M env steps per run, 5 % of the paper's
        # 200 M) ≈ 1.9 h with 2 workers at 17.4 s per iteration (it took 1 h 56 min), ≈ 1.1 h
        # on the faster machine: it fits in one session here
        default_iterations=200,
    ),
    "goal-cell": Preset(
        name="goal-cell",
        description="Ablation (ours): SG PMM as released, whose goal cell reads 0 because the "
        "goal is always terminal, against SG PMM with the goal cell pinned to J = 1.",
        methods={
            "sg-pmm": {"curriculum": "sg", "performance": "pmm"},
            "sg-pmm-goal1": {
                "curriculum": "sg",
                "performance": "pmm",
                "performance_options": {"goal_value": 1.0},
            },
        },
        common={"task": "maze-discrete"},
        paper_seeds=0,
        paper_iterations=0,
    ),
    "tpg-gains": Preset(
        name="tpg-gains",
        description="Ablation (ours): TPG PMM on the continuous maze with positive gains only "
        "(the paper's footnote 2; fig5a's runs) against a Boltzmann over every free cell's "
        "gain, which keeps cells that no recent trajectory visited (gain 0) in play.",
        methods={
            "tpg-pmm": {"curriculum": "tpg", "performance": "pmm"},
            "tpg-pmm-all": {
                "curriculum": "tpg",
                "performance": "pmm",
                "selector_options": {"positive_only": False},
            },
        },
        common={"task": "maze-continuous"},
        paper_seeds=0,
        paper_iterations=0,
    ),
    "long": Preset(
        name="long",
        description="UST against SG PMM at the paper's full length (5000 iterations).",
        methods={
            "ust": {"curriculum": "ust", "performance": "pmm"},
            "sg-pmm": {"curriculum": "sg", "performance": "pmm"},
        },
        common={"task": "maze-discrete"},
        default_seeds=2,
        default_iterations=5000,
    ),
}


#: The generated mazes of the ``generality`` preset: (kind, size, maze seed, goal rule), three
#: per kind, each maze from its own seed so that instances vary within a kind. Goal placement is
#: a factor: a corner, a corridor's dead end and the deepest open space ("room"; in a one-cell
#: corridor maze the cell nearest the centre); the rooms kind has no dead ends, so it takes a
#: second corner instead. Sizes keep every free cell within the horizon T = 100 of the goal
#: (largest path distance 67–92 steps); a perfect maze of 21 × 15 would put cells 144 steps
#: away, where no start can ever succeed.
GENERALITY_MAZES = (
    ("perfect", "17x13", 1, "corner"),
    ("perfect", "17x13", 2, "dead-end"),
    ("perfect", "17x13", 3, "room"),
    ("braided", "21x15", 1, "corner"),
    ("braided", "21x15", 2, "dead-end"),
    ("braided", "21x15", 3, "room"),
    ("rooms", "21x15", 1, "corner"),
    ("rooms", "21x15", 2, "corner"),
    ("rooms", "21x15", 3, "room"),
    ("open", "21x15", 1, "corner"),
    ("open", "21x15", 4, "dead-end"),  # seed 2 makes an open field without dead ends
    ("open", "21x15", 3, "room"),
)
#: The curricula every generated maze is trained with.
GENERALITY_METHODS: dict[str, dict[str, object]] = {
    "ust": {"curriculum": "ust", "performance": "pmm"},
    "sg-pmm": {"curriculum": "sg", "performance": "pmm"},
    "tpg-pmm-all": {
        "curriculum": "tpg",
        "performance": "pmm",
        "selector_options": {"positive_only": False},
    },
    "gs-pmm": {"curriculum": "gs", "performance": "pmm"},
}
#: The success-rule factor: UST and SG PMM again on the corner-goal mazes with the rule
#: ``stay`` (a bump into a wall while on the goal succeeds), the rule that changed SG's gain on
#: a one-cell corridor maze before (issue 15).
GENERALITY_STAY_METHODS = ("ust", "sg-pmm")


def _generality_methods() -> dict[str, dict[str, Any]]:
    methods: dict[str, dict[str, Any]] = {}
    for kind, size, seed, goal in GENERALITY_MAZES:
        spec = f"gen:{kind}:{size}:{seed}:{goal}"
        for rule in ("enter", "stay"):
            if rule == "stay" and goal != "corner":
                continue
            names = GENERALITY_METHODS if rule == "enter" else GENERALITY_STAY_METHODS
            for name in names:
                settings = dict(GENERALITY_METHODS[name])
                settings["task_options"] = {"layout": spec, "success_rule": rule}
                suffix = "" if rule == "enter" else "-stay"
                methods[f"{kind}-{seed}-{goal}{suffix}.{name}"] = settings
    return methods


PRESETS["generality"] = Preset(
    name="generality",
    description="Study (ours, beyond the paper): UST, SG PMM, TPG PMM over all gains and GS PMM "
    "on 12 generated discrete mazes (perfect, braided, rooms, open; goals in a corner, at a "
    "dead end, in open space), plus UST and SG PMM with the success rule 'stay' on the "
    "corner-goal mazes. Report per maze with 'startcurriculum maze report'.",
    methods=_generality_methods(),
    common={"task": "maze-discrete"},
    paper_seeds=0,
    paper_iterations=0,
    default_seeds=3,
    default_iterations=1000,
    report="mazes",
)


#: The start-curriculum benchmark: generated discrete mazes split into a tuning set, on which
#: a default is chosen, and a test set it is reported on (docs/benchmark.md). The tuning set is
#: the ``generality`` study's 12 mazes (maze seeds 1–4); the test set takes the same kinds and
#: goal rules from maze seeds 101–105, one maze of each kind smaller (easier, where uniform
#: starts do well), plus the paper's own maze. Every free cell lies within T = 100 steps of the
#: goal (largest path distances 23–98).
BENCHMARK_TUNING_MAZES = GENERALITY_MAZES
BENCHMARK_TEST_MAZES = (
    ("perfect", "13x9", 101, "corner"),
    ("perfect", "17x13", 105, "dead-end"),  # 102–104 put cells beyond the horizon
    ("perfect", "17x13", 103, "room"),
    ("braided", "15x11", 101, "corner"),
    ("braided", "21x15", 102, "dead-end"),
    ("braided", "21x15", 103, "room"),
    ("rooms", "15x11", 101, "corner"),
    ("rooms", "21x15", 102, "corner"),
    ("rooms", "21x15", 103, "room"),
    ("open", "15x11", 101, "corner"),
    ("open", "21x15", 102, "dead-end"),
    ("open", "21x15", 103, "room"),
)
#: The curricula of the benchmark's tuning set: the paper's SG PMM, UST, and SG PMM with a
#: share ε of uniform starts (``uniform_share``), the candidates for a robust default.
BENCHMARK_METHODS: dict[str, dict[str, object]] = {
    "ust": {"curriculum": "ust", "performance": "pmm"},
    "sg-pmm": {"curriculum": "sg", "performance": "pmm"},
    "sg-pmm-u0.25": {"curriculum": "sg", "performance": "pmm", "uniform_share": 0.25},
    "sg-pmm-u0.5": {"curriculum": "sg", "performance": "pmm", "uniform_share": 0.5},
    # ε following the PMM's mean Ĵ (``benchmark-adaptive``)
    "sg-pmm-uadaptive": {"curriculum": "sg", "performance": "pmm", "uniform_share": "adaptive"},
    # the methods since the paper (``benchmark-newer``), each at its authors' defaults
    "learnability-pmm": {"curriculum": "learnability", "performance": "pmm"},
    "sg-graph-pmm": {"curriculum": "sg-graph", "performance": "pmm"},
    "alp-gmm": {"curriculum": "alp-gmm", "performance": "pmm"},
    "demo-reverse": {"curriculum": "demo-reverse", "performance": "pmm"},
    "plr": {"curriculum": "plr", "performance": "pmm"},
    "vds": {"curriculum": "vds", "performance": "pmm"},
    # the candidate causes of SG's losses on easy mazes (``benchmark-causes``), one at a time
    "sg-pmm-keep": {
        "curriculum": "sg",
        "performance": "pmm",
        "performance_options": {"unvisited": "keep"},
    },
    # evaluated every 5th update: the same iterations as the others' every update
    "sg-pmm-l1": {"curriculum": "sg", "performance": "pmm", "update_every": 1, "eval_every": 5},
    "sg-pmm-full-one-sided": {
        "curriculum": "sg",
        "performance": "pmm",
        "selector_options": {"half_one_sided": False},
    },
    # the first l iterations' starts uniform over the free cells instead of the goal cell
    "sg-pmm-init-uniform": {"curriculum": "sg", "performance": "pmm", "initial_starts": "uniform"},
}


#: The test set's curricula: UST, the paper's SG PMM, and SG PMM with the share of uniform
#: starts chosen on the tuning set, ε = 0.5 (docs/benchmark.md).
BENCHMARK_TEST_METHODS = ("ust", "sg-pmm", "sg-pmm-u0.5")
#: The tuning set's curricula: UST, SG PMM and its +0.5 UST variant, the newer methods
BENCHMARK_TUNING_METHODS = ("ust", "sg-pmm", "sg-pmm-u0.25", "sg-pmm-u0.5")
#: ``benchmark-newer``: the methods since the paper on the tuning set, beside UST, SG PMM and
#: the default (whose runs equal benchmark-tuning's: copy them in to skip their cost)
BENCHMARK_NEWER_METHODS = (
    "ust", "sg-pmm", "sg-pmm-u0.5", "learnability-pmm", "sg-graph-pmm", "alp-gmm",
    "demo-reverse", "plr", "vds",
)  # fmt: skip
#: ``benchmark-causes``: why SG loses to UST on easy mazes, one candidate cause at a time
#: (docs/benchmark.md): the PMM's unvisited cells keeping their value instead of reading 0,
#: a curriculum update every iteration instead of every l = 5, SG's one-sided differences at
#: walls without the ½, the first starts uniform instead of at the goal; beside UST and SG
#: PMM, whose runs equal benchmark-tuning's
BENCHMARK_CAUSES_METHODS = (
    "ust", "sg-pmm", "sg-pmm-keep", "sg-pmm-l1", "sg-pmm-full-one-sided", "sg-pmm-init-uniform",
)  # fmt: skip
#: ``benchmark-adaptive``: the adaptive share ε = mean Ĵ against the fixed ε = 0.5 on the tuning
#: set, beside UST and SG PMM (all three runs equal benchmark-tuning's: copy them in)
BENCHMARK_ADAPTIVE_METHODS = ("ust", "sg-pmm", "sg-pmm-u0.5", "sg-pmm-uadaptive")


def _benchmark_methods(
    mazes: tuple[tuple[Any, ...], ...], paper: bool, methods: tuple[str, ...]
) -> dict[str, dict[str, Any]]:
    """Every method on every maze: (kind, size, seed, goal) or, for a slippery discrete maze,
    (kind, size, seed, goal, slip); plus the paper's maze where ``paper``."""
    options_of: dict[str, dict[str, Any]] = {}
    for kind, size, seed, goal, *slip in mazes:
        name = f"{kind}-{seed}-{goal}" + (f"-slip{slip[0]:.3g}" if slip and slip[0] else "")
        options = {"layout": f"gen:{kind}:{size}:{seed}:{goal}", "success_rule": "enter"}
        options_of[name] = {**options, **({"slip": slip[0]} if slip else {})}
    if paper:
        options_of["paper"] = {"layout": None, "success_rule": "enter"}  # the maze's own
    grid: dict[str, dict[str, Any]] = {}
    for name, options in options_of.items():
        for method in methods:
            grid[f"{name}.{method}"] = {**BENCHMARK_METHODS[method], "task_options": dict(options)}
    return grid


for _split, _mazes, _paper, _methods, _what in (
    (
        "tuning",
        BENCHMARK_TUNING_MAZES,
        False,
        BENCHMARK_TUNING_METHODS,
        "UST, SG PMM and SG PMM with 25 % and 50 % uniform starts on the 12 mazes of the "
        "generality study (seeds 1–4)",
    ),
    (
        "test",
        BENCHMARK_TEST_MAZES,
        True,
        BENCHMARK_TEST_METHODS,
        "UST, SG PMM and the default chosen on the tuning set, SG PMM with 50 % uniform starts, "
        "on 12 other generated mazes (seeds 101–105) and the paper's",
    ),
    (
        "newer",
        BENCHMARK_TUNING_MAZES,
        False,
        BENCHMARK_NEWER_METHODS,
        "the methods since the paper (learnability, SG on a graph, ALP-GMM, reverse along a "
        "demonstration, PLR, VDS) beside UST, SG PMM and SG PMM +0.5 UST on the tuning set's 12 "
        "mazes",
    ),
    (
        "causes",
        BENCHMARK_TUNING_MAZES,
        False,
        BENCHMARK_CAUSES_METHODS,
        "why SG loses to uniform starts on easy mazes, one candidate cause at a time: SG PMM "
        "with unvisited cells keeping their value, with an update every iteration, with "
        "full one-sided differences at walls, and with uniform starts before its first "
        "update, beside UST and SG PMM on the tuning set's 12 mazes",
    ),
    (
        "adaptive",
        BENCHMARK_TUNING_MAZES,
        False,
        BENCHMARK_ADAPTIVE_METHODS,
        "SG PMM with an adaptive share of uniform starts (ε = the PMM's mean Ĵ at each update) "
        "beside the fixed ε = 0.5, SG PMM and UST on the tuning set's 12 mazes",
    ),
):
    PRESETS[f"benchmark-{_split}"] = Preset(
        name=f"benchmark-{_split}",
        description=f"The start-curriculum benchmark's {_split} set (ours, beyond the paper): "
        f"{_what}. Leaderboard with 'startcurriculum maze report'; docs/benchmark.md.",
        methods=_benchmark_methods(_mazes, _paper, _methods),
        common={"task": "maze-discrete"},
        paper_seeds=0,
        paper_iterations=0,
        default_seeds=5 if _split == "test" else 3,
        default_iterations=1000,
        report="mazes",
    )


#: FrozenLake-style lakes (``gen:frozen``: holes end an episode as a failure, no walls), with
#: and without slip, none of them seen while the default was chosen: the benchmark's check on
#: a kind of task it was not tuned on (docs/benchmark.md). (kind, size, seed, goal, slip);
#: 2/3 is FrozenLake's slippery ice.
BENCHMARK_FROZEN_LAKES = (
    ("frozen", "8x8", 101, "corner", 0.0),
    ("frozen", "8x8", 102, "corner", 2 / 3),
    ("frozen", "12x12", 103, "corner", 0.0),
    ("frozen", "12x12", 104, "corner", 1 / 3),
)


PRESETS["benchmark-frozen"] = Preset(
    name="benchmark-frozen",
    description="The start-curriculum benchmark on FrozenLake-style lakes (ours, beyond the "
    "paper): UST, SG PMM and SG PMM with 50 % uniform starts on 4 generated lakes (holes end "
    "an episode as a failure; two with slip), a kind of task the default was not tuned on. "
    "Leaderboard with 'startcurriculum maze report'; docs/benchmark.md.",
    methods=_benchmark_methods(BENCHMARK_FROZEN_LAKES, False, BENCHMARK_TEST_METHODS),
    common={"task": "maze-discrete"},
    paper_seeds=0,
    paper_iterations=0,
    default_seeds=5,
    default_iterations=1000,
    report="mazes",
)


#: The point G-maze at a reduced budget (a third of the paper's 1,500 iterations), the
#: benchmark's continuous MuJoCo task: UST, the paper's SG PMM and the default, on the fig6a
#: preset's settings (the same configs as fig6a's UST and SG PMM but for the length).
PRESETS["benchmark-point"] = Preset(
    name="benchmark-point",
    description="The start-curriculum benchmark on the MuJoCo point G-maze at a reduced "
    "budget (ours, beyond the paper): UST, SG PMM and SG PMM with 50 % uniform starts on "
    "fig6a's settings. docs/benchmark.md.",
    methods={
        "ust": dict(PRESETS["fig6a"].methods["ust"]),
        "sg-pmm": dict(PRESETS["fig6a"].methods["sg-pmm"]),
        "sg-pmm-u0.5": {**PRESETS["fig6a"].methods["sg-pmm"], "uniform_share": 0.5},
    },
    common=dict(PRESETS["fig6a"].common),
    paper_seeds=0,
    paper_iterations=0,
    default_seeds=3,
    default_iterations=500,
)


#: The point-maze factor study (issue "why RC beats SG on the point maze"): SG PMM and RC on
#: fig6a's settings, then one factor changed at a time. Cell size 0.5 (the paper's map has
#: 0.25; on a map SG's probe is one cell, so this is also SG's probe step; the first starts'
#: four cells around the goal grow with it, from 0.5 × 0.5 to 1 × 1) with 4 evaluation
#: rollouts per cell, so that every run evaluates 528 episodes uniform over the same region;
#: the PMM's unvisited cells keeping their value; SG's full one-sided differences at walls;
#: a success radius of 1.0 (paper: 0.5); a bootstrapped horizon (ours: terminal); batch 10,000
#: (paper: 20,000). Where a factor changes what RC trains on (the task or the learner, not
#: the PMM and SG), RC gets it too.
_POINT_SG = PRESETS["fig6a"].methods["sg-pmm"]
_POINT_RC = PRESETS["fig6a"].methods["rc"]
_POINT_FACTORS: dict[str, dict[str, object]] = {
    "tol1.0": {"task_options": {"goal_tolerance": 1.0}},
    "bootstrap": {"task_options": {"horizon_terminal": False}},
    "batch10k": {"trpo": {"batch_size": 10000}},
}
PRESETS["point-factors"] = Preset(
    name="point-factors",
    description="Why RC beats SG PMM on the point G-maze (ours): SG PMM and RC on fig6a's "
    "settings, then one factor at a time (cell size 0.5, unvisited cells keep their value, "
    "SG's full one-sided differences, success radius 1.0, a bootstrapped horizon, batch "
    "10,000; RC too where the factor changes what RC trains on). docs/results.md.",
    methods={
        "sg-pmm": dict(_POINT_SG),
        "rc": dict(_POINT_RC),
        "sg-pmm-cell0.5": {**_POINT_SG, "task_options": {"cell_size": 0.5}, "eval_rollouts": 4},
        "sg-pmm-keep": {**_POINT_SG, "performance_options": {"unvisited": "keep"}},
        "sg-pmm-full-one-sided": {**_POINT_SG, "selector_options": {"half_one_sided": False}},
        **{f"sg-pmm-{name}": {**_POINT_SG, **change} for name, change in _POINT_FACTORS.items()},
        **{f"rc-{name}": {**_POINT_RC, **change} for name, change in _POINT_FACTORS.items()},
    },
    common=dict(PRESETS["fig6a"].common),
    paper_seeds=0,
    paper_iterations=0,
    default_seeds=2,
    default_iterations=500,
    group_by=(
        "task_options.cell_size",
        "performance_options.unvisited",
        "selector_options.half_one_sided",
        "task_options.goal_tolerance",
        "task_options.horizon_terminal",
        "trpo.batch_size",
    ),
)


#: The paper's footnote 3 on the point maze (SG PMM clearly ahead of SG PMN there too, as in
#: Fig. 3): SG with TRPO's critic as the PM network, probed at zero velocity, as fig3's SG PMN
#: on the continuous maze, on fig6a's settings. Δ: fig3's Δ = 1 is one map cell of the
#: continuous maze; here one cell is 0.25 (ours: the paper gives no Δ for the point mass).
#: Its SG PMM runs of the same length are point-factors' (the same pinned commit).
PRESETS["point-pmn"] = Preset(
    name="point-pmn",
    description="The paper's footnote 3 (§5.2.5, ours to run): SG with TRPO's critic as PMN on "
    "the point G-maze (fig6a's settings, Δ = 0.25, one map cell), beside point-factors' SG "
    "PMM. docs/results.md.",
    methods={
        "sg-pmn": {
            "curriculum": "sg",
            "performance": "critic",
            "selector_options": {"delta": 0.25},
        },
    },
    common=dict(PRESETS["fig6a"].common),
    paper_seeds=0,
    paper_iterations=0,
    default_seeds=2,
    default_iterations=500,
)


#: The benchmark's default (SG PMM with 50 % uniform starts) on the point G-maze with the map
#: cell that the factor study names (0.5 instead of the paper's 0.25, with 4 evaluation
#: rollouts a cell as point-factors' sg-pmm-cell0.5), beside benchmark-point's default at 0.25
#: and UST: does a coarser map also lift the default, which falls below UST there?
PRESETS["point-cells"] = Preset(
    name="point-cells",
    description="The benchmark's default (SG PMM + 50 % uniform starts) on the point G-maze "
    "with map cells of 0.5 instead of 0.25 (ours), beside benchmark-point. docs/benchmark.md.",
    methods={
        "sg-pmm-u0.5-cell0.5": {
            **PRESETS["benchmark-point"].methods["sg-pmm-u0.5"],
            "task_options": {"cell_size": 0.5},
            "eval_rollouts": 4,
        },
    },
    common=dict(PRESETS["fig6a"].common),
    paper_seeds=0,
    paper_iterations=0,
    default_seeds=4,
    default_iterations=500,
    group_by=("task_options.cell_size",),
)


def get_preset(name: str) -> Preset:
    try:
        return PRESETS[name]
    except KeyError:
        raise UserError(f"unknown preset {name!r}; valid are: {', '.join(PRESETS)}") from None
