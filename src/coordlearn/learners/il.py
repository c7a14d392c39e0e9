"""IL: independent learners (Section V-A-1a).

Each robot runs one-step Q-learning (equation (2)) on its own table Q_i(s_i, a_i) over its
own cell, ignoring the other robot entirely.
"""

from __future__ import annotations

import numpy as np

from coordlearn.compiled import loop
from coordlearn.env.dynamics import advance_pair, record_pair, record_start, step_pair
from coordlearn.learners import traces
from coordlearn.learners.base import Approach, Context, QTables, RunResult
from coordlearn.learners.registry import register
from coordlearn.learners.rules import NO_UPDATE, bootstrap, epsilon_greedy, row_max, td_target


@loop
def il_loop(world, k, stream, episodes, log, q, tr):
    """Learn ``episodes`` episodes into ``log`` (:class:`~coordlearn.env.dynamics.LogArrays`);
    ``q`` is the ``(2, N, 4)`` pair of Q-tables.

    ``tr`` holds the Q(lambda) traces (:class:`coordlearn.learners.traces.Traces`), used only
    when ``k.use_trace``.
    """
    moves, starts, goals = world
    e, buf, nbuf = tr
    n = moves.shape[0]
    qf = q.reshape(-1)
    # The two robots' choices and updates are written out rather than looped over or put in
    # helpers: Numba then keeps the robots' state in registers, which doubles the speed.
    for ep in range(episodes):
        p0, p1, on0, on1 = starts[0], starts[1], True, True
        record_start(log, ep, starts)
        slot = log.sample_of[ep]
        if k.use_trace:
            for i in range(2):
                traces.clear(e, buf, nbuf, i)
        t = 0
        while t < k.step_cap:
            a0 = 0
            a1 = 0
            if on0:
                a0 = epsilon_greedy(q[0, p0], k.epsilon, k.tie_random, stream)
                if k.use_trace:
                    if q[0, p0, a0] != row_max(q[0, p0]):
                        traces.clear(e, buf, nbuf, 0)  # Watkins: exploration cuts traces
                    traces.visit(e, buf, nbuf, 0, p0 * 4 + a0)
            if on1:
                a1 = epsilon_greedy(q[1, p1], k.epsilon, k.tie_random, stream)
                if k.use_trace:
                    if q[1, p1, a1] != row_max(q[1, p1]):
                        traces.clear(e, buf, nbuf, 1)
                    traces.visit(e, buf, nbuf, 1, (n + p1) * 4 + a1)
            n0, n1, r0, r1, g0, g1, collided = step_pair(
                moves, goals, p0, p1, a0, a1, on0, on1, k, stream
            )
            if on0:
                b = bootstrap(collided, g0, n0, starts[0], k)
                if b != NO_UPDATE:
                    nmax = row_max(q[0, b]) if b >= 0 else 0.0
                    step = k.alpha * (td_target(r0, b, nmax, k) - q[0, p0, a0])
                    if k.use_trace:
                        traces.apply(qf, e, buf, nbuf, 0, step, k.trace_decay)
                    else:
                        q[0, p0, a0] += step
            if on1:
                b = bootstrap(collided, g1, n1, starts[1], k)
                if b != NO_UPDATE:
                    nmax = row_max(q[1, b]) if b >= 0 else 0.0
                    step = k.alpha * (td_target(r1, b, nmax, k) - q[1, p1, a1])
                    if k.use_trace:
                        traces.apply(qf, e, buf, nbuf, 1, step, k.trace_decay)
                    else:
                        q[1, p1, a1] += step
            record_pair(log, ep, t, slot, n0, n1, on0, on1, r0, r1, g0, g1)
            if collided:
                log.collided[ep] = True
            t += 1
            p0, p1, on0, on1, done = advance_pair(
                p0, p1, on0, on1, n0, n1, g0, g1, collided, starts, k
            )
            if done:
                break
        log.steps[ep] = t


class IL(Approach):
    """Independent Q-learners: States = N, Actions = 4, Q values = 4N."""

    name = "IL"

    def _run(self, ctx: Context) -> RunResult:
        n = ctx.domain.n_cells
        q = np.full((2, n, 4), ctx.kernel.initial_q)
        log = ctx.log
        il_loop(
            ctx.world,
            ctx.kernel,
            ctx.stream,
            ctx.params.episodes,
            log.arrays,
            q,
            traces.allocate(2, q.size if ctx.kernel.use_trace else 1),
        )
        return RunResult(log, states=n, actions=4, q_values=4 * n, tables=QTables(q))


register(
    "IL",
    lambda _: IL(),
    order=10,
    color="#7f7f7f",
    in_paper=True,
    description="independent Q-learners (Section V-A-1a)",
)
