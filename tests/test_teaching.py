"""The exercise helpers of the book's chapters 2 to 5 (coordlearn.paper.teaching)."""

import numpy as np
import pytest

from coordlearn.env.domains import load_domain, parse_map
from coordlearn.paper.teaching import (
    conflict_cells,
    corridor_map_text,
    count_table,
    domain_sizes,
    hg_map_text,
    on_shortest_paths,
    shortest_path_count,
)


@pytest.fixture(scope="module")
def hg():
    return load_domain("HG")


def test_hg_map_text_with_one_door_is_the_package_map(hg):
    built = parse_map(hg_map_text((2,)))
    assert np.array_equal(built.moves, hg.moves)
    assert built.starts == hg.starts and built.goals == hg.goals
    with open(hg.path, encoding="utf-8") as f:
        drawing = f.read().split("\n\n", 1)[1]
    assert hg_map_text((2,)).split("\n\n", 1)[1] == drawing


def test_hg_map_text_rejects_bad_rows():
    for rows in [(), (5,), (-1,)]:
        with pytest.raises(ValueError):
            hg_map_text(rows)


def test_shortest_paths_of_hg(hg):
    # R1 goes (0, 0) -> (2, 1): 3 paths (two moves down, one right, in any order), then
    # through the doorway (2, 2) to (2, 3), then (2, 3) -> (4, 4): 3 paths; 9 in all.
    (s1, s2), (g1, g2) = hg.starts, hg.goals
    assert shortest_path_count(hg, s1, g1) == 9
    assert shortest_path_count(hg, s2, g2) == 9
    assert shortest_path_count(hg, s1, s1) == 1
    assert conflict_cells(hg) == [(2, c) for c in range(5)]


def test_on_shortest_paths_is_the_union_of_the_paths(hg):
    (s1, _), (g1, _) = hg.starts, hg.goals
    mask = on_shortest_paths(hg, s1, g1)
    d = hg.distances
    assert mask[s1] and mask[g1] and mask[hg.cell(2, 2)]
    assert mask.sum() == np.sum(d[s1] + d[:, g1] == d[s1, g1])


def test_a_wider_door_gives_more_paths_and_more_conflict_cells():
    one, two = (parse_map(hg_map_text(rows)) for rows in [(2,), (1, 2)])
    assert two.n_cells == one.n_cells + 1
    (s1, _), (g1, _) = two.starts, two.goals
    assert shortest_path_count(two, s1, g1) == 23
    assert len(conflict_cells(two)) == 10


def test_domain_sizes_of_hg(hg):
    row = domain_sizes([hg]).iloc[0]
    assert row["free cells N"] == 21 and row["grid (rows × columns)"] == "5 × 5"
    assert row["R1: start → goal"] == "(0, 0) → (4, 4)"
    assert row["shortest paths"] == "8, 8"


def test_count_table_agrees_with_the_paper_except_mit():
    from coordlearn.env.domains import DOMAIN_NAMES
    from coordlearn.experiment.reporting import paper_tables

    paper = paper_tables().set_index(["domain", "approach"])
    table = count_table([load_domain(n) for n in DOMAIN_NAMES], paper)
    assert table.loc[table["agrees"] == "no", "domain"].tolist() == ["MIT"]
    cmu = table.set_index("domain").loc["CMU"]
    assert cmu["JSAL: N² / 16N²"] == "17,689 / 283,024" == cmu["JSAL (paper)"]


def test_the_corridor_of_the_worked_example():
    d = parse_map(corridor_map_text(5))
    assert d.n_cells == 5 and d.height == 1 and d.width == 5
    assert d.starts == (0, 4) and d.goals == (4, 0)  # each robot's goal is the other's start
    with pytest.raises(ValueError):
        corridor_map_text(1)


def test_algorithm3_by_hand_follows_equations_11_to_14():
    from coordlearn.paper.teaching import algorithm3_by_hand

    d = parse_map(corridor_map_text(5))
    decay = 0.95**0.8
    t = algorithm3_by_hand(d, [([0, 1, 2], 2), ([0, 1, 2, 3], 3)], decay).set_index(
        ["collision", "cell"]
    )
    f = lambda u, k: np.exp(-0.5 * (u - k) ** 2) / np.sqrt(2 * np.pi)  # noqa: E731, eq. (11)
    # the first collision: trace 1 on the trajectory, psi = trace * f, xi = 1 - psi / max psi
    for k in range(5):
        trace = 1.0 if k <= 2 else 0.0
        assert t.loc[(1, k), "trace"] == pytest.approx(trace)
        assert t.loc[(1, k), "psi"] == pytest.approx(trace * f(2, k))
        assert t.loc[(1, k), "xi"] == pytest.approx(1 - trace * f(2, k) / f(2, 2))
    # the second: decayed traces plus 1 on the new trajectory, psi accumulates
    for k in range(5):
        trace = decay * (1.0 if k <= 2 else 0.0) + (1.0 if k <= 3 else 0.0)
        psi = (1.0 if k <= 2 else 0.0) * f(2, k) + trace * f(3, k)
        assert t.loc[(2, k), "trace"] == pytest.approx(trace)
        assert t.loc[(2, k), "psi"] == pytest.approx(psi)
    top = t.loc[2, "psi"].max()
    assert t.loc[(2, 2), "xi"] == 0.0 and top == pytest.approx(t.loc[(2, 2), "psi"])
    assert t.loc[(2, 3), "xi"] == pytest.approx(1 - t.loc[(2, 3), "psi"] / top)
