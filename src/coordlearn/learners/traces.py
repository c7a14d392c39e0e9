"""Watkins's Q(lambda) with replacing traces, for the baselines' checked negative.

The paper's Table I lists lambda = 0.8 among the parameters of every approach, so one might
read IL and JSAL as Q(lambda) learners.  ``DynamicsConfig.baseline_trace = True`` makes
them so (Sutton & Barto, section 12.10): every visited (state, action) entry gets trace 1, each
TD error moves all traced entries by alpha * delta * e, traces decay by gamma * lambda, and an
exploratory (non-greedy) action cuts them all.  Traces below 1e-4 are dropped; only the
entries that are still traced are kept in a short list, so the cost does not grow with the
size of JSAL's joint table.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from coordlearn.compiled import helper

#: Longest trace list: (0.95 * 0.8) ** 40 < 1e-4, and one entry joins per step.
TRACE_LENGTH = 64
TRACE_FLOOR = 1e-4


class Traces(NamedTuple):
    """The traces of ``n_lists`` learners over a Q table of ``table_size`` entries."""

    e: np.ndarray  # (n_lists, table_size) the trace of every entry
    buf: np.ndarray  # (n_lists, TRACE_LENGTH) the entries still traced
    nbuf: np.ndarray  # (n_lists,) how many


def allocate(n_lists: int, table_size: int) -> Traces:
    """Empty traces (allocated outside the compiled loop, which cannot allocate)."""
    return Traces(
        np.zeros((n_lists, table_size)),
        np.zeros((n_lists, TRACE_LENGTH), dtype=np.int64),
        np.zeros(n_lists, dtype=np.int64),
    )


@helper
def clear(e, buf, nbuf, i):
    """Cut every trace of list i (after an exploratory action, or at an episode's start)."""
    for j in range(nbuf[i]):
        e[i, buf[i, j]] = 0.0
    nbuf[i] = 0


@helper
def visit(e, buf, nbuf, i, idx):
    """Replacing trace: entry ``idx`` (a flat index into the Q table) gets trace 1."""
    if e[i, idx] == 0.0:
        buf[i, nbuf[i]] = idx
        nbuf[i] += 1
    e[i, idx] = 1.0


@helper
def apply(q_flat, e, buf, nbuf, i, step, decay):
    """Q += step * e over the traced entries, then e *= decay (dropping the tiny ones)."""
    m = 0
    for j in range(nbuf[i]):
        b = buf[i, j]
        q_flat[b] += step * e[i, b]
        e[i, b] *= decay
        if e[i, b] < TRACE_FLOOR:
            e[i, b] = 0.0
        else:
            buf[i, m] = b
            m += 1
    nbuf[i] = m
