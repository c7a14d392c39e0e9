"""The nine two-robot grid domains of the paper (Fig. 2 and Fig. 4).

A map file (``coordlearn/data/maps/*.txt``) is a header of ``key: value`` lines, a blank line
and a drawing on a doubled lattice: cell (r, c) is the character at line 2r+1, column 2c+1 of
the drawing, and the characters between cells are either open (a space) or a thin wall
(``|`` between horizontal neighbours, ``-`` between vertical ones).
``coordlearn/data/maps/README.md`` documents the format and where each map comes from.

A :class:`Domain` is the static part of the Dec-MDP of Section III-A: the free cells
(each robot's local state space S_i), the deterministic move table for the four actions, the
two start cells and the two goal cells.  Like Gymnasium's toy-text environments, the
dynamics are a transition table: ``moves[s, a]`` is the cell reached from cell ``s`` by
action ``a`` (``s`` itself when a wall is in the way).

The loader takes any file a user may point it at: it reads only regular files of at most
:data:`MAX_MAP_BYTES`, decodes them strictly as UTF-8 (one leading byte-order mark is
dropped), and reports every problem as one :class:`MapError` starting ``file:line:col:``.
Loading costs time linear in the file; the all-pairs :attr:`Domain.distances` is built only
when first asked for, and only up to
:data:`~coordlearn.env.distances.MAX_DISTANCE_CELLS` cells.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field, replace
from functools import cached_property, lru_cache
from pathlib import Path

import numpy as np

from coordlearn.env.distances import all_pairs_distances, bfs
from coordlearn.paths import maps_dir
from coordlearn.small_files import FileRefused, read_small_file, stat_small_file

#: Canonical action order of the move table: North, East, South, West.
ACTIONS: tuple[str, ...] = ("N", "E", "S", "W")
#: Row/column offsets of the actions in :data:`ACTIONS` (row 0 is the top line: north is up).
OFFSETS: tuple[tuple[int, int], ...] = ((-1, 0), (0, 1), (1, 0), (0, -1))

#: The paper's short names, in the order of Tables II and III.
DOMAIN_NAMES: tuple[str, ...] = ("HG", "TTG", "TR", "ISR", "MIT", "PTG", "CIT", "SUNY", "CMU")
SMALL_DOMAINS: tuple[str, ...] = ("HG", "TTG", "TR")
LARGE_DOMAINS: tuple[str, ...] = ("ISR", "MIT", "PTG", "CIT", "SUNY", "CMU")

REQUIRED_KEYS = ("name", "title", "figure", "cells", "goals", "source", "confidence")
#: Characters allowed at a cell position of the drawing.
CELL_CHARS = set("#.12abG")
#: Characters allowed everywhere else: between cells, at corners and in the frame.
WALL_CHARS = frozenset(" |-+#")

#: Largest map file the loader reads (the nine maps are under 2 KB).  A bigger file is
#: refused before it is read.
MAX_MAP_BYTES = 1 << 20
#: Largest drawing, in characters once short lines are padded to the longest.  A file under
#: :data:`MAX_MAP_BYTES` can still describe a huge padded rectangle (one long line among many
#: short ones); this bounds the memory of the character grid.
MAX_DRAWING_CHARS = MAX_MAP_BYTES

_LONE_CR = re.compile(r"\r(?!\n)")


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
        path: the map file, if the domain was read from one.
        key_lines: the 1-based file line of each header key, for error messages.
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
    key_lines: dict[str, int] = field(default_factory=dict, repr=False, compare=False)

    @property
    def n_cells(self) -> int:
        """N, the number of free cells (|S_i| in the paper's counts)."""
        return int(self.coords.shape[0])

    @cached_property
    def distances(self) -> np.ndarray:
        """``(N, N)`` shortest-path distances in moves between cells (-1 if unreachable).

        Read-only int64, built on first use (a breadth-first search from every cell) and kept
        on this object by ``functools.cached_property``, which a frozen dataclass without
        slots allows; every field stays frozen.

        Raises:
            ValueError: above :data:`~coordlearn.env.distances.MAX_DISTANCE_CELLS` free
                cells, naming the memory the matrix would need; :meth:`distances_from`
                works on maps of any size.
        """
        return all_pairs_distances(self.moves, f"{self.name} ({self.path or 'no file'})")

    def distances_from(self, source: int) -> np.ndarray:
        """``(N,)`` int64 shortest-path distances in moves from cell ``source`` (-1 if
        unreachable): one breadth-first search, no all-pairs matrix."""
        return np.array(bfs(self.moves.tolist(), int(source)), dtype=np.int64)

    def cell(self, row: int, col: int) -> int:
        """The index of the free cell at (row, col)."""
        if not (0 <= row < self.height and 0 <= col < self.width) or self.cell_index[row, col] < 0:
            raise ValueError(f"{self.name}: ({row}, {col}) is not a free cell")
        return int(self.cell_index[row, col])

    def with_starts(self, starts: tuple[int, int], goals: tuple[int, int] | None = None) -> Domain:
        """A copy with other robot cells; in ``swap`` maps the goals follow the starts.

        The copy shares the (unchanged) cell arrays and move table and has its own header and
        key-line dictionaries; its :attr:`distances` are computed again if asked for.
        """
        if goals is None:
            goals = (starts[1], starts[0]) if self.header.get("goals") == "swap" else self.goals
        return replace(
            self,
            starts=(int(starts[0]), int(starts[1])),
            goals=(int(goals[0]), int(goals[1])),
            header=dict(self.header),
            key_lines=dict(self.key_lines),
        )

    def without_cells(self, cells: tuple[tuple[int, int], ...]) -> Domain:
        """A copy in which the free cells at these (row, col) positions are blocked.

        The other cells keep their order (so their indices shift down past each blocked
        cell), a move into a blocked cell stays where it is (as into any wall), and the
        robots' start and goal cells follow.  For a map whose cell count differs from the
        paper's (MIT: 50 free cells in the recovered map, 49 in the paper's Table III).

        Raises:
            ValueError: a position that is not a free cell, is given twice, or holds a
                robot's start or goal; or free cells that the remaining map cuts off from
                robot 1's start (every cell must stay a state a robot can reach).
        """
        if not cells:
            return self
        gone = [self.cell(int(r), int(c)) for r, c in cells]
        if len(set(gone)) != len(gone):
            raise ValueError(f"{self.name}: a blocked cell is given twice")
        for s in gone:
            if s in self.starts or s in self.goals:
                r, c = (int(x) for x in self.coords[s])
                raise ValueError(f"{self.name}: ({r}, {c}) is a robot's start or goal cell")
        keep = np.ones(self.n_cells, dtype=bool)
        keep[gone] = False
        index = np.full(self.n_cells, -1, dtype=np.int64)
        index[keep] = np.arange(int(keep.sum()), dtype=np.int64)
        old = np.arange(self.n_cells, dtype=np.int64)[:, None]
        # a move into a blocked cell is a move into a wall: the robot stays
        target = np.where(keep[self.moves], self.moves, old)[keep]
        moves = np.ascontiguousarray(index[target])
        coords = np.ascontiguousarray(self.coords[keep])
        cell_index = np.full_like(self.cell_index, -1)
        cell_index[coords[:, 0], coords[:, 1]] = np.arange(coords.shape[0], dtype=np.int64)
        starts = (int(index[self.starts[0]]), int(index[self.starts[1]]))
        goals = (int(index[self.goals[0]]), int(index[self.goals[1]]))
        reached = bfs(moves.tolist(), starts[0])
        if min(reached) < 0:
            r, c = (int(x) for x in coords[reached.index(-1)])
            raise ValueError(f"{self.name}: blocking {list(cells)} cuts ({r}, {c}) off")
        header = dict(self.header, cells=str(coords.shape[0]))
        return replace(
            self,
            coords=coords,
            cell_index=cell_index,
            moves=moves,
            starts=starts,
            goals=goals,
            header=header,
            key_lines=dict(self.key_lines),
        )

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

        def shortest(robot: int) -> int:
            # One search per robot, so that `coordlearn show` works on maps too large for the
            # all-pairs matrix.
            return int(self.distances_from(self.starts[robot])[self.goals[robot]])

        h = self.header
        parts = [
            f"{self.name}: {h.get('title', '')} ({h.get('figure', '')})",
            f"grid {self.height} x {self.width}, {self.n_cells} free cells, "
            f"{self.n_cells**2} joint states",
            f"robot 1: start {rc(self.starts[0])} goal {rc(self.goals[0])}, "
            f"shortest path {shortest(0)}",
            f"robot 2: start {rc(self.starts[1])} goal {rc(self.goals[1])}, "
            f"shortest path {shortest(1)}",
            "",
            self.render(),
            "",
            f"source: {h.get('source', '')}",
            f"confidence: {h.get('confidence', '')}",
        ]
        if h.get("notes"):
            parts.append(f"notes: {h['notes']}")
        return "\n".join(parts)


def _shown(text: str, limit: int = 60) -> str:
    """``repr`` of a piece of the file, cut short: an error message stays one readable line."""
    return repr(text) if len(text) <= limit else f"{text[:limit]!r}... ({len(text)} characters)"


def _line_col(text: str, pos: int) -> tuple[int, int]:
    """1-based line and column of character ``pos`` of ``text`` (lines end at ``\\n``)."""
    return text.count("\n", 0, pos) + 1, pos - text.rfind("\n", 0, pos)


def parse_map(text: str, path: str | Path = "<map>") -> Domain:
    """Parse and validate a map file's text (see the module docstring for the format).

    Lines end at ``\\n`` (a ``\\r`` before it is dropped); one leading byte-order mark is
    dropped; trailing spaces and tabs at the end of a drawing line are ignored, and a line
    shorter than the longest reads as if padded with spaces.  Columns count characters from 1.

    Raises:
        MapError: naming ``path``, the 1-based line and column, and the problem.
    """
    where = str(path)

    def fail(line: int, col: int, msg: str) -> MapError:
        return MapError(f"{where}:{line}:{col}: {msg}")

    if text.startswith("\ufeff"):
        text = text[1:]  # one byte-order mark, as some editors write; columns count after it
    # A NUL means binary (or UTF-16) data; a second byte-order mark or carriage returns
    # without line feeds would otherwise end in a puzzling "header lacks the key ...".
    lone_cr = _LONE_CR.search(text)
    found = [
        (pos, msg)
        for pos, msg in (
            (text.find("\x00"), "not UTF-8 text (byte 0x00, a NUL)"),
            (
                text.find("\ufeff"),
                "a byte-order mark (U+FEFF) inside the text; only one, at the start, is allowed",
            ),
            (
                lone_cr.start() if lone_cr else -1,
                "a carriage return without a line feed; lines must end in '\\n' or '\\r\\n'",
            ),
        )
        if pos >= 0
    ]
    if found:
        pos, msg = min(found)
        raise fail(*_line_col(text, pos), msg)

    # Split at "\n" only (not str.splitlines, which also breaks at \f, \x1c, \u2028, ...), so
    # that line numbers are those of editors and of the byte-level checks in load_map.
    lines = text.split("\n")
    if text.endswith("\n"):
        lines.pop()
    lines = [ln[:-1] if ln.endswith("\r") else ln for ln in lines]
    header: dict[str, str] = {}
    key_lines: dict[str, int] = {}  # 1-based line of each header key, for error messages
    i = 0
    while i < len(lines) and lines[i].strip():
        key, sep, value = lines[i].partition(":")
        if not sep or not key.strip() or " " in key.strip():
            raise fail(i + 1, 1, f"header line is not 'key: value': {_shown(lines[i])}")
        header[key.strip()] = value.strip()
        key_lines[key.strip()] = i + 1
        i += 1
    for key in REQUIRED_KEYS:
        if key not in header:
            raise fail(max(i, 1), 1, f"header lacks the key '{key}'")
    if header["goals"] not in ("marked", "swap"):
        raise fail(
            key_lines["goals"],
            1,
            f"goals must be 'marked' or 'swap', not {_shown(header['goals'])}",
        )
    try:
        declared = int(header["cells"])
    except ValueError:
        raise fail(
            key_lines["cells"], 1, f"cells must be a whole number, not {_shown(header['cells'])}"
        ) from None
    first = i + 1  # 0-based index of the drawing's first line
    # Trailing blanks are invisible in an editor: ignore them rather than let them widen the
    # drawing (which shifted every later column and misreported the culprit).
    drawing = [ln.rstrip(" \t") for ln in lines[first:]]
    while drawing and not drawing[-1].strip():
        drawing.pop()
    if len(drawing) < 3:
        raise fail(
            min(first + 1, max(len(lines), 1)), 1, "the drawing is missing or shorter than one cell"
        )
    if len(drawing) % 2 == 0:
        raise fail(first + len(drawing), 1, "the drawing needs an odd number of lines (2H+1)")
    width_chars = max(len(ln) for ln in drawing)
    widest = next(k for k, ln in enumerate(drawing) if len(ln) == width_chars)
    if width_chars % 2 == 0 or width_chars < 3:
        raise fail(
            first + widest + 1,
            max(width_chars, 1),
            f"drawing lines need an odd length (2W+1); this one has {width_chars} characters",
        )
    n_rows = len(drawing)
    if n_rows * width_chars > MAX_DRAWING_CHARS:
        raise fail(
            first + widest + 1,
            1,
            f"the drawing is {n_rows} lines of up to {width_chars} characters "
            f"({n_rows * width_chars} once padded), above the limit of "
            f"{MAX_DRAWING_CHARS}",
        )
    H, W = (n_rows - 1) // 2, (width_chars - 1) // 2

    # The drawing as an (n_rows, width_chars) array of code points: every check and the move
    # table below are array operations, so a large map parses in time linear in its size.
    padded = "".join(ln.ljust(width_chars) for ln in drawing)
    grid = np.frombuffer(padded.encode("utf-32-le", "surrogatepass"), dtype="<u4").reshape(
        n_rows, width_chars
    )
    cells = grid[1::2, 1::2]
    ok = np.isin(grid, [ord(ch) for ch in WALL_CHARS])
    ok[1::2, 1::2] = np.isin(cells, [ord(ch) for ch in CELL_CHARS])
    if not ok.all():
        y, x = divmod(int(np.flatnonzero(~ok)[0]), width_chars)  # the first in file order
        ch, line = chr(grid[y, x]), first + y + 1
        if y % 2 == 0 or x % 2 == 0:
            raise fail(
                line,
                x + 1,
                f"unknown wall character {ch!r}: only ' ', '|', '-', '+' "
                "or '#' may stand between cells and in the frame",
            )
        if x >= len(drawing[y]):
            raise fail(
                line,
                len(drawing[y]) + 1,
                f"the line ends before cell ({y // 2}, {x // 2}), which belongs at column {x + 1}",
            )
        raise fail(line, x + 1, f"unknown cell character {ch!r}")

    free = cells != ord("#")
    n = int(free.sum())
    cell_index = np.full((H, W), -1, dtype=np.int64)
    cell_index[free] = np.arange(n, dtype=np.int64)
    coords = np.ascontiguousarray(np.argwhere(free), dtype=np.int64).reshape(n, 2)  # row-major
    marks = {ch: [int(s) for s in cell_index[cells == ord(ch)]] for ch in "12abG"}

    def loc(s: int) -> tuple[int, int]:
        r, c = coords[s]
        return first + 2 * int(r) + 2, 2 * int(c) + 2

    if n != declared:
        raise fail(
            key_lines["cells"],
            1,
            f"header declares {declared} cells but the drawing has {n} free cells",
        )
    for robot in "12":
        if len(marks[robot]) != 1:
            raise fail(
                first + 1,
                1,
                f"robot {robot} needs exactly one start cell, found {len(marks[robot])}",
            )
    starts = (marks["1"][0], marks["2"][0])

    if header["goals"] == "marked":
        if marks["G"]:
            if len(marks["G"]) != 1 or marks["a"] or marks["b"]:
                raise fail(first + 1, 1, "a shared goal 'G' must be the only goal mark")
            goals = (marks["G"][0], marks["G"][0])
        else:
            for g in "ab":
                if len(marks[g]) != 1:
                    raise fail(
                        first + 1,
                        1,
                        f"goal '{g}' must be marked exactly once, found {len(marks[g])}",
                    )
            goals = (marks["a"][0], marks["b"][0])
    else:
        if marks["a"] or marks["b"] or marks["G"]:
            s = (marks["a"] + marks["b"] + marks["G"])[0]
            raise fail(*loc(s), "goals: swap maps must not mark goals")
        goals = (starts[1], starts[0])

    # Move table: the neighbour in each direction if it is a free cell and the character
    # between the two is a space (any other wall character is a wall).
    rows, cols = coords[:, 0], coords[:, 1]
    moves = np.empty((n, len(ACTIONS)), dtype=np.int64)
    stay = np.arange(n, dtype=np.int64)
    for a, (dr, dc) in enumerate(OFFSETS):
        rr, cc = rows + dr, cols + dc
        inside = (rr >= 0) & (rr < H) & (cc >= 0) & (cc < W)
        neighbour = np.where(inside, cell_index[rr.clip(0, H - 1), cc.clip(0, W - 1)], -1)
        between = grid[2 * rows + 1 + dr, 2 * cols + 1 + dc]  # inside the frame: never out
        moves[:, a] = np.where((neighbour >= 0) & (between == ord(" ")), neighbour, stay)

    # Validation needs one search per robot, not the all-pairs matrix.
    move_lists = moves.tolist()
    for i in (0, 1):
        if bfs(move_lists, starts[i])[goals[i]] < 0:
            raise fail(
                *loc(goals[i]), f"the goal of robot {i + 1} cannot be reached from its start"
            )
    return Domain(
        header["name"],
        H,
        W,
        coords,
        cell_index,
        moves,
        starts,
        goals,
        header,
        Path(path),
        key_lines,
    )


def _map_error(exc: FileRefused) -> MapError:
    p = exc.path
    if exc.kind is not None:
        return MapError(f"{p}:1:1: not a regular file ({exc.kind}); a map is a text file")
    if exc.size is not None:
        return MapError(
            f"{p}:1:1: the file is {exc.size} bytes, above the limit of "
            f"{MAX_MAP_BYTES} bytes for a map (MAX_MAP_BYTES)"
        )
    return MapError(
        f"{p}:1:1: the file is more than {MAX_MAP_BYTES} bytes, the limit for a map (MAX_MAP_BYTES)"
    )


def _stat(p: Path) -> os.stat_result:
    try:
        return stat_small_file(p, MAX_MAP_BYTES)
    except FileRefused as exc:
        raise _map_error(exc) from None
    except OSError as exc:
        raise MapError(f"{p}:1:1: cannot read the map file ({exc.strerror or exc})") from None


def _read_bytes(p: Path) -> bytes:
    """The bytes of map file ``p``, refusing special and oversized files without blocking
    (:func:`coordlearn.small_files.read_small_file`)."""
    try:
        return read_small_file(p, MAX_MAP_BYTES)
    except FileRefused as exc:
        raise _map_error(exc) from None
    except OSError as exc:
        raise MapError(f"{p}:1:1: cannot read the map file ({exc.strerror or exc})") from None


def _decode(data: bytes, where: str) -> str:
    """Strict UTF-8 text of ``data`` (a leading byte-order mark stays, for parse_map to drop).

    Raises:
        MapError: at the line and column of the first byte that is not UTF-8 text or is NUL;
            columns count characters, from the first one after a leading byte-order mark.
    """
    try:
        text, bad = data.decode("utf-8"), -1
    except UnicodeDecodeError as exc:
        text, bad = "", exc.start
    nul = data.find(b"\x00", 0, bad if bad >= 0 else len(data))
    pos = nul if nul >= 0 else bad
    if pos < 0:
        return text
    # Everything before the first bad byte is valid UTF-8: decode it to count characters.
    prefix = data[:pos].decode("utf-8").removeprefix("\ufeff")
    line, col = _line_col(prefix, len(prefix))
    if nul >= 0:
        raise MapError(f"{where}:{line}:{col}: not UTF-8 text (byte 0x00, a NUL)")
    hint = ""
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        hint = "; the file looks like UTF-16: save it as UTF-8"
    raise MapError(f"{where}:{line}:{col}: not UTF-8 text (byte 0x{data[pos]:02x}){hint}")


@lru_cache(maxsize=64)
def _load_cached(path: str, mtime_ns: int, size: int) -> Domain:
    # Keyed on modification time and size, so that an edited map file is read again.
    return parse_map(_decode(_read_bytes(Path(path)), path), path)


def load_map(path: str | Path) -> Domain:
    """Load and validate one map file.

    Raises:
        MapError: ``file:line:col: problem`` for a missing, special (FIFO, directory, ...),
            oversized (over :data:`MAX_MAP_BYTES`), non-UTF-8 or malformed file.
    """
    p = Path(path)
    info = _stat(p)
    return _load_cached(str(p), info.st_mtime_ns, info.st_size)


def load_domain(name: str) -> Domain:
    """Load a domain by the paper's name (case-insensitive): HG, TTG, TR, ISR, MIT, PTG, CIT,
    SUNY, CMU."""
    key = name.strip().upper()
    if key not in DOMAIN_NAMES:
        raise KeyError(f"unknown domain {name!r}; choose from {', '.join(DOMAIN_NAMES)}")
    domain = load_map(maps_dir() / f"{key.lower()}.txt")
    if domain.name != key:
        line = domain.key_lines.get("name", 1)
        raise MapError(
            f"{domain.path}:{line}:1: the header names {_shown(domain.name)}, expected {key!r}"
        )
    return domain
