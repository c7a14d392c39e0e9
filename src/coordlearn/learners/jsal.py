"""JSAL: joint-state-action learning (Section V-A-1b).

One learner over the joint state (s_1, s_2) and the 16 joint actions (a_1, a_2), learning
from the sum of both robots' rewards; each robot executes its part of the joint action.
"""

from __future__ import annotations

import numpy as np

from coordlearn.compiled import helper, loop
from coordlearn.env import rng
from coordlearn.env.dynamics import advance_pair, record_pair, record_start, step_pair
from coordlearn.learners import traces
from coordlearn.learners.base import Approach, Context, QTables, RunResult
from coordlearn.learners.registry import register
from coordlearn.learners.rules import NO_UPDATE, greedy, joint_bootstrap_pair, row_max, td_target


@helper
def jsal_greedy(q_row, on0, on1, k, stream):
    """Greedy joint action a_1 * 4 + a_2; with ``jsal_fixed_arrived`` an arrived robot's part
    is held at action 0 and only the other robot's four entries compete."""
    if not k.jsal_fixed_arrived or (on0 and on1):
        return greedy(q_row, k.tie_random, stream)
    if on0:
        return greedy(q_row[0:16:4], k.tie_random, stream) * 4
    return greedy(q_row[0:4], k.tie_random, stream)


@helper
def jsal_max(q_row, next0, next1, k):
    """max_a' Q(s', a') over the joint actions the policy can take in s' under
    ``jsal_fixed_arrived``: with one robot arrived, only the four with its part at 0."""
    if next0 and next1:
        return row_max(q_row)
    if next0:
        return row_max(q_row[0:16:4])
    return row_max(q_row[0:4])


@loop
def jsal_loop(world, k, stream, episodes, log, q, tr, vmax):
    """Learn ``episodes`` episodes into ``log`` (:class:`~coordlearn.env.dynamics.LogArrays`);
    ``q`` is the ``(N * N, 16)`` joint Q-table.

    ``tr`` holds the Q(lambda) traces (:class:`coordlearn.learners.traces.Traces`), used only
    when ``k.use_trace``.  ``vmax[js]`` caches max_a Q(js, a) for the one-step update (the
    maximum over 16 entries is much of a step's work); it is exact, not an approximation.
    """
    moves, starts, goals = world
    e, buf, nbuf = tr
    n = moves.shape[0]
    qf = q.reshape(-1)
    for ep in range(episodes):
        p0, p1, on0, on1 = starts[0], starts[1], True, True
        record_start(log, ep, starts)
        slot = log.sample_of[ep]
        if k.use_trace:
            traces.clear(e, buf, nbuf, 0)
        t = 0
        while t < k.step_cap:
            js = p0 * n + p1
            if k.jsal_joint_exploration and rng.random(stream) < k.epsilon:
                ja = rng.randint(stream, 16)
                if k.jsal_fixed_arrived and not (on0 and on1):
                    # an arrived robot's part is held at the first action here too, so that
                    # the update reaches an entry the fixed policy reads
                    ja = (ja // 4) * 4 if on0 else ja % 4
            else:
                ja = jsal_greedy(q[js], on0, on1, k, stream)
            a0 = ja // 4
            a1 = ja % 4
            if not k.jsal_joint_exploration:
                if on0 and rng.random(stream) < k.epsilon:
                    a0 = rng.randint(stream, 4)
                if on1 and rng.random(stream) < k.epsilon:
                    a1 = rng.randint(stream, 4)
                ja = a0 * 4 + a1
            if k.use_trace:
                # Watkins: exploration cuts traces; greedy is over the joint actions the
                # policy can take (four with one robot arrived under jsal_fixed_arrived)
                best = jsal_max(q[js], on0, on1, k) if k.jsal_fixed_arrived else row_max(q[js])
                if q[js, ja] != best:
                    traces.clear(e, buf, nbuf, 0)
                traces.visit(e, buf, nbuf, 0, js * 16 + ja)
            n0, n1, r0, r1, g0, g1, collided = step_pair(
                moves, goals, p0, p1, a0, a1, on0, on1, k, stream
            )
            b = joint_bootstrap_pair(collided, g0, g1, on0, on1, n0, n1, starts, n, k)
            if b != NO_UPDATE:
                # the joint learner earns both robots' rewards and pays a move cost for each
                # active robot (td_target takes one)
                reward = (r0 if on0 else 0.0) + (r1 if on1 else 0.0)
                n_active = int(on0) + int(on1)
                nmax = 0.0
                if b >= 0 and k.jsal_fixed_arrived:
                    nmax = jsal_max(q[b], on0 and not g0, on1 and not g1, k)
                elif b >= 0:
                    nmax = row_max(q[b]) if k.use_trace else vmax[b]
                target = td_target(reward, b, nmax, k) - (n_active - 1) * k.move_cost
                step = k.alpha * (target - q[js, ja])
                if k.use_trace:
                    traces.apply(qf, e, buf, nbuf, 0, step, k.trace_decay)
                else:
                    old = q[js, ja]
                    q[js, ja] += step
                    if q[js, ja] >= vmax[js]:
                        vmax[js] = q[js, ja]
                    elif old == vmax[js]:  # the maximum went down: look again
                        vmax[js] = row_max(q[js])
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


class JSAL(Approach):
    """Joint-state-action learning: States = N^2, Actions = 16, Q values = 16 N^2."""

    name = "JSAL"

    def _run(self, ctx: Context) -> RunResult:
        n = ctx.domain.n_cells
        q = np.full((n * n, 16), ctx.kernel.initial_q)
        log = ctx.log
        jsal_loop(
            ctx.world,
            ctx.kernel,
            ctx.stream,
            ctx.params.episodes,
            log.arrays,
            q,
            traces.allocate(1, q.size if ctx.kernel.use_trace else 1),
            np.full(n * n, ctx.kernel.initial_q),
        )
        return RunResult(log, states=n * n, actions=16, q_values=16 * n * n, tables=QTables(q))


# The joint table has N^2 rows: on the large maps JSAL's runs are the longest.
register(
    "JSAL",
    lambda _: JSAL(),
    # the joint Q (16 per joint state), its row maxima, and as much again for the traces
    memory=lambda n: 264.0 * n * n,
    order=50,
    color="#9467bd",
    in_paper=True,
    cost=lambda n: float(n * n),
    description="joint-state-action learning (Section V-A-1b)",
)
