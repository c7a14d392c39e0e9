"""The random stream of the compiled loops: a Mersenne Twister held in an explicit array.

Every compiled learning loop draws its exploration (epsilon-greedy, Section V-A), its random
tie-breaks and IDL's tau (Algorithm 2, line 4) from one :func:`stream` seeded with the run's
seed.  The stream is MT19937 and draws exactly what Numba's own ``np.random.seed(seed)``
followed by ``np.random.random()`` / ``np.random.randint(n)`` would (``tests/test_rng.py``
checks this number for number), so the results are those of the global generator.

Why not the global generator?  Numba keeps it in thread-local storage and fetches it through
a C helper on every draw; with the state in an array that the loop owns, a draw costs about
1.6 ns instead of 8 (``benchmarks/benchmark.py`` shows what that does to a step), and the
learners draw several numbers per step.  An explicit state is
also what Gymnasium and NumPy recommend (no hidden global), and is safe in threads.

The layout is ``state[0:624]`` the twister's words, ``state[624:1248]`` the same words
tempered (done for all 624 at once after each twist, where the loop vectorises, instead of
once per draw) and ``state[1248]`` the index of the next word (624 means "twist first").
"""

from __future__ import annotations

import numpy as np

from coordlearn.compiled import helper

_N = 624
_M = 397
_INDEX = 2 * _N
#: MT19937's 624 words, their tempered copies and the index of the next word.
STATE_SIZE = 2 * _N + 1


@helper
def seed_stream(state: np.ndarray, seed: int) -> None:
    """Seed ``state`` in place as MT19937's ``init_genrand(seed)`` (seed taken mod 2**32)."""
    s = np.uint32(seed & 0xFFFFFFFF)
    for pos in range(_N):
        state[pos] = s
        s = np.uint32(np.uint32(1812433253) * (s ^ (s >> np.uint32(30))) + np.uint32(pos + 1))
    state[_INDEX] = _N


@helper
def stream(seed: int) -> np.ndarray:
    """A new stream seeded with ``seed``."""
    state = np.empty(STATE_SIZE, np.uint32)
    seed_stream(state, seed)
    return state


@helper
def _twist(state):
    """Regenerate all 624 words (the reference implementation's three loops) and temper
    them into ``state[624:1248]``.

    Inlined into every draw rather than called: with a call on a draw's path, Numba counts
    references to ``state`` around each draw in a loop that keeps reference counting, which
    made a draw five times slower.
    """
    upper = np.uint32(0x80000000)
    lower = np.uint32(0x7FFFFFFF)
    matrix = np.uint32(0x9908B0DF)
    one = np.uint32(1)
    for i in range(_N - _M):
        y = (state[i] & upper) | (state[i + 1] & lower)
        state[i] = state[i + _M] ^ (y >> one) ^ (matrix * (y & one))
    for i in range(_N - _M, _N - 1):
        y = (state[i] & upper) | (state[i + 1] & lower)
        state[i] = state[i + _M - _N] ^ (y >> one) ^ (matrix * (y & one))
    y = (state[_N - 1] & upper) | (state[0] & lower)
    state[_N - 1] = state[_M - 1] ^ (y >> one) ^ (matrix * (y & one))
    for i in range(_N):
        t = state[i]
        t ^= t >> np.uint32(11)
        t ^= (t << np.uint32(7)) & np.uint32(0x9D2C5680)
        t ^= (t << np.uint32(15)) & np.uint32(0xEFC60000)
        t ^= t >> np.uint32(18)
        state[_N + i] = t
    state[_INDEX] = 0


@helper
def next_uint32(state: np.ndarray) -> np.uint32:
    """The next tempered 32-bit word."""
    i = state[_INDEX]
    if i >= _N:
        _twist(state)
        i = 0
    state[_INDEX] = i + 1
    return state[_N + i]


@helper
def random(state: np.ndarray) -> float:
    """A uniform double in [0, 1) from two words (``genrand_res53``), as ``np.random.random``."""
    a = next_uint32(state) >> np.uint32(5)
    b = next_uint32(state) >> np.uint32(6)
    return (a * 67108864.0 + b) / 9007199254740992.0


@helper
def randint(state: np.ndarray, n: int) -> int:
    """A uniform integer in [0, n) for 1 <= n <= 2**32, as Numba's ``np.random.randint(n)``:
    the low bits of one word, rejected until below n (never rejected when n is a power of 2).
    """
    if n == 1:
        return 0
    bits = 0
    m = n - 1
    while m > 0:
        bits += 1
        m >>= 1
    mask = np.uint32(0xFFFFFFFF) >> np.uint32(32 - bits)
    while True:
        r = np.int64(next_uint32(state) & mask)
        if r < n:
            return int(r)
