"""The Latin hypercube of a sweep's ``mode = "sample"``: balanced levels, far-apart readings.

Each factor's levels appear equally often (within one) and in a random order; among a few
such draws the one whose closest two readings differ in the most factors is kept (the
maximin criterion of Morris & Mitchell 1995, "Exploratory designs for computational
experiments", *J. Statistical Planning and Inference* 43), and repeated rows are made
distinct without losing the balance.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

# Latin hypercube draws compared by the maximin criterion (only for samples up to this size:
# the criterion compares every pair of readings).
_LHS_CANDIDATES = 16
_LHS_MAXIMIN_SIZE = 1_000


def latin_hypercube(levels: Sequence[int], size: int, seed: int) -> np.ndarray:
    """A ``(size, len(levels))`` array of level indices: a Latin hypercube over factors with
    ``levels[j]`` values each, with distinct rows.

    Each column holds every level ``size // levels[j]`` or one more times (which levels get
    the extra one is drawn), in a random order.  Among :data:`_LHS_CANDIDATES` such draws
    (for up to 1,000 rows) the one whose closest two rows differ in the most factors is
    kept (maximin, Morris & Mitchell 1995), then repeated rows are made distinct by swapping
    levels between rows within a column, which keeps every column's balance.  Everything is
    drawn from ``numpy.random.default_rng(seed)``.
    """
    if size < 1:
        raise ValueError(f"a sample has at least one reading, got size {size}")
    if size > math.prod(levels):
        raise ValueError(f"{size} distinct rows cannot be drawn from {math.prod(levels)}")
    rng = np.random.default_rng(seed)
    best: np.ndarray | None = None
    best_score: tuple[float, int] | None = None
    for _ in range(_LHS_CANDIDATES if size <= _LHS_MAXIMIN_SIZE else 1):
        design = np.empty((size, len(levels)), dtype=np.int64)
        for j, n in enumerate(levels):
            column = np.tile(rng.permutation(n), -(-size // n))[:size]
            design[:, j] = rng.permutation(column)
        score = _maximin(design)
        if best_score is None or score > best_score:
            best, best_score = design, score
    assert best is not None
    return _distinct_rows(best, rng)


def _maximin(design: np.ndarray) -> tuple[float, int]:
    # (the smallest Hamming distance between two rows, minus how many pairs are that close)
    n = design.shape[0]
    if n < 2:
        return (math.inf, 0)
    dist = np.zeros((n, n), dtype=np.int64)
    for j in range(design.shape[1]):
        dist += design[:, j, None] != design[None, :, j]
    upper = dist[np.triu_indices(n, k=1)]
    low = int(upper.min())
    return (float(low), -int((upper == low).sum()))


def _distinct_rows(design: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    rows = design.copy()
    n, k = rows.shape

    def distinct(a: np.ndarray) -> int:
        return len({tuple(r) for r in a.tolist()})

    have = distinct(rows)
    for _ in range(200 * n * max(k, 1)):
        if have == n:
            return rows
        i, j, c = int(rng.integers(n)), int(rng.integers(n)), int(rng.integers(k))
        trial = rows.copy()
        trial[i, c], trial[j, c] = rows[j, c], rows[i, c]
        got = distinct(trial)
        if got > have:
            rows, have = trial, got
    if have == n:
        return rows
    raise ValueError(f"could not draw {n} distinct readings; choose a smaller size")


__all__ = ["latin_hypercube"]
