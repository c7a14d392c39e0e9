"""The nine two-robot grid domains of the paper (Fig. 2 and Fig. 4).

A map file (``coordlearn/data/maps/*.txt``) is a header of ``key: value`` lines, a blank line and a
drawing on a doubled lattice: cell (r, c) is the character at line 2r+1, column 2c+1 of the
drawing, and the characters between cells are either open (a space) or a thin wall
(``|`` between horizontal neighbours, ``-`` between vertical ones).  ``coordlearn/data/maps/README.md``
documents the format and where each map comes from.

A :class:`Domain` is the static part of the Dec-MDP of Section III-A: the free cells
(each robot's local state space S_i), the deterministic move table for the four actions, the
two start cells and the two goal cells.  Like Gymnasium's toy-text environments, the
dynamics are a transition table: ``moves[s, a]`` is the cell reached from cell ``s`` by
action ``a`` (``s`` itself when a wall is in the way).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from coordlearn.paths import maps_dir

#: Canonical action order of the move table: North, East, South, West.
ACTIONS: tuple[str, ...] = ("N", "E", "S", "W")
#: Row/column offsets of the actions in :data:`ACTIONS` (row 0 is the top line: north is up).
OFFSETS: tuple[tuple[int, int], ...] = ((-1, 0), (0, 1), (1, 0), (0, -1))

#: The paper's short names, in the order of Tables II and III.
DOMAIN_NAMES: tuple[str, ...] = ("HG", "TTG", "TR", "ISR", "MIT", "PTG", "CIT", "SUNY", "CMU")
SMALL_DOMAINS: tuple[str, ...] = ("HG", "TTG", "TR")
LARGE_DOMAINS: tuple[str, ...] = ("ISR", "MIT", "PTG", "CIT", "SUNY", "CMU")

REQUIRED_KEYS = ("name", "title", "figure", "cells", "goals", "source", "confidence")
CELL_CHARS = set("#.12abG")


class MapError(ValueError):
    """A map file that is malformed or inconsistent; the message names file, line and column."""


@dataclass(frozen=True, eq=False)
class Domain:
    """One grid domain: free cells, move table, starts, goals and provenance.

    Attributes:
        name: The paper's short name (``HG``, ``TTG``, ...).
        height, width: Size of the cell grid.
        coords: ``(N, 2)`` int array, the (row, column) of each free cell; the cell index is
            the robot's local state s_i.
        cell_index: ``(height, width)`` int array, the index of each free cell, -1 if blocked.
        moves: ``(N, 4)`` int array, ``moves[s, a]`` the cell reached from ``s`` by action
            ``a`` in the order of :data:`ACTIONS`; equal to ``s`` when a wall is in the way.
        starts: the start cells of robot 1 and robot 2.
        goals: the goal cells of robot 1 and robot 2 (equal in TTG).
        header: the map file's header (title, figure, source, confidence, notes).
    """

    name: str
    height: int
    width: int
    coords: np.ndarray
    cell_index: np.ndarray
    moves: np.ndarray
    starts: tuple[int, int]
    goals: tuple[int, int]
    header: dict[str, str] = field(default_factory=dict)
    path: Path | None = None

    @property
    def n_cells(self) -> int:
        """N, the number of free cells (|S_i| in the paper's counts)."""
        return int(self.coords.shape[0])

    @property
    def distances(self) -> np.ndarray:
        """``(N, N)`` shortest-path distances in moves between cells (-1 if unreachable)."""
        return _distances(self)

    def cell(self, row: int, col: int) -> int:
        """The index of the free cell at (row, col)."""
        if not (0 <= row < self.height and 0 <= col < self.width) or self.cell_index[row, col] < 0:
            raise ValueError(f"{self.name}: ({row}, {col}) is not a free cell")
        return int(self.cell_index[row, col])

    def with_starts(self, starts: tuple[int, int], goals: tuple[int, int] | None = None) -> "Domain":
        """A copy with other robot cells; in ``swap`` maps the goals follow the starts."""
        if goals is None:
            goals = (starts[1], starts[0]) if self.header.get("goals") == "swap" else self.goals
        return Domain(self.name, self.height, self.width, self.coords, self.cell_index,
                      self.moves, (int(starts[0]), int(starts[1])),
                      (int(goals[0]), int(goals[1])), dict(self.header), self.path)

    def render(self, marks: dict[int, str] | None = None) -> str:
        """The map as text, one character per cell (``#`` blocked), starts and goals marked."""
        marks = dict(marks or {})
        lines = []
        for r in range(self.height):
            row = []
            for c in range(self.width):
                s = int(self.cell_index[r, c])
                if s < 0:
                    row.append("#")
                elif s in marks:
                    row.append(marks[s])
                elif s == self.starts[0]:
                    row.append("1")
                elif s == self.starts[1]:
                    row.append("2")
                elif s == self.goals[0] == self.goals[1]:
                    row.append("G")
                elif s == self.goals[0]:
                    row.append("a")
                elif s == self.goals[1]:
                    row.append("b")
                else:
                    row.append(".")
            lines.append(" ".join(row))
        return "\n".join(lines)

    def describe(self) -> str:
        """A human-readable summary: the map, its size, robot cells and provenance."""
        def rc(s: int) -> str:
            return f"({self.coords[s, 0]}, {self.coords[s, 1]})"

        h = self.header
        parts = [
            f"{self.name}: {h.get('title', '')} ({h.get('figure', '')})",
            f"grid {self.height} x {self.width}, {self.n_cells} free cells, "
            f"{self.n_cells ** 2} joint states",
            f"robot 1: start {rc(self.starts[0])} goal {rc(self.goals[0])}, "
            f"shortest path {self.distances[self.starts[0], self.goals[0]]}",
            f"robot 2: start {rc(self.starts[1])} goal {rc(self.goals[1])}, "
            f"shortest path {self.distances[self.starts[1], self.goals[1]]}",
            "",
            self.render(),
            "",
            f"source: {h.get('source', '')}",
            f"confidence: {h.get('confidence', '')}",
        ]
        if h.get("notes"):
            parts.append(f"notes: {h['notes']}")
        return "\n".join(parts)


def parse_map(text: str, path: str | Path = "<map>") -> Domain:
    """Parse and validate a map file's text (see the module docstring for the format).

    Raises:
        MapError: naming ``path``, the 1-based line and column, and the problem.
    """
    where = str(path)

    def fail(line: int, col: int, msg: str) -> MapError:
        return MapError(f"{where}:{line}:{col}: {msg}")

    lines = text.splitlines()
    header: dict[str, str] = {}
    key_line: dict[str, int] = {}  # 1-based line of each header key, for error messages
    i = 0
    while i < len(lines) and lines[i].strip():
        key, sep, value = lines[i].partition(":")
        if not sep or not key.strip() or " " in key.strip():
            raise fail(i + 1, 1, f"header line is not 'key: value': {lines[i]!r}")
        header[key.strip()] = value.strip()
        key_line[key.strip()] = i + 1
        i += 1
    for key in REQUIRED_KEYS:
        if key not in header:
            raise fail(max(i, 1), 1, f"header lacks the key '{key}'")
    if header["goals"] not in ("marked", "swap"):
        raise fail(key_line["goals"], 1, f"goals must be 'marked' or 'swap', not {header['goals']!r}")
    try:
        declared = int(header["cells"])
    except ValueError:
        raise fail(key_line["cells"], 1, f"cells must be a whole number, not {header['cells']!r}") from None
    first = i + 1  # 0-based index of the drawing's first line
    drawing = [ln.rstrip("\n") for ln in lines[first:]]
    while drawing and not drawing[-1].strip():
        drawing.pop()
    if len(drawing) < 3:
        raise fail(first + 1, 1, "the drawing is missing or shorter than one cell")
    if len(drawing) % 2 == 0:
        raise fail(first + len(drawing), 1, "the drawing needs an odd number of lines (2H+1)")
    width_chars = max(len(ln) for ln in drawing)
    if width_chars % 2 == 0 or width_chars < 3:
        raise fail(first + 1, width_chars, "drawing lines need an odd length (2W+1)")
    grid = [ln.ljust(width_chars) for ln in drawing]
    H, W = (len(grid) - 1) // 2, (width_chars - 1) // 2

    cell_index = -np.ones((H, W), dtype=np.int64)
    coords: list[tuple[int, int]] = []
    marks: dict[str, list[int]] = {ch: [] for ch in "12abG"}
    for r in range(H):
        for c in range(W):
            ch = grid[2 * r + 1][2 * c + 1]
            if ch not in CELL_CHARS:
                raise fail(first + 2 * r + 2, 2 * c + 2, f"unknown cell character {ch!r}")
            if ch != "#":
                cell_index[r, c] = len(coords)
                coords.append((r, c))
                if ch in marks:
                    marks[ch].append(len(coords) - 1)

    def loc(s: int) -> tuple[int, int]:
        r, c = coords[s]
        return first + 2 * r + 2, 2 * c + 2

    n = len(coords)
    if n != declared:
        raise fail(key_line["cells"], 1, f"header declares {declared} cells but the drawing has {n} free cells")
    for robot in "12":
        if len(marks[robot]) != 1:
            raise fail(first + 1, 1, f"robot {robot} needs exactly one start cell, found {len(marks[robot])}")
    starts = (marks["1"][0], marks["2"][0])

    moves = np.empty((n, len(ACTIONS)), dtype=np.int64)
    for s, (r, c) in enumerate(coords):
        for a, (dr, dc) in enumerate(OFFSETS):
            rr, cc = r + dr, c + dc
            target = s
            if 0 <= rr < H and 0 <= cc < W and cell_index[rr, cc] >= 0:
                between = grid[2 * r + 1 + dr][2 * c + 1 + dc]
                if between == " ":
                    target = int(cell_index[rr, cc])
                elif between not in "|-+#":
                    raise fail(first + 2 * r + 2 + dr, 2 * c + 2 + dc,
                               f"unknown wall character {between!r}")
            moves[s, a] = target

    if header["goals"] == "marked":
        if marks["G"]:
            if len(marks["G"]) != 1 or marks["a"] or marks["b"]:
                raise fail(first + 1, 1, "a shared goal 'G' must be the only goal mark")
            goals = (marks["G"][0], marks["G"][0])
        else:
            for g in "ab":
                if len(marks[g]) != 1:
                    raise fail(first + 1, 1, f"goal '{g}' must be marked exactly once, found {len(marks[g])}")
            goals = (marks["a"][0], marks["b"][0])
    else:
        if marks["a"] or marks["b"] or marks["G"]:
            s = (marks["a"] + marks["b"] + marks["G"])[0]
            raise fail(*loc(s), "goals: swap maps must not mark goals")
        goals = (starts[1], starts[0])

    domain = Domain(header["name"], H, W, np.array(coords, dtype=np.int64).reshape(n, 2),
                    cell_index, moves, starts, goals, header, Path(path))
    object.__setattr__(domain, "_key_line", key_line)
    dist = domain.distances
    for robot in (0, 1):
        if dist[starts[robot], goals[robot]] < 0:
            raise fail(*loc(goals[robot]), f"the goal of robot {robot + 1} cannot be reached from its start")
    return domain


@lru_cache(maxsize=None)
def _load_cached(path: str, mtime: float) -> Domain:
    return parse_map(Path(path).read_text(encoding="utf-8"), path)


def load_map(path: str | Path) -> Domain:
    """Load and validate one map file."""
    p = Path(path)
    try:
        return _load_cached(str(p), p.stat().st_mtime)
    except OSError as exc:
        raise MapError(f"{p}: cannot read the map file ({exc.strerror})") from None


def load_domain(name: str) -> Domain:
    """Load a domain by the paper's name (case-insensitive): HG, TTG, TR, ISR, MIT, PTG, CIT, SUNY, CMU."""
    key = name.strip().upper()
    if key not in DOMAIN_NAMES:
        raise KeyError(f"unknown domain {name!r}; choose from {', '.join(DOMAIN_NAMES)}")
    domain = load_map(maps_dir() / f"{key.lower()}.txt")
    if domain.name != key:
        line = domain.__dict__.get("_key_line", {}).get("name", 1)
        raise MapError(f"{domain.path}:{line}:1: the header names {domain.name!r}, expected {key!r}")
    return domain


def _distances(domain: Domain) -> np.ndarray:
    # Breadth-first search from every cell over the move table: the grid is tiny, so the
    # all-pairs matrix is cheap and is cached on the (frozen) domain object.
    cached = domain.__dict__.get("_dist")
    if cached is not None:
        return cached
    n = domain.n_cells
    dist = -np.ones((n, n), dtype=np.int64)
    for src in range(n):
        dist[src, src] = 0
        queue = deque([src])
        while queue:
            s = queue.popleft()
            for t in domain.moves[s]:
                if dist[src, t] < 0:
                    dist[src, t] = dist[src, s] + 1
                    queue.append(int(t))
    dist.setflags(write=False)
    object.__setattr__(domain, "_dist", dist)
    return dist
