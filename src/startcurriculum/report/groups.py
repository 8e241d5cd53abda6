"""What the report's modules share about groups of runs: a method's runs on a task aligned to
their common iterations, its final success, the method behind a variant's label, a colour per
method, and the figure every drawing starts from."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from startcurriculum.report.runs import Run

if TYPE_CHECKING:
    from collections.abc import Sequence

    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

#: The final success of a run averages this many of its last evaluations, smoothing the
#: noise of an estimate from only a few evaluation rollouts.
FINAL_ROWS = 3


@dataclass
class AlignedGroup:
    """The runs of one method on one task, cut to the iterations that all of them reached."""

    task: str
    label: str
    runs: list[Run]
    iterations: np.ndarray  # (k,)
    success: np.ndarray  # (runs, k)
    env_steps: np.ndarray  # (runs, k)
    extra_steps: np.ndarray  # (runs, k)
    #: the part of extra_steps spent on ground-truth maps (0 for runs without one)
    map_steps: np.ndarray  # (runs, k)
    #: the part of extra_steps spent on evaluation (the same for every method)
    eval_steps: np.ndarray  # (runs, k)
    #: success from each group of evaluation starts a task names (``success_rate_<group>``
    #: in metrics.csv, e.g. the key insertion's starts in the lock and above it), for the
    #: groups every run has; NaN where an evaluation drew no start of the group
    groups: dict[str, np.ndarray] = field(default_factory=dict)  # name -> (runs, k)

    @property
    def total_steps(self) -> np.ndarray:
        """Steps the method itself consumed: training plus its own extra rollouts (ground-truth
        maps, random walks, Alice's self-play); evaluation, a measurement, is left out."""
        return self.env_steps + self.extra_steps - self.eval_steps


def align_group(task: str, label: str, runs: list[Run]) -> AlignedGroup | None:
    """Cut runs to the common prefix of their iteration columns; None if they share none."""
    length = min(run.num_rows for run in runs)
    reference = runs[0].metrics["iteration"][:length]
    for run in runs[1:]:
        mismatch = np.flatnonzero(run.metrics["iteration"][:length] != reference)
        if mismatch.size:
            length = int(mismatch[0])
            reference = reference[:length]
    if length == 0:
        return None

    def stack(column: str) -> np.ndarray:
        return np.stack(
            [
                np.asarray(run.metrics[column][:length], dtype=float)
                if column in run.metrics
                else np.zeros(length)
                for run in runs
            ]
        )

    prefix = "success_rate_"
    named = [
        column.removeprefix(prefix)
        for column in runs[0].metrics
        if column.startswith(prefix) and all(column in run.metrics for run in runs)
    ]
    return AlignedGroup(
        task=task,
        label=label,
        runs=runs,
        iterations=np.asarray(reference),
        success=stack("success_rate"),
        env_steps=stack("env_steps"),
        extra_steps=stack("extra_steps"),
        map_steps=stack("truth_steps"),
        eval_steps=stack("eval_steps"),
        groups={name: stack(prefix + name) for name in named},
    )


def final_success(success: np.ndarray) -> np.ndarray:
    """Each run's (row's) final success: its mean over the last FINAL_ROWS evaluations."""
    return success[:, -FINAL_ROWS:].mean(axis=1)


def new_figure(width: float, height: float) -> Figure:
    """A figure on the Agg canvas, outside pyplot: no global backend switch, nothing to close."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def outside_legend(figure: Figure, axes: Axes, fontsize: str | float = "small") -> None:
    """The legend of ``axes``' labelled artists, right of the plots, where it covers no curve
    (the figure's constrained layout makes room for it)."""
    handles, labels = axes.get_legend_handles_labels()
    if handles:
        figure.legend(handles, labels, loc="outside right upper", fontsize=fontsize)


#: Label suffixes that mark a variant of a method — asymmetric dynamics, TPG over all gains, a
#: pinned goal cell, any ``(key=value, …)`` of ``report --group-by`` — drawn in the base
#: method's colour with a dashed line and compared with it in ``variants.md``.
VARIANT_SUFFIX = re.compile(r" \((?:asym|all gains|[^()]*=[^()]*)\)$")


def base_method(label: str) -> str:
    while (match := VARIANT_SUFFIX.search(label)) is not None:
        label = label[: match.start()]
    return label


#: One colour per method, the same in every figure of every report: the paper's methods and
#: the library's, each a colour of its own (those that meet in a figure far apart).
METHOD_COLOURS: dict[str, str] = {
    "UST": "#4d4d4d",
    "SG PMM": "#1f77b4",
    "SG": "#17becf",
    "SG VISITED": "#a6761d",
    "SG PMN": "#393b79",
    "SG PMM +0.5 UST": "#9467bd",
    "SG PMM +0.25 UST": "#c5b0d5",
    "SG PMM +adaptive UST": "#e7298a",
    "SG-graph PMM": "#1b9e77",
    "TPG PMM": "#ff7f0e",
    "TPG": "#a63603",
    "TPG PMN": "#fdae6b",
    "SPCRL PMM": "#2ca02c",
    "SPCRL": "#00441b",
    "SPCRL PMN": "#98df8a",
    "GS": "#bcbd22",
    "GS PMM": "#8c8c00",
    "RC": "#d62728",
    "ASP": "#e377c2",
    "ASP-RC": "#8c564b",
    "SAGG-RIAC": "#7b4173",
    "Learnability PMM": "#e7ba52",
    "ALP-GMM": "#637939",
    "PLR": "#843c39",
    "VDS": "#ce6dbd",
    "Demo reverse": "#969696",
}
#: colours for methods not in the table, none of them in it
_SPARE_COLOURS = (
    "#5254a3", "#b5cf6b", "#e6550d", "#31a354", "#756bb1", "#636363", "#d6616b", "#3182bd",
    "#fd8d3c", "#74c476", "#9e9ac8", "#bd9e39", "#ad494a", "#a55194", "#6b6ecf", "#8ca252",
)  # fmt: skip


#: dash patterns for a method's variants, in the order they are drawn (a factor study draws
#: several variants of one method in its colour; each gets a pattern of its own). Not ":",
#: which a performance profile keeps for a method of one run.
VARIANT_DASHES: tuple[object, ...] = (
    "--", "-.", (0, (6, 2, 1, 2, 1, 2)), (0, (8, 3)), (0, (3, 1, 1, 1)), (0, (2, 2)),
    (0, (4, 1, 4, 1, 1, 1)),
)  # fmt: skip


def line_styles(labels: list[str]) -> dict[str, object]:
    """A solid line for each method, and for each of its variants the next of
    :data:`VARIANT_DASHES` (counted per method, cycling), so that variants sharing a colour
    stay apart."""
    seen: dict[str, int] = {}
    styles: dict[str, object] = {}
    for label in labels:
        base = base_method(label)
        if base == label:
            styles[label] = "-"
            continue
        k = seen.get(base, 0)
        seen[base] = k + 1
        styles[label] = VARIANT_DASHES[k % len(VARIANT_DASHES)]
    return styles


def markdown_table(header: Sequence[str], lines: Sequence[Sequence[str]]) -> str:
    """A markdown table: the header row, its rule and one row per line, each ending in a
    newline."""
    rows = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    rows += ["| " + " | ".join(line) + " |" for line in lines]
    return "\n".join(rows) + "\n"


def method_colours(labels: list[str]) -> dict[str, object]:
    """A colour per method label, the same in every figure: :data:`METHOD_COLOURS` for the
    methods it names, else one of the spare colours chosen by a hash of the name (so also
    fixed), moved on to the next free one where two methods of the same figure would share
    it. A variant (:data:`VARIANT_SUFFIX`) has its base method's colour, so that Fig. 5b reads
    as pairs."""
    import zlib

    bases = list(dict.fromkeys(base_method(label) for label in labels))
    colour: dict[str, str] = {
        base: METHOD_COLOURS[base] for base in bases if base in METHOD_COLOURS
    }
    taken = set(colour.values())
    for base in bases:
        if base in colour:
            continue
        start = zlib.crc32(base.encode("utf-8")) % len(_SPARE_COLOURS)
        ring = [
            _SPARE_COLOURS[(start + k) % len(_SPARE_COLOURS)] for k in range(len(_SPARE_COLOURS))
        ]
        colour[base] = next((c for c in ring if c not in taken), ring[0])
        taken.add(colour[base])
    return {label: colour[base_method(label)] for label in labels}
