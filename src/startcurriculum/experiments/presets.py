"""The paper's experiments as named grids over the one training loop (no per-method scripts).

A preset is a list of method variants — partial :class:`TrainConfig` settings — and the
budget the paper used, so that a report can state ours next to theirs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from startcurriculum.errors import UserError


@dataclass(frozen=True)
class Preset:
    name: str
    description: str
    #: method slug → TrainConfig fields that define the method
    methods: dict[str, dict[str, Any]]
    #: TrainConfig fields shared by every run of the preset
    common: dict[str, Any] = field(default_factory=dict)
    paper_seeds: int = 10
    paper_iterations: int = 5000
    default_seeds: int = 5
    default_iterations: int = 2000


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
        common={"task": "maze-continuous", "asymmetric": True},
    ),
    "goal-cell": Preset(
        name="goal-cell",
        description="Ablation (ours): SG PMM as released, whose goal cell reads 0 because the "
        "goal is always terminal, against SG PMM with the goal cell pinned to J = 1.",
        methods={
            "sg-pmm": {"curriculum": "sg", "performance": "pmm"},
            "sg-pmm-goal1": {"curriculum": "sg", "performance": "pmm", "pmm_goal_value": 1.0},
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
            "tpg-pmm-all": {"curriculum": "tpg", "performance": "pmm", "tpg_positive_only": False},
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


def get_preset(name: str) -> Preset:
    try:
        return PRESETS[name]
    except KeyError:
        raise UserError(f"unknown preset {name!r}; valid are: {', '.join(PRESETS)}") from None
