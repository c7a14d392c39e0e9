"""The map loader (coordlearn.env.domains) on the nine maps and on malformed inputs."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from coordlearn.env.domains import (
    ACTIONS,
    DOMAIN_NAMES,
    OFFSETS,
    MapError,
    load_domain,
    load_map,
    parse_map,
)
from coordlearn.paths import PACKAGE_DATA, maps_dir

MAPS = PACKAGE_DATA / "maps"

#: Free-cell counts as the map headers declare them (README's provenance table).
CELLS = {
    "HG": 21,
    "TTG": 25,
    "TR": 36,
    "ISR": 43,
    "MIT": 50,
    "PTG": 52,
    "CIT": 70,
    "SUNY": 74,
    "CMU": 133,
}

N, E, S, W = (ACTIONS.index(a) for a in "NESW")


def drawing_of(name: str) -> list[str]:
    """The drawing lines of a map file, read without the loader."""
    lines = (MAPS / f"{name.lower()}.txt").read_text(encoding="utf-8").splitlines()
    drawing = lines[lines.index("") + 1 :]
    while drawing and not drawing[-1].strip():
        drawing.pop()
    return drawing


def scan(name: str) -> tuple[int, dict[str, list[tuple[int, int]]]]:
    """Free-cell count and the (row, col) of every mark, read straight off the drawing."""
    drawing = drawing_of(name)
    marks: dict[str, list[tuple[int, int]]] = {ch: [] for ch in "12abG"}
    free = 0
    for r in range((len(drawing) - 1) // 2):
        line = drawing[2 * r + 1]
        for c in range((len(line) - 1) // 2):
            ch = line[2 * c + 1]
            free += ch in ".12abG"
            if ch in marks:
                marks[ch].append((r, c))
    return free, marks


def rc(domain, s: int) -> tuple[int, int]:
    return int(domain.coords[s, 0]), int(domain.coords[s, 1])


# ------------------------------------------------------------------------ the nine maps


@pytest.mark.parametrize("name", DOMAIN_NAMES)
def test_cell_counts_match_header_and_drawing(name):
    d = load_domain(name)
    free, _ = scan(name)
    assert d.n_cells == CELLS[name] == int(d.header["cells"]) == free
    assert d.name == name
    assert d.coords.shape == (CELLS[name], 2) and d.moves.shape == (CELLS[name], 4)
    # cell_index and coords are inverse of each other
    assert (d.cell_index >= 0).sum() == d.n_cells
    for s in range(d.n_cells):
        assert d.cell_index[tuple(d.coords[s])] == s


@pytest.mark.parametrize("name", DOMAIN_NAMES)
def test_starts_and_goals_as_drawn(name):
    d = load_domain(name)
    _, marks = scan(name)
    starts = (marks["1"][0], marks["2"][0])
    assert len(marks["1"]) == len(marks["2"]) == 1
    assert (rc(d, d.starts[0]), rc(d, d.starts[1])) == starts
    if d.header["goals"] == "swap":
        assert not (marks["a"] or marks["b"] or marks["G"])
        assert (rc(d, d.goals[0]), rc(d, d.goals[1])) == (starts[1], starts[0])
    elif marks["G"]:
        assert (rc(d, d.goals[0]), rc(d, d.goals[1])) == (marks["G"][0], marks["G"][0])
    else:
        assert (rc(d, d.goals[0]), rc(d, d.goals[1])) == (marks["a"][0], marks["b"][0])


def test_hand_read_robot_cells():
    hg = load_domain("HG")
    assert [rc(hg, s) for s in hg.starts + hg.goals] == [(0, 0), (0, 4), (4, 4), (4, 0)]
    ttg = load_domain("TTG")
    assert ttg.goals[0] == ttg.goals[1] == ttg.cell(2, 0)  # the shared goal G
    assert [rc(ttg, s) for s in ttg.starts] == [(0, 0), (4, 0)]
    assert load_domain("TTG").header["goals"] == "marked"
    assert all(
        load_domain(n).header["goals"] == "swap"
        for n in ("ISR", "MIT", "PTG", "CIT", "SUNY", "CMU")
    )


@pytest.mark.parametrize("name", DOMAIN_NAMES)
def test_goals_reachable_and_distances_symmetric(name):
    d = load_domain(name)
    dist = d.distances
    for i in (0, 1):
        assert dist[d.starts[i], d.goals[i]] > 0
    assert np.array_equal(dist, dist.T)
    assert (np.diag(dist) == 0).all()
    assert (dist >= 0).all()  # every map is one connected component
    # one move changes the distance to anything by at most 1 (triangle inequality)
    for s in range(d.n_cells):
        for a in range(4):
            assert (np.abs(dist[d.moves[s, a]] - dist[s]) <= 1).all()


@pytest.mark.parametrize("name", DOMAIN_NAMES)
def test_move_table_symmetric_and_local(name):
    d = load_domain(name)
    opposite = {N: S, S: N, E: W, W: E}
    for s in range(d.n_cells):
        r, c = rc(d, s)
        for a, (dr, dc) in enumerate(OFFSETS):
            t = int(d.moves[s, a])
            assert t == s or rc(d, t) == (r + dr, c + dc)
            if t != s:
                assert d.moves[t, opposite[a]] == s


@pytest.mark.parametrize("name", DOMAIN_NAMES)
def test_move_table_matches_drawing(name):
    """Open iff the neighbour is free and the character between the two cells is a space."""
    d = load_domain(name)
    grid = drawing_of(name)
    width = max(len(line) for line in grid)
    grid = [line.ljust(width) for line in grid]
    for s in range(d.n_cells):
        r, c = rc(d, s)
        for a, (dr, dc) in enumerate(OFFSETS):
            rr, cc = r + dr, c + dc
            inside = 0 <= rr < d.height and 0 <= cc < d.width
            is_open = (
                inside
                and grid[2 * rr + 1][2 * cc + 1] != "#"
                and grid[2 * r + 1 + dr][2 * c + 1 + dc] == " "
            )
            assert (d.moves[s, a] != s) == is_open, (name, (r, c), ACTIONS[a])


def test_ttg_thin_walls():
    """TTG's tunnel: row 2 is walled off from rows 1 and 3 except in the last column."""
    d = load_domain("TTG")
    assert d.n_cells == d.height * d.width == 25  # the tunnel is made of thin walls only
    for c in range(4):
        assert d.moves[d.cell(1, c), S] == d.cell(1, c)  # "+-+-+-+-+ +" under row 1
        assert d.moves[d.cell(2, c), N] == d.cell(2, c)
        assert d.moves[d.cell(2, c), S] == d.cell(2, c)  # "+-+-+-+-+ +" under row 2
        assert d.moves[d.cell(3, c), N] == d.cell(3, c)
        assert d.moves[d.cell(2, c), E] == d.cell(2, c + 1)
    assert d.moves[d.cell(1, 4), S] == d.cell(2, 4)
    assert d.moves[d.cell(2, 4), S] == d.cell(3, 4)
    assert d.moves[d.cell(2, 0), W] == d.cell(2, 0)  # grid edge
    assert d.moves[d.cell(0, 0), S] == d.cell(1, 0)  # "+ + + + + +" is open
    g = d.goals[0]
    # both robots have to go round through the tunnel mouth at (2, 4): 4 + 2 + 4 moves
    assert d.distances[d.starts[0], g] == d.distances[d.starts[1], g] == 10
    assert d.distances[d.cell(1, 0), g] == 9


def test_with_starts():
    cmu = load_domain("CMU")
    a, b = cmu.cell(1, 1), cmu.cell(5, 0)
    moved = cmu.with_starts((a, b))
    assert moved.starts == (a, b) and moved.goals == (b, a)  # swap: goals follow
    assert moved.with_starts((a, b), goals=(b, b)).goals == (b, b)
    hg = load_domain("HG")
    assert hg.with_starts((hg.cell(2, 0), hg.cell(2, 4))).goals == hg.goals  # marked: kept


def test_unknown_domain_names_the_choices():
    with pytest.raises(KeyError) as info:
        load_domain("XYZ")
    msg = info.value.args[0]
    assert "XYZ" in msg
    for name in DOMAIN_NAMES:
        assert name in msg
    assert load_domain(" hg ").name == "HG"  # case and blanks do not matter


def test_maps_dir_is_the_package_data():
    assert maps_dir().resolve() == MAPS


# ---------------------------------------------------------------------- malformed inputs

BASE = """\
name: T
title: test map
figure: none
cells: 6
goals: marked
source: test
confidence: test

+-+-+-+
|1 . a|
+ + + +
|2 . b|
+-+-+-+
"""
# file lines: header 1-7, blank 8, drawing 9-13; cell (r, c) is at line 10 + 2r, column 2c + 2

ERROR = re.compile(r"^(?P<file>.+):(?P<line>\d+):(?P<col>\d+): (?P<problem>.+)$", re.S)


def load_text(tmp_path: Path, text: str, name: str = "bad.txt"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path, load_map(path)


def map_error(tmp_path: Path, text: str) -> tuple[int, int, str]:
    """Load ``text`` from a file; the MapError must name that file, a line and a column."""
    path = tmp_path / "bad.txt"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(MapError) as info:
        load_map(path)
    m = ERROR.match(str(info.value))
    assert m, f"not 'file:line:col: problem': {info.value}"
    assert m["file"] == str(path)
    line, col = int(m["line"]), int(m["col"])
    lines = text.splitlines()
    assert 1 <= line <= len(lines) and 1 <= col <= max(len(lines[line - 1]), 1)
    return line, col, m["problem"]


def test_base_map_is_valid(tmp_path):
    _, d = load_text(tmp_path, BASE, "good.txt")
    assert d.n_cells == 6 and d.starts == (d.cell(0, 0), d.cell(1, 0))
    assert d.goals == (d.cell(0, 2), d.cell(1, 2))


def char_at(text: str, line: int, col: int) -> str:
    return text.splitlines()[line - 1][col - 1]


@pytest.mark.parametrize(
    "old,new,problem",
    [
        ("cells: 6", "cells: 7", "header declares 7 cells but the drawing has 6 free cells"),
        ("|1 . a|", "|1 1 a|", "robot 1 needs exactly one start cell, found 2"),
        ("|2 . b|", "|. . b|", "robot 2 needs exactly one start cell, found 0"),
        (
            "|1 . a|\n+ + + +\n|2 . b|",
            "|1 . .|\n+ + + +\n|2 . .|",
            "goal 'a' must be marked exactly once, found 0",
        ),
        (
            "|1 . a|\n+ + + +",
            "|1 .|a|\n+ + +-+",
            "the goal of robot 1 cannot be reached from its start",
        ),
        ("|1 . a|", "|1 x a|", "unknown cell character 'x'"),
        ("|1 . a|", "|1*. a|", "unknown wall character '*'"),
        ("source: test\n", "", "header lacks the key 'source'"),
        ("+-+-+-+\n", "", "the drawing needs an odd number of lines (2H+1)"),
        ("goals: marked", "goals: swap", "goals: swap maps must not mark goals"),
        ("cells: 6", "cells: six", "cells must be a whole number"),
        ("cells: 6", "cells 6", "header line is not 'key: value'"),
    ],
)
def test_malformed_map_names_file_line_column_and_problem(tmp_path, old, new, problem):
    if old == "+-+-+-+\n":  # drop the frame's last line only
        text = BASE[: BASE.rindex(old)]
    else:
        assert BASE.count(old) == 1
        text = BASE.replace(old, new)
    line, col, message = map_error(tmp_path, text)
    assert problem in message


def test_error_locations_point_at_the_culprit(tmp_path):
    text = BASE.replace("|1 . a|", "|1 x a|")
    line, col, _ = map_error(tmp_path, text)
    assert (line, col) == (10, 4) and char_at(text, line, col) == "x"

    text = BASE.replace("|2 . b|", "|2 .*b|")
    line, col, _ = map_error(tmp_path, text)
    assert (line, col) == (12, 5) and char_at(text, line, col) == "*"

    text = BASE.replace("|1 . a|\n+ + + +", "|1 .|a|\n+ + +-+")
    line, col, _ = map_error(tmp_path, text)
    assert (line, col) == (10, 6) and char_at(text, line, col) == "a"

    text = BASE.replace("goals: marked", "goals: swap")
    line, col, _ = map_error(tmp_path, text)
    assert char_at(text, line, col) == "a"

    text = BASE[: BASE.rindex("+-+-+-+\n")]
    line, _, _ = map_error(tmp_path, text)
    assert line == 12  # the drawing's last line, which leaves it with 4 lines

    text = BASE.replace("source: test\n", "")
    line, _, _ = map_error(tmp_path, text)
    assert 1 <= line <= 6  # within the header


@pytest.mark.parametrize(
    "old,new,key_line",
    [
        ("cells: 6", "cells: 7", 4),
        ("cells: 6", "cells: six", 4),
        ("goals: marked", "goals: maybe", 5),
    ],
)
def test_header_value_errors_name_the_key_line(tmp_path, old, new, key_line):
    line, _, _ = map_error(tmp_path, BASE.replace(old, new))
    assert line == key_line


def test_unreadable_file_names_the_path(tmp_path):
    with pytest.raises(MapError, match=re.escape(str(tmp_path / "missing.txt"))):
        load_map(tmp_path / "missing.txt")


def test_parse_map_uses_the_given_name():
    with pytest.raises(MapError, match=r"^where\.txt:10:4: unknown cell character"):
        parse_map(BASE.replace("|1 . a|", "|1 x a|"), "where.txt")


def test_without_cells_blocks_a_cell_and_keeps_every_other_move():
    mit = load_domain("MIT")
    fewer = mit.without_cells(((6, 0),))
    assert (mit.n_cells, fewer.n_cells) == (50, 49)  # the paper's Table III counts 49
    assert fewer.cell_index[6, 0] == -1 and fewer.header["cells"] == "49"
    # the robots' cells are where they were, by (row, col)
    for a, b in ((mit.starts, fewer.starts), (mit.goals, fewer.goals)):
        assert [tuple(mit.coords[s]) for s in a] == [tuple(fewer.coords[s]) for s in b]
    gone = mit.cell(6, 0)
    for s in range(mit.n_cells):
        if s == gone:
            continue
        t = fewer.cell(*mit.coords[s])
        for a in range(len(ACTIONS)):
            before = int(mit.moves[s, a])
            # a move into the blocked cell now stays; every other move reaches the same cell
            want = s if before == gone else before
            assert tuple(fewer.coords[fewer.moves[t, a]]) == tuple(mit.coords[want])
    assert (6, 1) in {tuple(c) for c in fewer.coords}
    assert fewer.moves[fewer.cell(6, 1), ACTIONS.index("W")] == fewer.cell(6, 1)
    assert mit.without_cells(()) is mit
    assert mit.n_cells == 50 and mit.cell(6, 0) == gone  # the original is untouched


@pytest.mark.parametrize(
    ("cells", "problem"),
    [
        (((0, 0),), "(0, 0) is not a free cell"),
        (((0, 2),), "(0, 2) is a robot's start or goal cell"),
        (((2, 1),), "cuts (2, 0) off"),
        (((6, 0), (6, 0)), "given twice"),
    ],
)
def test_without_cells_refuses_what_the_map_cannot_lose(cells, problem):
    with pytest.raises(ValueError, match=re.escape(problem)):
        load_domain("MIT").without_cells(cells)
