"""The multiverse's Latin hypercube (``lhs.latin_hypercube``): balanced columns, distinct
rows, and the maximin choice among candidate designs (Morris & Mitchell 1995)."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from coordlearn.experiment import design as lhs


def test_maximin_scores_the_closest_pair_and_how_many_are_that_close():
    # Hamming distances: rows 0-1 differ in 1 factor, 0-2 in 2, 1-2 in 1
    design = np.array([[0, 0], [0, 1], [1, 1]])
    assert lhs._maximin(design) == (1.0, -2)
    assert lhs._maximin(np.array([[0, 0, 0], [1, 1, 1]])) == (3.0, -1)
    assert lhs._maximin(np.array([[0, 1], [0, 1], [1, 0]])) == (0.0, -1)  # a repeated row
    assert lhs._maximin(np.array([[2, 2]])) == (float("inf"), 0)
    # more distance is better, then fewer pairs at the smallest distance
    assert lhs._maximin(design) > lhs._maximin(np.array([[0, 0], [0, 1], [0, 1]]))
    assert (1.0, -1) > (1.0, -2)


def test_repeated_rows_are_made_distinct_keeping_every_columns_levels():
    design = np.array([[0, 0], [0, 0], [1, 1], [1, 1]])
    rows = lhs._distinct_rows(design, np.random.default_rng(0))
    assert len({tuple(r) for r in rows.tolist()}) == 4
    for j in range(2):
        assert sorted(rows[:, j].tolist()) == sorted(design[:, j].tolist())
    with pytest.raises(ValueError, match="could not draw 2 distinct readings"):
        lhs._distinct_rows(np.array([[0], [0]]), np.random.default_rng(0))


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("levels, size", [([3, 3, 3], 20), ([2, 2, 2, 2], 12), ([5, 2, 4], 11)])
def test_a_sample_has_balanced_columns_and_distinct_rows(levels, size, seed):
    design = lhs.latin_hypercube(levels, size, seed)
    assert design.shape == (size, len(levels))
    assert len({tuple(r) for r in design.tolist()}) == size
    for j, n in enumerate(levels):
        counts = Counter(design[:, j].tolist())
        assert set(counts) <= set(range(n))
        assert set(counts.values()) <= {size // n, -(-size // n)}, (j, counts)
        assert len(counts) == min(n, size)


@pytest.mark.xfail(
    strict=True,
    reason="_distinct_rows only takes swaps that add a distinct row, and can stall short of a "
    "(nearly) full grid: 8 of 40 seeds fail for 16 rows of 2 x 2 x 2 x 2, 18 of 40 for 32 of "
    "2^5, although the full grid itself is such a design (in experiment/design.py)",
)
def test_a_full_grid_can_always_be_drawn():
    design = lhs.latin_hypercube([2, 2, 2, 2], 16, 2)
    assert len({tuple(r) for r in design.tolist()}) == 16


def test_the_design_is_the_seeds_and_only_the_seeds():
    a = lhs.latin_hypercube([4, 3, 5], 12, 7)
    assert np.array_equal(a, lhs.latin_hypercube([4, 3, 5], 12, 7))
    assert not np.array_equal(a, lhs.latin_hypercube([4, 3, 5], 12, 8))


def test_maximin_spreads_the_readings_further_than_one_draw(monkeypatch):
    """With one candidate the closest two readings of a 12-reading sample over six 3-level
    factors differ in fewer factors, on average over seeds, than with the maximin choice
    among :data:`lhs._LHS_CANDIDATES`; and the chosen design is never worse than the first
    candidate drawn from the same seed."""
    levels, size = [3] * 6, 12
    spread = {}
    for candidates in (1, lhs._LHS_CANDIDATES):
        monkeypatch.setattr(lhs, "_LHS_CANDIDATES", candidates)
        spread[candidates] = [
            lhs._maximin(lhs.latin_hypercube(levels, size, seed)) for seed in range(30)
        ]
    one, many = spread[1], spread[lhs._LHS_CANDIDATES]
    # the first candidate is the same draw in both (the candidates come from one stream)
    assert all(m >= o for m, o in zip(many, one))
    assert np.mean([m[0] for m in many]) > np.mean([o[0] for o in one])


def test_only_small_samples_compare_candidates(monkeypatch):
    calls = []
    real = lhs._maximin

    def counting(design):
        calls.append(len(design))
        return real(design)

    monkeypatch.setattr(lhs, "_maximin", counting)
    monkeypatch.setattr(lhs, "_LHS_MAXIMIN_SIZE", 10)
    lhs.latin_hypercube([4, 4, 4], 10, 0)
    assert len(calls) == lhs._LHS_CANDIDATES
    calls.clear()
    lhs.latin_hypercube([4, 4, 4], 11, 0)  # above the size: one draw only
    assert len(calls) == 1


def test_impossible_samples_are_refused():
    with pytest.raises(ValueError, match="at least one reading"):
        lhs.latin_hypercube([2, 2], 0, 0)
    with pytest.raises(ValueError, match="5 distinct rows cannot be drawn from 4"):
        lhs.latin_hypercube([2, 2], 5, 0)
