"""Small helpers for the exercises and worked examples of the book's first chapters (2 to 5).

Nothing here is used by the experiments: these functions only count things on a map
(shortest paths, the cells where two robots' shortest paths meet), build variants of the
HG map and a corridor as text for :func:`coordlearn.env.domains.parse_map`, so that a reader
can change a domain and see what changes, and run Algorithm 3 one collision at a time with
the package's own code (:func:`algorithm3_by_hand`, chapter 5's worked example).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import pandas as pd

from coordlearn.env.domains import Domain


def shortest_path_count(domain: Domain, source: int, target: int) -> int:
    """The number of distinct shortest paths (in moves) from cell ``source`` to ``target``.

    Moves that hit a wall (``moves[s, a] == s``) are not steps of a path.  Counts the paths by
    dynamic programming over the breadth-first layers of ``source``; 0 if ``target`` cannot be
    reached.
    """
    dist = domain.distances_from(source)
    if dist[target] < 0:
        return 0
    ways = np.zeros(domain.n_cells, dtype=object)  # Python ints: no overflow on big maps
    ways[source] = 1
    order = np.argsort(dist, kind="stable")
    for s in order:
        if dist[s] < 0 or dist[s] >= dist[target]:
            continue
        for t in set(int(x) for x in domain.moves[s]):
            if dist[t] == dist[s] + 1:
                ways[t] += ways[s]
    return int(ways[target])


def on_shortest_paths(domain: Domain, source: int, target: int) -> np.ndarray:
    """Boolean mask of the cells that lie on at least one shortest path from ``source`` to
    ``target``: d(source, x) + d(x, target) = d(source, target)."""
    d_from = domain.distances_from(source)
    d_to = domain.distances_from(target)  # moves are symmetric on these maps
    total = d_from[target]
    if total < 0:
        return np.zeros(domain.n_cells, dtype=bool)
    return (d_from >= 0) & (d_to >= 0) & (d_from + d_to == total)


def conflict_cells(domain: Domain) -> list[tuple[int, int]]:
    """The (row, column) of every cell on a shortest path of *both* robots (start to goal).

    These are the cells where two robots that each follow one of their shortest paths can
    meet; a collision needs them to be there at the same time, so this is an upper bound of
    where coordination can matter for shortest-path behaviour.
    """
    (s1, s2), (g1, g2) = domain.starts, domain.goals
    both = on_shortest_paths(domain, s1, g1) & on_shortest_paths(domain, s2, g2)
    return [(int(r), int(c)) for r, c in domain.coords[np.flatnonzero(both)]]


def hg_map_text(door_rows: Iterable[int] = (2,)) -> str:
    """The text of an HG map file whose wall column (column 2) is open at ``door_rows``.

    ``door_rows=(2,)`` gives the drawing of the package's ``hg.txt`` (one doorway in the
    middle row); ``(1, 2)`` a doorway two cells tall.  Rows count from 0 at the top; the map
    has 5 rows and 5 columns, robot 1 starts top left and robot 2 top right, and each must
    reach the opposite bottom corner.  The header says the map is a variant made for an
    exercise.
    """
    doors = sorted(set(int(r) for r in door_rows))
    if not doors or any(not 0 <= r < 5 for r in doors):
        raise ValueError(f"door rows must lie in 0..4 and not be empty, got {doors}")
    cells = [list(".....") for _ in range(5)]
    cells[0][0], cells[0][4], cells[4][0], cells[4][4] = "1", "2", "b", "a"
    lines = ["+-+-+-+-+-+"]
    for r in range(5):
        cells[r][2] = "." if r in doors else "#"
        side = " " if r in doors else "|"
        row = cells[r]
        lines.append(f"|{row[0]} {row[1]}{side}{row[2]}{side}{row[3]} {row[4]}|")
        if r < 4:
            mid = " " if r in doors and r + 1 in doors else "-"
            lines.append(f"+ + +{mid}+ + +")
    lines.append("+-+-+-+-+-+")
    n_cells = 20 + len(doors)
    header = [
        "name: HG-variant",
        f"title: HG with its wall column open at rows {', '.join(map(str, doors))}",
        "figure: none (an exercise of the book, not a domain of the paper)",
        f"cells: {n_cells}",
        "goals: marked",
        "source: coordlearn.paper.teaching.hg_map_text",
        "confidence: exact (made for the exercise)",
    ]
    return "\n".join(header) + "\n\n" + "\n".join(lines) + "\n"


def domain_sizes(domains: Iterable[Domain]) -> pd.DataFrame:
    """One row per domain: grid size, free cells N, thin walls, each robot's start and goal
    as (row, column), and the length of each robot's shortest path in moves (the numbers
    behind the book's drawings of the paper's Figs. 2 and 4)."""
    from coordlearn.paper.plotting import thin_walls  # same floor; only for this table

    rows = []
    for d in domains:
        (s1, s2), (g1, g2) = d.starts, d.goals

        def rc(s: int, d: Domain = d) -> str:
            return f"({d.coords[s, 0]}, {d.coords[s, 1]})"

        rows.append(
            {
                "domain": d.name,
                "grid (rows × columns)": f"{d.height} × {d.width}",
                "free cells N": d.n_cells,
                "thin walls": len(thin_walls(d)),
                "R1: start → goal": f"{rc(s1)} → {rc(g1)}",
                "R2: start → goal": f"{rc(s2)} → {rc(g2)}",
                "shortest paths": f"{d.distances_from(s1)[g1]}, {d.distances_from(s2)[g2]}",
            }
        )
    return pd.DataFrame(rows)


def count_table(domains: Iterable[Domain], paper: pd.DataFrame) -> pd.DataFrame:
    """States and Q values of IL (N, 4N) and JSAL (N^2, 16 N^2) from the maps, beside the
    paper's (``paper``: :func:`coordlearn.experiment.reporting.paper_tables` indexed by
    domain and approach), as "states / Q values" strings with thousands separators."""

    def pair(states: float, q: float) -> str:
        return f"{int(states):,} / {int(q):,}"

    rows = []
    for d in domains:
        N = d.n_cells
        il, jsal = paper.loc[(d.name, "IL")], paper.loc[(d.name, "JSAL")]
        ours = (N, 4 * N, N**2, 16 * N**2)
        theirs = tuple(
            int(x) for x in (il["states"], il["q_values"], jsal["states"], jsal["q_values"])
        )
        rows.append(
            {
                "domain": d.name,
                "IL: N / 4N": pair(ours[0], ours[1]),
                "IL (paper)": pair(theirs[0], theirs[1]),
                "JSAL: N² / 16N²": pair(ours[2], ours[3]),
                "JSAL (paper)": pair(theirs[2], theirs[3]),
                "agrees": "yes" if ours == theirs else "no",
            }
        )
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- Algorithm 3 by hand


def corridor_map_text(length: int = 5) -> str:
    """The text of a map of one corridor of ``length`` cells, robot 1 at the west end and
    robot 2 at the east end, each robot's goal the other's start (as on the large maps): the
    smallest map on which the book works Algorithm 3 by hand."""
    if length < 2:
        raise ValueError(f"a corridor needs at least 2 cells, got {length}")
    row = " ".join(["1", *["."] * (length - 2), "2"])
    edge = "+" + "-+" * length
    header = [
        "name: corridor",
        f"title: A corridor of {length} cells",
        "figure: none (a worked example of the book, not a domain of the paper)",
        f"cells: {length}",
        "goals: swap",
        "source: coordlearn.paper.teaching.corridor_map_text",
        "confidence: exact (made for the example)",
    ]
    return "\n".join(header) + "\n\n" + "\n".join([edge, f"|{row}|", edge]) + "\n"


def algorithm3_by_hand(
    domain: Domain, collisions: Sequence[tuple[Sequence[int], int]], decay: float
) -> pd.DataFrame:
    """Algorithm 3 for one robot, one collision after another, with the package's own code
    (:func:`coordlearn.learners.idl.adjust_degrees`, which normalises at every collision as
    the listing does).

    ``collisions`` lists, per collision, the cells of the trajectory that led to it (Algorithm
    2's trajectory_list, emptied at each episode's start) and the conflict cell ``u`` (the cell
    the robot acted from); ``decay`` is the trace decay (``gamma ** lambda`` as printed).
    Every trace, psi and xi starts as Algorithm 2, line 1 says (0, 0 and 1).  Returns one row
    per collision and cell: whether the cell is on the trajectory, the diffusion ``f`` of
    equation (11) from the conflict cell, the trace of equation (12), psi of (14) and xi.
    """
    from coordlearn.learners.idl import adjust_degrees, diffusion_matrix

    n = domain.n_cells
    trace, psi, xi = np.zeros(n), np.zeros(n), np.ones(n)
    diffusion = diffusion_matrix(domain)
    rows = []
    for k, (cells, conflict) in enumerate(collisions, start=1):
        in_traj = np.zeros(n, dtype=np.bool_)
        in_traj[list(cells)] = True
        adjust_degrees(int(conflict), in_traj, trace, psi, xi, diffusion, float(decay), True)
        for c in range(n):
            rows.append(
                {
                    "collision": k,
                    "cell": c,
                    "on the trajectory": bool(in_traj[c]),
                    "f": float(diffusion[conflict, c]),
                    "trace": float(trace[c]),
                    "psi": float(psi[c]),
                    "xi": float(xi[c]),
                }
            )
    return pd.DataFrame(rows)
