"""The explicit stream of :mod:`coordlearn.env.rng` draws exactly what Numba's global one does."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from coordlearn.env import rng

# a draw plan: 0 = random(), n > 0 = randint(n); long enough to cross several twists
PLAN = np.random.default_rng(0).choice(np.array([0, 0, 0, 1, 2, 3, 4, 5, 7, 16, 1000]), size=4000)


# Numba's own global generator on purpose: it is the reference the explicit stream must match
@njit
def _global_draws(seed, plan):
    np.random.seed(seed)  # noqa: NPY002
    out = np.empty(plan.shape[0])
    for i in range(plan.shape[0]):
        out[i] = np.random.random() if plan[i] == 0 else np.random.randint(plan[i])  # noqa: NPY002
    return out


@njit
def _stream_draws(seed, plan):
    state = rng.stream(seed)
    out = np.empty(plan.shape[0])
    for i in range(plan.shape[0]):
        out[i] = rng.random(state) if plan[i] == 0 else rng.randint(state, plan[i])
    return out


@pytest.mark.parametrize("seed", [0, 1, 7, 12345, 2**31 - 1, 2**32 - 1])
def test_stream_matches_numbas_global_generator(seed):
    assert np.array_equal(_stream_draws(seed, PLAN), _global_draws(seed, PLAN))


def test_reference_mt19937_output():
    # init_genrand(5489) gives 3499211612 as its first word (the reference implementation's
    # published test vector) and 581869302 as its second
    state = rng.stream(5489)
    assert [int(rng.next_uint32(state)) for _ in range(2)] == [3499211612, 581869302]


def test_streams_are_independent_and_reseedable():
    a, b = rng.stream(3), rng.stream(3)
    first = [rng.random(a) for _ in range(10)]
    assert [rng.random(b) for _ in range(10)] == first  # b was not advanced by a's draws
    rng.seed_stream(a, 3)
    assert [rng.random(a) for _ in range(10)] == first
    assert [rng.random(rng.stream(4)) for _ in range(1)] != first[:1]


def test_randint_range_and_uniformity():
    state = rng.stream(11)
    draws = np.array([rng.randint(state, 5) for _ in range(10000)])
    assert draws.min() == 0 and draws.max() == 4
    assert (np.abs(np.bincount(draws) - 2000) < 200).all()
    assert {rng.randint(state, 1) for _ in range(20)} == {0}
