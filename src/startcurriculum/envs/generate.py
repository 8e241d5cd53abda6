"""Generated maze layouts in five kinds, and the statistics that describe a layout.

Every maze is a :class:`~startcurriculum.envs.layout.MazeLayout` of ``width × height`` layout
cells (what ``--layout`` reads; the outside of the grid counts as wall, so there is no border
row), deterministic from ``numpy.random.default_rng(seed)``, and passes
:func:`~startcurriculum.envs.layout.parse_layout`'s checks (every free cell reaches the goal).

Kinds:

- ``perfect``: a randomized depth-first search (recursive backtracker) on the lattice of cells at
  even coordinates, opening the wall cell between two lattice cells when it steps between them.
  One path between any two free cells (the free cells form a tree); many dead ends. Odd sizes.
- ``braided``: the ``perfect`` maze of the same seed, then each of its dead ends, in a random
  order, is opened into a loop with probability :data:`BRAID` (a wall towards a lattice
  neighbour is removed, preferring one that is itself a dead end), if it is still a dead end.
  Few dead ends, many loops. Odd sizes.
- ``rooms``: recursive division: the region is split by a wall line at an odd coordinate with one
  door at an even one, the longer side first, until no side is longer than :data:`ROOM_MAX`;
  rooms are 3 to ``ROOM_MAX`` cells wide, joined by one-cell doors as a tree. Odd sizes.
- ``open``: a free field with rectangular obstacles (sides 1 to 3) dropped at random until
  :data:`OBSTACLE_FRACTION` of the cells are wall; free cells cut off from the largest free area
  are then walled in. Any size of at least 3 × 3.
- ``frozen``: FrozenLake's lake (Gymnasium's ``generate_random_map``): no walls, each cell a
  hole with probability :data:`HOLE_FRACTION` (never the bottom-right corner), redrawn until the
  corner's 4-connected area of frozen cells holds at least half of them; frozen cells cut off
  from it become holes too, so every start reaches the goal. Holes end an episode as a failure
  in the discrete maze (:mod:`startcurriculum.envs.grid.discrete_maze`); the other tasks refuse
  them. Any size of at least 3 × 3.

Goal rules (``goal=``), each defined for every kind:

- ``corner`` (the default for every kind, so that kinds compare at one rule): the free cell
  nearest (Manhattan) the bottom-right corner ``(width - 1, 0)``.
- ``dead-end``: the dead end (a free cell with exactly one free 4-neighbour) farthest, by path,
  from the free cell nearest the layout's centre. A layout without a dead end is a UserError.
- ``room``: the free cell deepest in open space: the largest clearance (Chebyshev distance to
  the nearest wall, the outside counting as wall), i.e. the centre of the biggest room or open
  area; in a one-cell-corridor maze every cell ties and it is the cell nearest the centre.

Ties always go to the cell nearest the layout's centre (squared Euclidean), then smallest x,
then smallest y.

A generated maze needs no file: ``--layout gen:KIND:WxH:SEED[:GOAL]`` (e.g.
``gen:perfect:21x15:3:dead-end``) builds it wherever a layout file is read, so a run's
``config.json`` names its maze exactly and the ``generality`` preset ships no layout files.
"""

from __future__ import annotations

import dataclasses
from collections import deque

import numpy as np

from startcurriculum.envs.layout import MazeLayout, parse_layout
from startcurriculum.errors import UserError

KINDS = ("perfect", "braided", "rooms", "open", "frozen")
GOAL_RULES = ("corner", "dead-end", "room")
DEFAULT_GOAL = {kind: "corner" for kind in KINDS}
LATTICE_KINDS = ("perfect", "braided", "rooms")
BRAID = 0.8
ROOM_MAX = 7
OBSTACLE_FRACTION = 0.2
#: FrozenLake's random maps: each cell frozen with probability 0.8
HOLE_FRACTION = 0.2
MIN_SIDE = 3
SPEC_PREFIX = "gen:"
#: the largest maze generated, in cells (a 1000 × 1000 maze); a larger --size is refused
#: rather than left to run for hours and fill memory
MAX_CELLS = 1_000_000

_STEPS = ((1, 0), (-1, 0), (0, 1), (0, -1))


def parse_size(text: str) -> tuple[int, int]:
    """``"WxH"`` → ``(W, H)``; anything else is a :class:`UserError`."""
    parts = text.lower().split("x")
    try:
        width, height = (int(part) for part in parts)
    except ValueError:
        raise UserError(f"size {text!r} is not WxH (two integers, e.g. 29x19)") from None
    return width, height


def check_size(kind: str, width: int, height: int) -> None:
    """Raise a one-line :class:`UserError` unless ``kind`` can be built at this size."""
    if kind not in KINDS:
        raise UserError(f"unknown maze kind {kind!r}; valid are {', '.join(KINDS)}")
    if width < MIN_SIDE or height < MIN_SIDE:
        raise UserError(
            f"size {width}x{height} is too small for the {kind} kind; each side must be at least "
            f"{MIN_SIDE}"
        )
    if width * height > MAX_CELLS:
        raise UserError(
            f"size {width}x{height} has {width * height} cells; at most {MAX_CELLS} are generated"
        )
    if kind in LATTICE_KINDS and (width % 2 == 0 or height % 2 == 0):
        raise UserError(
            f"size {width}x{height}: a {kind} maze needs odd sides (cells at even coordinates, "
            f"walls between), e.g. {width | 1}x{height | 1}"
        )


def generate_maze(
    kind: str, width: int, height: int, seed: int, goal: str | None = None
) -> MazeLayout:
    """A ``kind`` maze of ``width × height`` layout cells from ``seed``, its goal placed by rule
    ``goal`` (default :data:`DEFAULT_GOAL` of the kind). See the module's text for the rules."""
    check_size(kind, width, height)
    rule = DEFAULT_GOAL[kind] if goal is None else goal
    if rule not in GOAL_RULES:
        raise UserError(f"unknown goal rule {rule!r}; valid are {', '.join(GOAL_RULES)}")
    rng = np.random.default_rng(seed)
    if kind == "perfect":
        free = _perfect(width, height, rng)
    elif kind == "braided":
        free = _braid(_perfect(width, height, rng), rng)
    elif kind == "rooms":
        free = _rooms(width, height, rng)
    elif kind == "open":
        free = _open(width, height, rng)
    else:
        holes = _frozen(width, height, rng)
        free = ~holes
    cell = _place_goal(free, rule)
    name = f"{kind}-{width}x{height}-seed{seed}-{rule}"
    layout = MazeLayout(free=free, goal=cell, name=name, holes=~free if kind == "frozen" else None)
    return parse_layout(layout.to_ascii(), name=name)  # the layout checks, once more


def maze_from_spec(text: str) -> MazeLayout:
    """The maze that a ``gen:KIND:WxH:SEED[:GOAL]`` text names; a malformed one is a UserError."""
    parts = text[len(SPEC_PREFIX) :].split(":") if text.startswith(SPEC_PREFIX) else []
    if len(parts) not in (3, 4):
        raise UserError(
            f"generated layout {text!r} is not gen:KIND:WxH:SEED[:GOAL] "
            f"(e.g. gen:perfect:21x15:3:corner; kinds {', '.join(KINDS)}, "
            f"goals {', '.join(GOAL_RULES)})"
        )
    kind, size, seed_text = parts[:3]
    width, height = parse_size(size)
    try:
        seed = int(seed_text)
    except ValueError:
        message = f"generated layout {text!r}: seed {seed_text!r} is not an integer"
        raise UserError(message) from None
    if seed < 0:
        raise UserError(f"generated layout {text!r}: the seed must be 0 or more")
    layout = generate_maze(kind, width, height, seed, goal=parts[3] if len(parts) == 4 else None)
    return dataclasses.replace(layout, name=text)


# --- kinds -------------------------------------------------------------------------------


def _perfect(width: int, height: int, rng: np.random.Generator) -> np.ndarray:
    """Recursive backtracker on the lattice of even (x, y); returns the free mask [x, y]."""
    cw, ch = (width + 1) // 2, (height + 1) // 2
    free = np.zeros((width, height), dtype=bool)
    visited = np.zeros((cw, ch), dtype=bool)
    start = (int(rng.integers(cw)), int(rng.integers(ch)))
    visited[start] = True
    free[2 * start[0], 2 * start[1]] = True
    stack = [start]
    while stack:
        cx, cy = stack[-1]
        options = [
            (cx + dx, cy + dy)
            for dx, dy in _STEPS
            if 0 <= cx + dx < cw and 0 <= cy + dy < ch and not visited[cx + dx, cy + dy]
        ]
        if not options:
            stack.pop()
            continue
        nx, ny = options[int(rng.integers(len(options)))]
        visited[nx, ny] = True
        free[2 * nx, 2 * ny] = True
        free[cx + nx, cy + ny] = True  # the wall cell between (2cx, 2cy) and (2nx, 2ny)
        stack.append((nx, ny))
    return free


def _braid(free: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Open each dead end of a lattice maze into a loop with probability :data:`BRAID`."""
    free = free.copy()
    width, height = free.shape
    cells = [(x, y) for x in range(0, width, 2) for y in range(0, height, 2)]
    dead = [c for c in cells if _free_neighbours(free, c) == 1]
    for index in rng.permutation(len(dead)):
        x, y = dead[int(index)]
        if rng.random() >= BRAID or _free_neighbours(free, (x, y)) != 1:
            continue
        walls = [
            (x + 2 * dx, y + 2 * dy)
            for dx, dy in _STEPS
            if 0 <= x + 2 * dx < width and 0 <= y + 2 * dy < height and not free[x + dx, y + dy]
        ]
        ends = [c for c in walls if _free_neighbours(free, c) == 1]
        pick = ends or walls
        tx, ty = pick[int(rng.integers(len(pick)))]
        free[(x + tx) // 2, (y + ty) // 2] = True
    return free


def _rooms(width: int, height: int, rng: np.random.Generator) -> np.ndarray:
    """Recursive division into rooms of 3..ROOM_MAX cells a side, one door per wall."""
    free = np.ones((width, height), dtype=bool)
    regions = [(0, width - 1, 0, height - 1)]  # inclusive bounds, all even
    while regions:
        x0, x1, y0, y1 = regions.pop()
        w, h = x1 - x0 + 1, y1 - y0 + 1
        if max(w, h) <= ROOM_MAX:
            continue
        vertical = w > h or (w == h and rng.random() < 0.5)
        lo, hi = (x0, x1) if vertical else (y0, y1)
        a0, a1 = (y0, y1) if vertical else (x0, x1)
        wall = lo + 3 + 2 * int(rng.integers((hi - lo - 6) // 2 + 1))  # odd, 3+ cells each side
        door = a0 + 2 * int(rng.integers((a1 - a0) // 2 + 1))  # even
        if vertical:
            free[wall, y0 : y1 + 1] = False
            free[wall, door] = True
            regions += [(x0, wall - 1, y0, y1), (wall + 1, x1, y0, y1)]
        else:
            free[x0 : x1 + 1, wall] = False
            free[door, wall] = True
            regions += [(x0, x1, y0, wall - 1), (x0, x1, wall + 1, y1)]
    return free


def _open(width: int, height: int, rng: np.random.Generator) -> np.ndarray:
    """Rectangular obstacles until OBSTACLE_FRACTION is wall; pockets cut off are walled in."""
    free = np.ones((width, height), dtype=bool)
    target = int(OBSTACLE_FRACTION * width * height)
    for _ in range(4 * width * height):  # a bound; the target is reached long before
        if (~free).sum() >= target:
            break
        w, h = int(rng.integers(1, 4)), int(rng.integers(1, 4))
        x, y = int(rng.integers(width - w + 1)), int(rng.integers(height - h + 1))
        free[x : x + w, y : y + h] = False
    labels = _components(free)
    sizes = np.bincount(labels[free])
    return free & (labels == int(np.argmax(sizes)))


def _frozen(width: int, height: int, rng: np.random.Generator) -> np.ndarray:
    """The holes mask of a FrozenLake-style lake (module docstring)."""
    corner = (width - 1, 0)
    for _ in range(1000):  # a bound; at a fifth of holes the first draw nearly always does
        holes = rng.random((width, height)) < HOLE_FRACTION
        holes[corner] = False
        reached = _bfs(~holes, corner) >= 0
        if reached.sum() * 2 >= (~holes).sum():
            return ~reached
    raise UserError(f"no {width}x{height} frozen lake with a connected half in 1000 draws")


# --- goal rules --------------------------------------------------------------------------


def _place_goal(free: np.ndarray, rule: str) -> tuple[int, int]:
    width, height = free.shape
    cells = np.argwhere(free)
    if rule == "corner":
        score = -(np.abs(cells[:, 0] - (width - 1)) + np.abs(cells[:, 1]))
    elif rule == "dead-end":
        ends = dead_ends(free)[free]
        if not ends.any():
            raise UserError("the maze has no dead end for goal rule 'dead-end'; use corner or room")
        centre = cells[_best(cells, np.zeros(len(cells)), free.shape)]
        distance = _bfs(free, (int(centre[0]), int(centre[1])))[free]
        score = np.where(ends, distance, -1)
    else:
        score = _clearance(free)[free]
    best = cells[_best(cells, score, free.shape)]
    return int(best[0]), int(best[1])


def _best(cells: np.ndarray, score: np.ndarray, shape: tuple[int, int]) -> int:
    """Index of the highest score; ties to the cell nearest the centre, then small x, y."""
    centre = (np.asarray(shape) - 1) / 2
    near = ((cells - centre) ** 2).sum(axis=1)
    return int(np.lexsort((cells[:, 1], cells[:, 0], near, -score))[0])


# --- statistics --------------------------------------------------------------------------


def maze_stats(layout: MazeLayout) -> dict[str, object]:
    """The statistics of a layout, JSON-ready:

    - ``free_cells``: free cells (the goal included);
    - ``mean_distance`` / ``max_distance``: shortest-path steps (4-neighbour moves) to the goal,
      the mean over free cells other than the goal (0 if there are none) and the maximum;
    - ``dead_end_fraction``: free cells with exactly one free 4-neighbour, over free cells;
    - ``mean_corridor_width``: over free cells, the mean side of the largest all-free square
      that contains the cell (1 in a maze of one-cell corridors; k in a k × k room).
    """
    free = layout.free
    distance = _bfs(free, layout.goal)[free]
    others = distance[distance > 0]
    width, height = layout.shape
    return {
        "width": int(width),
        "height": int(height),
        "goal": [int(layout.goal[0]), int(layout.goal[1])],
        "free_cells": int(free.sum()),
        "mean_distance": round(float(others.mean()), 4) if others.size else 0.0,
        "max_distance": int(distance.max()),
        "dead_end_fraction": round(float(dead_ends(free)[free].mean()), 4),
        "mean_corridor_width": round(float(_square_width(free)[free].mean()), 4),
    }


def _free_neighbours(free: np.ndarray, cell: tuple[int, int]) -> int:
    x, y = cell
    width, height = free.shape
    return sum(
        1
        for dx, dy in _STEPS
        if 0 <= x + dx < width and 0 <= y + dy < height and free[x + dx, y + dy]
    )


def _neighbour_counts(free: np.ndarray) -> np.ndarray:
    padded = np.pad(free, 1).astype(int)
    return padded[2:, 1:-1] + padded[:-2, 1:-1] + padded[1:-1, 2:] + padded[1:-1, :-2]


def dead_ends(free: np.ndarray) -> np.ndarray:
    return free & (_neighbour_counts(free) == 1)


def _bfs(free: np.ndarray, source: tuple[int, int]) -> np.ndarray:
    """Steps from ``source`` to every free cell (-1 where unreachable or wall)."""
    width, height = free.shape
    distance = np.full(free.shape, -1, dtype=int)
    distance[source] = 0
    queue = deque([source])
    while queue:
        x, y = queue.popleft()
        for dx, dy in _STEPS:
            nx, ny = x + dx, y + dy
            if 0 <= nx < width and 0 <= ny < height and free[nx, ny] and distance[nx, ny] < 0:
                distance[nx, ny] = distance[x, y] + 1
                queue.append((nx, ny))
    return distance


def _components(free: np.ndarray) -> np.ndarray:
    """4-connected component labels of the free cells (0 on walls, 1.. on free cells)."""
    labels = np.zeros(free.shape, dtype=int)
    count = 0
    for x, y in np.argwhere(free):
        if labels[x, y]:
            continue
        count += 1
        labels[(_bfs(free, (int(x), int(y))) >= 0)] = count
    return labels


def _clearance(free: np.ndarray) -> np.ndarray:
    """Chebyshev distance to the nearest wall or the outside (1 next to a wall, 0 on walls)."""
    clearance = np.zeros(free.shape, dtype=int)
    current = free.copy()
    while current.any():
        clearance += current
        padded = np.pad(current, 1)
        shifted = [
            padded[1 + dx : padded.shape[0] - 1 + dx, 1 + dy : padded.shape[1] - 1 + dy]
            for dx in (-1, 0, 1)
            for dy in (-1, 0, 1)
        ]
        current = np.logical_and.reduce(shifted)
    return clearance


def _square_width(free: np.ndarray) -> np.ndarray:
    """Per cell, the side of the largest all-free square containing it (0 on walls)."""
    width, height = free.shape
    side = np.zeros((width + 1, height + 1), dtype=int)  # largest square with this lower-left
    for x in range(width - 1, -1, -1):
        for y in range(height - 1, -1, -1):
            if free[x, y]:
                side[x, y] = 1 + min(side[x + 1, y], side[x, y + 1], side[x + 1, y + 1])
    best = np.zeros(free.shape, dtype=int)
    for x, y in np.argwhere(free):
        s = side[x, y]
        np.maximum(best[x : x + s, y : y + s], s, out=best[x : x + s, y : y + s])
    return best
