"""Shortest distances in moves on a domain's move table (``moves[s, a]``, the cell reached
from cell ``s`` by action ``a``): from one cell (:func:`bfs`) and between every pair of
cells (:func:`all_pairs_distances`, the matrix behind
:attr:`coordlearn.env.domains.Domain.distances`)."""

from __future__ import annotations

import numpy as np

#: Most free cells for which :attr:`Domain.distances` builds the all-pairs matrix: the int64
#: matrix then takes at most 800 MB.  The paper's largest map (CMU) has 133 cells.
MAX_DISTANCE_CELLS = 10_000
# (source, cell) pairs handled per block of the all-pairs BFS: bounds its scratch memory.
_BFS_BLOCK_PAIRS = 1 << 22


def bfs(moves: list[list[int]], source: int) -> list[int]:
    """Distances in moves from ``source`` over a move table given as lists (-1: unreachable).

    Plain lists: one pass over the cells and their moves, without numpy's per-element cost.
    """
    dist = [-1] * len(moves)
    dist[source] = 0
    frontier, level = [source], 0
    while frontier:
        level += 1
        reached = []
        for s in frontier:
            for t in moves[s]:
                if dist[t] < 0:
                    dist[t] = level
                    reached.append(t)
        frontier = reached
    return dist


def all_pairs_distances(moves: np.ndarray, what: str) -> np.ndarray:
    """The ``(N, N)`` read-only int64 distance matrix of a move table, by BFS from every cell.

    The searches of a block of sources advance together, one level per step, over a flat
    array of (source, cell) pairs: every pair enters a frontier once, so the work is
    N x (N + edges) array operations, and the number of Python steps is the number of levels.
    """
    n = int(moves.shape[0])
    if n > MAX_DISTANCE_CELLS:
        raise ValueError(
            f"{what}: {n} free cells; the all-pairs distance matrix would need "
            f"{n * n * 8 / 2**20:.0f} MiB ({n} x {n} int64), above the limit of "
            f"MAX_DISTANCE_CELLS = {MAX_DISTANCE_CELLS} cells; use distances_from(cell)"
        )
    dist = np.full((n, n), -1, dtype=np.int64)
    flat = dist.reshape(-1)  # a view: pair (source, cell) is flat[source * n + cell]
    block = max(1, min(n, _BFS_BLOCK_PAIRS // max(n, 1)))
    for lo in range(0, n, block):
        sources = np.arange(lo, min(lo + block, n), dtype=np.int64)
        front = sources * n + sources
        flat[front] = 0
        level = 0
        while front.size:
            level += 1
            base = front - front % n  # source * n of each pair
            reached = (base[:, None] + moves[front % n]).ravel()
            reached = reached[flat[reached] < 0]
            # Several frontier cells can reach the same cell: keep one copy of each pair.
            # Each candidate writes its own tag (distinct, below -1); whichever write lands
            # last, exactly one copy of each pair then reads back its own tag.
            tags = -2 - np.arange(reached.size, dtype=np.int64)
            flat[reached] = tags
            front = reached[flat[reached] == tags]
            flat[front] = level
    dist.setflags(write=False)
    return dist


__all__ = ["MAX_DISTANCE_CELLS", "all_pairs_distances", "bfs"]
