"""IL for n robots (beyond the paper): independent Q-learners, one per robot.

Each robot runs one-step Q-learning (equation (2)) on its own table Q_i(s_i, a_i), ignoring
the others, on the n-robot step of :mod:`coordlearn.env.nrobots`.  At n = 2 it is the
paper's IL (:mod:`coordlearn.learners.il`) number for number: the same draws in the same
order, the same updates.  States = N, Actions = 4, Q values = 4N per robot.
"""

from __future__ import annotations

import numpy as np

from coordlearn.compiled import loop
from coordlearn.env.nrobots import TeamArrays, team_start, team_step
from coordlearn.learners import traces
from coordlearn.learners.base import Context, QTables, RunResult
from coordlearn.learners.registry import register
from coordlearn.learners.rules import NO_UPDATE, epsilon_greedy, row_max, td_target
from coordlearn.learners.team import TeamApproach, team_bootstrap


@loop
def il_n_loop(world, k, stream, episodes, log, q, tr, s):
    """Learn ``episodes`` episodes into ``log``; ``q`` is the ``(n, N, 4)`` stack of the
    robots' Q tables, ``s`` the :class:`~coordlearn.env.nrobots.TeamArrays` scratch.

    ``tr`` holds the Q(lambda) traces (:mod:`coordlearn.learners.traces`), used only when
    ``k.use_trace``, as in ``il.il_loop``.
    """
    moves, starts, goals = world
    e, buf, nbuf = tr
    n_cells = moves.shape[0]
    robots = starts.shape[0]
    qf = q.reshape(-1)
    for ep in range(episodes):
        slot = team_start(log, ep, starts, s)
        if k.use_trace:
            for i in range(robots):
                traces.clear(e, buf, nbuf, i)
        t = 0
        while t < k.step_cap:
            for i in range(robots):  # robot 1 draws first, as in il_loop
                a = 0
                if s.active[i]:
                    p = s.pos[i]
                    a = epsilon_greedy(q[i, p], k.epsilon, k.tie_random, stream)
                    if k.use_trace:
                        if q[i, p, a] != row_max(q[i, p]):
                            traces.clear(e, buf, nbuf, i)  # Watkins: exploration cuts traces
                        traces.visit(e, buf, nbuf, i, (i * n_cells + p) * 4 + a)
                s.act[i] = a
            collided = team_step(moves, goals, s, k, stream)
            # per robot in one pass: its update, what the log records (team_record) and
            # its move on (team_advance); each robot's update reads only its own table
            stop = collided and k.collision_ends
            done = True
            for i in range(robots):
                if s.active[i]:
                    p = s.pos[i]
                    b = team_bootstrap(i, s, starts, k)
                    if b != NO_UPDATE:
                        a = s.act[i]
                        nmax = row_max(q[i, b]) if b >= 0 else 0.0
                        step = k.alpha * (td_target(s.rew[i], b, nmax, k) - q[i, p, a])
                        if k.use_trace:
                            traces.apply(qf, e, buf, nbuf, i, step, k.trace_decay)
                        else:
                            q[i, p, a] += step
                    log.returns[ep, i] += s.rew[i]
                    if s.reached[i]:
                        log.arrival_step[ep, i] = t + 1
                    if slot >= 0 and t + 1 < log.trajectories.shape[1]:
                        log.trajectories[slot, t + 1, i] = s.nxt[i]
                    if not stop:
                        if s.hit[i]:
                            s.pos[i] = starts[i]
                        else:
                            s.pos[i] = s.nxt[i]
                            s.active[i] = not s.reached[i]
                elif slot >= 0 and t + 1 < log.trajectories.shape[1]:
                    log.trajectories[slot, t + 1, i] = -1
                if s.active[i]:
                    done = False
            if collided:
                log.collided[ep] = True
            t += 1
            if stop or done:
                break
        log.steps[ep] = t


class ILN(TeamApproach):
    """Independent Q-learners for n robots: States = N, Actions = 4, Q values = 4N."""

    name = "IL-N"
    two_robot = "IL"

    def _run(self, ctx: Context) -> RunResult:
        n = ctx.domain.n_cells
        robots = len(ctx.domain.starts)
        q = np.full((robots, n, 4), ctx.kernel.initial_q)
        il_n_loop(
            ctx.world,
            ctx.kernel,
            ctx.stream,
            ctx.params.episodes,
            ctx.log.arrays,
            q,
            traces.allocate(robots, q.size if ctx.kernel.use_trace else 1),
            TeamArrays.allocate(robots),
        )
        return RunResult(ctx.log, states=n, actions=4, q_values=4 * n, tables=QTables(q))


register(
    "IL-N",
    lambda _: ILN(),
    order=11,
    color="#7f7f7f",
    extra=True,
    team_of="IL",
    # every robot's Q_i, and as much again for the traces
    team_memory=lambda n, robots: 2 * 4 * 8.0 * n * robots,
    memory=lambda n: 2 * 4 * 8.0 * n * 2,
    description="IL for n robots (beyond the paper)",
)
