"""The map loader on hostile files: encodings, sizes, special files, misplaced characters.

Every refusal must be one :class:`MapError` whose message starts with ``file:line:col:`` and
points at the culprit; every file that is only unusual (a byte-order mark, trailing blanks)
must load as if it were plain.
"""

from __future__ import annotations

import codecs
import os
import re
import threading
from collections import deque
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from coordlearn.cli import main
from coordlearn.env import distances, domains
from coordlearn.env.domains import MapError, load_domain, load_map, parse_map

# Read through getattr so that, on a loader without these limits, the tests fail on behaviour
# rather than on an import error.
MAX_MAP_BYTES: int = getattr(domains, "MAX_MAP_BYTES", 1 << 20)
MAX_DISTANCE_CELLS: int = distances.MAX_DISTANCE_CELLS

ERROR = re.compile(r"^(?P<file>.+?):(?P<line>\d+):(?P<col>\d+): (?P<problem>.+)$", re.S)

HEADER = (
    "name: {name}\ntitle: test map\nfigure: none\ncells: {cells}\ngoals: marked\n"
    "source: test\nconfidence: test\n"
)


def open_map(height: int, width: int, name: str = "T", notes: str | None = None) -> str:
    """A valid map of ``height`` x ``width`` free cells and no inner wall.

    Robot 1 starts top left and robot 2 top right; goal ``a`` is bottom right, ``b`` bottom
    left.  Without ``notes`` the file's lines are: header 1-7, blank 8, drawing from 9 on, so
    cell (r, c) is at line 10 + 2r, column 2c + 2.
    """
    grid = [["."] * width for _ in range(height)]
    grid[0][0], grid[0][-1], grid[-1][-1], grid[-1][0] = "1", "2", "a", "b"
    rows = ["+" + "-+" * width]
    for r, cells in enumerate(grid):
        rows.append("|" + " ".join(cells) + "|")
        rows.append("+" + (" +" if r < height - 1 else "-+") * width)
    header = HEADER.format(name=name, cells=height * width)
    if notes is not None:
        header += f"notes: {notes}\n"
    return header + "\n" + "\n".join(rows) + "\n"


BASE = open_map(2, 3)
# +-+-+-+   line 9
# |1 . 2|   line 10
# + + + +   line 11
# |b . a|   line 12
# +-+-+-+   line 13


def write(tmp_path: Path, data: bytes | str, name: str = "bad.txt") -> Path:
    path = tmp_path / name
    path.write_bytes(data.encode("utf-8") if isinstance(data, str) else data)
    return path


def refusal(path: Path) -> tuple[int, int, str]:
    """Load ``path``: it must be refused with ``path:line:col: problem``."""
    with pytest.raises(MapError) as info:
        load_map(path)
    message = str(info.value)
    m = ERROR.match(message)
    assert m, f"not 'file:line:col: problem': {message}"
    assert m["file"] == str(path), message
    assert "\n" not in message
    return int(m["line"]), int(m["col"]), m["problem"]


def same_domain(a, b) -> None:
    assert (a.name, a.height, a.width, a.starts, a.goals) == (
        b.name,
        b.height,
        b.width,
        b.starts,
        b.goals,
    )
    for field in ("coords", "cell_index", "moves"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    assert a.header == b.header


# ------------------------------------------------------------------ encodings and bytes


def test_binary_file_is_not_text(tmp_path):
    path = write(tmp_path, b"\x89PNG\r\n\x1a\n" + bytes(range(1, 256)))
    line, col, problem = refusal(path)
    assert (line, col) == (1, 1) and problem.startswith("not UTF-8 text (byte 0x89)")


def test_binary_bytes_after_good_lines_are_located(tmp_path):
    path = write(tmp_path, BASE.encode() + b"\xc0\xaf")  # an overlong '/', never valid
    line, col, problem = refusal(path)
    assert (line, col) == (14, 1) and problem.startswith("not UTF-8 text (byte 0xc0)")


@pytest.mark.parametrize("before", ["title: test caf", "title: naïve caf"])
def test_latin1_character_is_located(tmp_path, before):
    """The column counts characters: the UTF-8 'ï' before the Latin-1 'é' is one column."""
    text = BASE.replace("title: test map", before + "\N{LATIN SMALL LETTER E WITH ACUTE}")
    data = text.encode("utf-8")
    bad = data.index("\N{LATIN SMALL LETTER E WITH ACUTE}".encode())
    data = data[:bad] + b"\xe9" + data[bad + 2 :]  # the Latin-1 byte of the same letter
    line, col, problem = refusal(write(tmp_path, data))
    assert (line, col) == (2, len(before) + 1)
    assert problem.startswith("not UTF-8 text (byte 0xe9)")


@pytest.mark.parametrize(
    "data, where, byte",
    [
        (codecs.BOM_UTF16_LE + BASE.encode("utf-16-le"), (1, 1), "0xff"),
        (codecs.BOM_UTF16_BE + BASE.encode("utf-16-be"), (1, 1), "0xfe"),
        (BASE.encode("utf-16-be"), (1, 1), "0x00"),
        (BASE.encode("utf-16-le"), (1, 2), "0x00"),
    ],
)
def test_utf16_is_refused_at_its_first_foreign_byte(tmp_path, data, where, byte):
    line, col, problem = refusal(write(tmp_path, data))
    assert (line, col) == where
    assert problem.startswith(f"not UTF-8 text (byte {byte}")


def test_utf8_bom_loads_like_plain_utf8(tmp_path):
    plain = load_map(write(tmp_path, BASE, "plain.txt"))
    with_bom = load_map(write(tmp_path, b"\xef\xbb\xbf" + BASE.encode(), "bom.txt"))
    same_domain(with_bom, plain)
    assert with_bom.key_lines["name"] == 1


def test_utf8_bom_keeps_columns(tmp_path):
    text = BASE.replace("|1 . 2|", "|1 x 2|")
    line, col, problem = refusal(write(tmp_path, b"\xef\xbb\xbf" + text.encode()))
    assert (line, col) == (10, 4) and "unknown cell character 'x'" in problem


def test_second_bom_is_refused(tmp_path):
    line, col, problem = refusal(write(tmp_path, b"\xef\xbb\xbf" * 2 + BASE.encode()))
    assert (line, col) == (1, 1) and "byte-order mark" in problem


@pytest.mark.parametrize(
    "old, new, where",
    [("title: test map", "title: test\x00map", (2, 12)), ("|b . a|", "|b .\x00a|", (12, 5))],
)
def test_nul_byte_is_refused(tmp_path, old, new, where):
    line, col, problem = refusal(write(tmp_path, BASE.replace(old, new)))
    assert (line, col) == where and problem.startswith("not UTF-8 text (byte 0x00")


def test_parse_map_refuses_nul_in_text():
    with pytest.raises(MapError, match=r"^m\.txt:2:12: not UTF-8 text \(byte 0x00"):
        parse_map(BASE.replace("title: test map", "title: test\x00map"), "m.txt")


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.binary(max_size=300), prefix=st.sampled_from([b"", BASE.encode()[:80]]))
def test_any_bytes_give_a_domain_or_one_located_map_error(tmp_path, data, prefix):
    path = write(tmp_path, prefix + data, "fuzz.txt")
    try:
        load_map(path)
    except MapError as exc:
        assert ERROR.match(str(exc)) and str(exc).startswith(f"{path}:")


# ---------------------------------------------------------------------- size and kind


@pytest.mark.parametrize("size", [MAX_MAP_BYTES + 1, 10 * 1024 * 1024])
def test_file_over_the_size_limit_is_refused_unread(tmp_path, size):
    text = open_map(2, 3, notes="")
    padded = text.replace("notes: ", "notes: " + "x" * (size - len(text)))
    path = write(tmp_path, padded)
    assert path.stat().st_size == size
    line, col, problem = refusal(path)
    assert (line, col) == (1, 1)
    assert str(size) in problem and str(MAX_MAP_BYTES) in problem


def test_file_at_the_size_limit_loads(tmp_path):
    """A 510 x 510 open map (260,100 cells) padded to exactly the limit loads quickly."""
    text = open_map(510, 510, notes="")
    assert len(text) < MAX_MAP_BYTES
    path = write(tmp_path, text.replace("notes: ", "notes: " + "x" * (MAX_MAP_BYTES - len(text))))
    assert path.stat().st_size == MAX_MAP_BYTES
    d = load_map(path)
    assert d.n_cells == 510 * 510
    assert d.distances_from(d.starts[0])[d.goals[0]] == 2 * 509


def test_map_of_10000_cells_loads(tmp_path):
    d = load_map(write(tmp_path, open_map(100, 100)))
    assert d.n_cells == 10_000 and (d.height, d.width) == (100, 100)
    assert d.starts == (d.cell(0, 0), d.cell(0, 99))
    assert d.goals == (d.cell(99, 99), d.cell(99, 0))
    # open grid: the shortest path is the Manhattan distance
    rows, cols = d.coords[:, 0], d.coords[:, 1]
    assert np.array_equal(d.distances_from(d.starts[1]), rows + (99 - cols))
    assert "shortest path 198" in d.describe()  # one BFS per robot, no all-pairs matrix


def test_all_pairs_distances_refused_above_the_limit(tmp_path):
    side = int(MAX_DISTANCE_CELLS**0.5) + 1
    d = load_map(write(tmp_path, open_map(side, side)))
    n = d.n_cells
    assert n > MAX_DISTANCE_CELLS
    with pytest.raises(ValueError) as info:
        _ = d.distances
    message = str(info.value)
    assert str(n) in message and str(MAX_DISTANCE_CELLS) in message
    assert f"{n * n * 8 / 2**20:.0f} MiB" in message


def reference_distances(moves: np.ndarray) -> np.ndarray:
    """All-pairs BFS written the plain way, to check the loader's vectorised one."""
    n = len(moves)
    dist = -np.ones((n, n), dtype=np.int64)
    for src in range(n):
        dist[src, src] = 0
        queue = deque([src])
        while queue:
            s = queue.popleft()
            for t in moves[s]:
                if dist[src, t] < 0:
                    dist[src, t] = dist[src, s] + 1
                    queue.append(int(t))
    return dist


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), height=st.integers(2, 7), width=st.integers(2, 7))
def test_distances_match_a_plain_bfs_on_random_walls(seed, height, width):
    """Random blocked cells and thin walls: the lazy matrix equals a textbook BFS."""
    rng = np.random.default_rng(seed)
    lines = open_map(height, width).split("\n")
    first = lines.index("") + 1
    drawing = [list(line) for line in lines[first : first + 2 * height + 1]]
    for y in range(1, 2 * height):
        for x in range(1, 2 * width):
            if drawing[y][x] == "." and rng.random() < 0.2:
                drawing[y][x] = "#"
            elif drawing[y][x] == " " and rng.random() < 0.3:
                drawing[y][x] = "|" if y % 2 else "-"
    cells = sum(row.count(ch) for row in drawing for ch in ".12ab")
    text = "\n".join(lines[:first]).replace(f"cells: {height * width}", f"cells: {cells}")
    text += "\n" + "\n".join("".join(row) for row in drawing) + "\n"
    try:
        d = parse_map(text, "random.txt")
    except MapError as exc:
        assert "cannot be reached from its start" in str(exc)
        return
    dist = d.distances
    assert dist.dtype == np.int64 and not dist.flags.writeable
    assert np.array_equal(dist, reference_distances(d.moves))
    assert d.distances is dist  # computed once
    for s in (0, d.n_cells - 1):
        assert np.array_equal(d.distances_from(s), dist[s])


def load_in_thread(path: Path, seconds: float = 10.0) -> dict:
    """Run ``load_map(path)`` in a thread; a loader that blocks cannot hang the test."""
    result: dict = {}

    def target() -> None:
        try:
            result["domain"] = load_map(path)
        except BaseException as exc:  # handed to the test, whatever it is
            result["error"] = exc

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(seconds)
    result["blocked"] = thread.is_alive()
    return result


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs os.mkfifo")
def test_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "hg.txt"
    os.mkfifo(fifo)
    result = load_in_thread(fifo)
    if result["blocked"]:
        # Release the reader (a writer that closes at once gives it end of file).
        os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        pytest.fail("load_map blocked on a FIFO")
    error = result.get("error")
    assert isinstance(error, MapError), error
    assert str(error).startswith(f"{fifo}:1:1: not a regular file") and "FIFO" in str(error)


def test_directory_is_refused(tmp_path):
    folder = tmp_path / "dir.txt"
    folder.mkdir()
    line, col, problem = refusal(folder)
    assert (line, col) == (1, 1) and "not a regular file" in problem and "directory" in problem


def test_missing_file_is_located(tmp_path):
    line, col, problem = refusal(tmp_path / "missing.txt")
    assert (line, col) == (1, 1) and "cannot read the map file" in problem


# ------------------------------------------------------------- blanks and misplaced marks


def test_trailing_blanks_are_ignored(tmp_path):
    plain = load_map(write(tmp_path, BASE, "plain.txt"))
    blanks = "\n".join(
        line + " " * (k % 4) + "\t" * (k % 2) for k, line in enumerate(BASE.split("\n"))
    )
    same_domain(load_map(write(tmp_path, blanks, "blanks.txt")), plain)


def test_crlf_line_ends_load(tmp_path):
    plain = load_map(write(tmp_path, BASE, "plain.txt"))
    same_domain(load_map(write(tmp_path, BASE.replace("\n", "\r\n"), "crlf.txt")), plain)


def test_carriage_return_without_line_feed_is_refused(tmp_path):
    line, col, problem = refusal(write(tmp_path, BASE.replace("\n", "\r")))
    assert (line, col) == (1, 8) and "carriage return without a line feed" in problem


def test_errors_on_lines_with_trailing_spaces_keep_their_column(tmp_path):
    text = "\n".join(line + "   " for line in BASE.replace("|1 . 2|", "|1 x 2|").split("\n"))
    line, col, problem = refusal(write(tmp_path, text))
    assert (line, col) == (10, 4) and "unknown cell character 'x'" in problem


def test_even_width_is_reported_at_the_widest_line(tmp_path):
    text = BASE.replace("|b . a|", "|b . a|#  ")  # 8 characters, then blanks
    line, col, problem = refusal(write(tmp_path, text))
    assert (line, col) == (12, 8) and "odd length" in problem


def test_short_line_is_reported_where_the_cell_is_missing(tmp_path):
    text = BASE.replace("|b . a|", "|b .")
    line, col, problem = refusal(write(tmp_path, text))
    assert (line, col) == (12, 5) and "ends before cell (1, 2)" in problem


@pytest.mark.parametrize(
    "old, new, where",
    [
        ("|1 . 2|", "11 . 2|", (10, 1)),  # left frame, in place of '|'
        ("+-+-+-+\n|1", "+-+1+-+\n|1", (9, 4)),  # top frame, above a cell
        ("+ + + +", "+ 2 + +", (11, 3)),  # a corner, where '+' belongs
        ("+ + + +", "+ + + 1", (11, 7)),  # a corner of the right frame
        ("|b . a|", "|b . a1", (12, 7)),  # right frame
        ("|1 . 2|\n", "|1 #12|\n", (10, 5)),  # between a blocked and a free cell
    ],
)
def test_robot_digit_at_a_wall_position_is_refused(tmp_path, old, new, where):
    assert BASE.count(old) == 1
    text = BASE.replace(old, new)
    if "#" in new:
        text = text.replace("cells: 6", "cells: 5")
    line, col, problem = refusal(write(tmp_path, text))
    assert (line, col) == where, problem
    digit = text.split("\n")[line - 1][col - 1]
    assert f"unknown wall character {digit!r}" in problem


def test_cell_mark_in_the_frame_is_refused(tmp_path):
    text = BASE.replace("|b . a|", ".b . a|")
    line, col, problem = refusal(write(tmp_path, text))
    assert (line, col) == (12, 1) and "unknown wall character '.'" in problem


# -------------------------------------------------------- header lines and the command line


def test_key_lines_are_a_field_carried_by_with_starts(tmp_path):
    d = load_map(write(tmp_path, BASE, "good.txt"))
    assert d.key_lines == {
        key: k + 1
        for k, key in enumerate(
            ("name", "title", "figure", "cells", "goals", "source", "confidence")
        )
    }
    moved = d.with_starts((d.cell(1, 1), d.cell(0, 1)))
    assert moved.key_lines == d.key_lines and moved.key_lines is not d.key_lines
    assert "key_lines=" not in repr(d)


def test_name_mismatch_names_the_key_line_after_a_bom(tmp_path, monkeypatch):
    text = BASE.replace(
        "name: T\ntitle: test map\nfigure: none\n", "title: test map\nfigure: none\nname: TTG\n"
    )
    path = write(tmp_path, b"\xef\xbb\xbf" + text.encode(), "hg.txt")
    monkeypatch.setenv("COORDLEARN_MAPS", str(tmp_path))
    with pytest.raises(
        MapError, match=re.escape(f"{path}:3:1: the header names 'TTG', expected 'HG'")
    ):
        load_domain("HG")


HOSTILE = {
    "latin1": (
        BASE.replace("name: T", "name: HG")
        .replace("title: test map", "title: caf\xe9")
        .encode("latin-1"),
        "2:11: not UTF-8 text (byte 0xe9)",
    ),
    "binary": (
        b"\x7fELF\x02\x01\x01\x00\x00\x00" + bytes(range(128, 256)),
        "1:8: not UTF-8 text (byte 0x00",
    ),
    "utf16": (
        codecs.BOM_UTF16_LE + BASE.replace("name: T", "name: HG").encode("utf-16-le"),
        "1:1: not UTF-8 text (byte 0xff)",
    ),
    "nul": (BASE.replace("name: T", "name: HG\x00").encode(), "1:9: not UTF-8 text (byte 0x00"),
    "digit": (
        BASE.replace("name: T", "name: HG").replace("+ + + +", "+ 1 + +").encode(),
        "11:3: unknown wall character '1'",
    ),
    "big": (b"x" * (MAX_MAP_BYTES + 1), f"1:1: the file is {MAX_MAP_BYTES + 1} bytes"),
    "folder": (None, "1:1: not a regular file (a directory)"),
}


@pytest.mark.parametrize("kind", sorted(HOSTILE))
def test_show_reports_a_hostile_map_in_one_line(tmp_path, monkeypatch, capsys, kind):
    data, expected = HOSTILE[kind]
    path = tmp_path / "hg.txt"
    if data is None:
        path.mkdir()
    else:
        path.write_bytes(data)
    monkeypatch.setenv("COORDLEARN_MAPS", str(tmp_path))
    assert main(["show", "hg"]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith(f"coordlearn: error: {path}:{expected}"), lines[0]
    assert "Traceback" not in captured.err and captured.out == ""
