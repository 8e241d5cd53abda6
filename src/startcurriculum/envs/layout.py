"""Maze layouts: ASCII files with ``#`` walls, ``.`` free cells, one ``G`` goal, optional ``S``
(the task's default start: where a Gymnasium ``reset()`` without a start begins), and ``H``
holes (FrozenLake's: a cell the agent can enter, where its episode ends as a failure; the
discrete maze's alone, refused by the other tasks).

The first line of a file is the top row (highest y); x grows to the right. A layout is stored
as a boolean ``free`` mask indexed ``[x, y]`` (the cells an episode may start from: neither wall
nor hole) and a ``holes`` mask of the same shape (None when it has none). Every free cell must
reach the goal without entering a hole.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from startcurriculum.errors import UserError

WALL, FREE, GOAL, START, HOLE = "#", ".", "G", "S", "H"
_VALID = {WALL, FREE, GOAL, START, HOLE}
#: a layout file larger than this is refused unread (a 1000 × 1000 maze has about 1 MB)
MAX_LAYOUT_BYTES = 4 * 1024 * 1024


@dataclass(frozen=True, eq=False)
class MazeLayout:
    """A grid maze: free mask indexed [x, y], the goal cell, an optional start cell and an
    optional holes mask (cells that are neither free nor wall)."""

    free: np.ndarray
    goal: tuple[int, int]
    start: tuple[int, int] | None = None
    name: str = "maze"
    holes: np.ndarray | None = None

    @property
    def has_holes(self) -> bool:
        return self.holes is not None and bool(self.holes.any())

    def require_no_holes(self, task: str) -> MazeLayout:
        """This layout, or a :class:`UserError` if it has holes, which ``task`` has not."""
        if self.has_holes:
            raise UserError(
                f"layout {self.name} has holes ('H'); only the discrete maze (maze-discrete) "
                f"has holes, not {task}"
            )
        return self

    @property
    def shape(self) -> tuple[int, int]:
        return int(self.free.shape[0]), int(self.free.shape[1])

    def to_ascii(self) -> str:
        nx, ny = self.shape
        rows = []
        for y in range(ny - 1, -1, -1):
            row = []
            for x in range(nx):
                if (x, y) == self.goal:
                    row.append(GOAL)
                elif (x, y) == self.start:
                    row.append(START)
                elif self.holes is not None and self.holes[x, y]:
                    row.append(HOLE)
                else:
                    row.append(FREE if self.free[x, y] else WALL)
            rows.append("".join(row))
        return "\n".join(rows) + "\n"


def parse_layout(text: str, name: str = "<layout>") -> MazeLayout:
    """Parse an ASCII layout, raising :class:`UserError` naming the offending line."""
    lines = [line.rstrip("\r") for line in text.split("\n")]
    while lines and not lines[-1].strip():
        lines.pop()
    if lines and not lines[0]:
        raise UserError(f"{name} line 1: empty line; the first line must be the top row")
    if not lines:
        raise UserError(f"{name}: the layout is empty; expected rows of '#', '.', 'G', 'S' and 'H'")
    width = len(lines[0])
    goal: tuple[int, int] | None = None
    goal_line = 0
    start: tuple[int, int] | None = None
    ny = len(lines)
    free = np.zeros((width, ny), dtype=bool)
    holes = np.zeros((width, ny), dtype=bool)
    for number, line in enumerate(lines, start=1):
        if len(line) != width:
            raise UserError(
                f"{name} line {number}: row has {len(line)} characters, the first row has {width}"
            )
        y = ny - number
        for x, char in enumerate(line):
            if char not in _VALID:
                raise UserError(
                    f"{name} line {number}: unknown character {char!r} at column {x + 1}; "
                    "valid are '#' (wall), '.' (free), 'G' (goal), 'S' (start), 'H' (hole)"
                )
            free[x, y] = char not in (WALL, HOLE)
            holes[x, y] = char == HOLE
            if char == GOAL:
                if goal is not None:
                    raise UserError(
                        f"{name} line {number}: a second goal 'G' (the first is on line "
                        f"{goal_line}); a layout has exactly one"
                    )
                goal, goal_line = (x, y), number
            elif char == START:
                if start is not None:
                    raise UserError(f"{name} line {number}: a second start 'S'; at most one")
                start = (x, y)
    if goal is None:
        raise UserError(f"{name}: no goal 'G' in the layout; mark exactly one cell with 'G'")
    unreachable = _cells_unreachable_from(free, goal)
    if unreachable.size:
        x, y = unreachable[0]
        raise UserError(
            f"{name} line {ny - y}: free cell at column {x + 1} cannot reach the goal "
            f"({len(unreachable)} such cells{' without entering a hole' if holes.any() else ''})"
            "; wall them off or connect them"
        )
    return MazeLayout(
        free=free, goal=goal, start=start, name=name, holes=holes if holes.any() else None
    )


def _cells_unreachable_from(free: np.ndarray, goal: tuple[int, int]) -> np.ndarray:
    """Free cells not 4-connected to the goal, as (x, y) rows ordered top line first."""
    seen = np.zeros_like(free)
    seen[goal] = True
    queue = deque([goal])
    nx, ny = free.shape
    while queue:
        x, y = queue.popleft()
        for nbr in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
            if 0 <= nbr[0] < nx and 0 <= nbr[1] < ny and free[nbr] and not seen[nbr]:
                seen[nbr] = True
                queue.append(nbr)
    cells = np.argwhere(free & ~seen)
    return cells[np.lexsort((cells[:, 0], -cells[:, 1]))]


def load_layout(path: str | Path) -> MazeLayout:
    """Read a layout file, or build a generated maze from its ``gen:KIND:WxH:SEED[:GOAL]`` text
    (:mod:`startcurriculum.envs.generate`); a missing or unreadable file is a
    :class:`UserError`."""
    if str(path).startswith("gen:"):
        from startcurriculum.envs.generate import maze_from_spec

        return maze_from_spec(str(path))
    path = Path(path)
    try:
        # a config names the file: only a regular file of layout size is read (not a FIFO,
        # a device or /dev/zero, which would block or fill memory)
        if path.exists() and not path.is_file():
            raise UserError(f"layout file {path} is not a regular file")
        size = path.stat().st_size
        if size > MAX_LAYOUT_BYTES:
            raise UserError(
                f"layout file {path} has {size} bytes; a layout has at most {MAX_LAYOUT_BYTES}"
            )
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UserError(f"layout file {path} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"layout file {path} cannot be read: {exc}") from None
    return parse_layout(text, name=str(path))


def paper_layout() -> MazeLayout:
    """The 30 × 20 maze of the paper's Fig. 1a (475 free cells, goal (25, 1))."""
    text = resources.files("startcurriculum.envs").joinpath("layouts/paper_maze.txt").read_text()
    return parse_layout(text, name="paper_maze")


def resolve_layout(layout: str | Path | MazeLayout | None) -> MazeLayout:
    """None → the paper's maze; a MazeLayout as is; otherwise a file path."""
    if layout is None:
        return paper_layout()
    if isinstance(layout, MazeLayout):
        return layout
    return load_layout(layout)
