"""JSAL for n robots (beyond the paper): one learner over the joint state and joint action.

The joint state of n robots is ``s_1 N^(n-1) + ... + s_n`` (robot 1 the most significant
digit in base N), the joint action ``a_1 4^(n-1) + ... + a_n``; the learner earns the sum of
the robots' rewards, and each robot executes its part.  The table has N^n rows of 4^n
values, so it grows as (4N)^n: the registry's memory hint lets the command line refuse a
run whose table does not fit before anything is allocated.  At n = 2 it is the paper's JSAL
(:mod:`coordlearn.learners.jsal`) number for number.  States = N^n, Actions = 4^n.
"""

from __future__ import annotations

import numpy as np

from coordlearn.compiled import helper, loop
from coordlearn.env import rng
from coordlearn.env.nrobots import TeamArrays, team_advance, team_record, team_start, team_step
from coordlearn.learners import traces
from coordlearn.learners.base import Context, QTables, RunResult
from coordlearn.learners.registry import register
from coordlearn.learners.rules import (
    NO_UPDATE,
    TERMINAL,
    UPDATE_NEXT,
    UPDATE_START,
    UPDATE_TERMINAL,
    greedy,
    row_max,
    td_target,
)
from coordlearn.learners.team import TeamApproach

#: The largest joint table index that int64 arithmetic may reach.
MAX_ENTRIES = 2**62


@helper
def joint_index(cells, n_cells):
    """The joint state of the cells (robot 1 the most significant digit in base N)."""
    idx = 0
    for i in range(cells.shape[0]):
        idx = idx * n_cells + cells[i]
    return idx


@helper
def _allowed(ja, flags, robots):
    # joint action ja keeps the part of every robot without its flag at action 0
    rest = ja
    for i in range(robots - 1, -1, -1):
        if not flags[i] and rest % 4 != 0:
            return False
        rest //= 4
    return True


@helper
def _hold_arrived(ja, flags, robots):
    # joint action ja with the part of every robot without its flag set to action 0 (for
    # two robots, jsal_loop's (ja // 4) * 4 or ja % 4)
    out = 0
    scale = 1
    rest = ja
    for i in range(robots - 1, -1, -1):
        if flags[i]:
            out += (rest % 4) * scale
        rest //= 4
        scale *= 4
    return out


@helper
def _all(flags):
    for i in range(flags.shape[0]):
        if not flags[i]:
            return False
    return True


@helper
def team_jsal_greedy(q_row, active, k, stream):
    """Greedy joint action; with ``jsal_fixed_arrived`` the arrived robots' parts are held at
    action 0 and only the joint actions that keep them there compete, in increasing order
    (as ``jsal.jsal_greedy``'s strided slices for two robots)."""
    if not k.jsal_fixed_arrived or _all(active):
        return greedy(q_row, k.tie_random, stream)
    robots = active.shape[0]
    best = 0.0
    idx = -1
    count = 0
    for ja in range(q_row.shape[0]):
        if not _allowed(ja, active, robots):
            continue
        v = q_row[ja]
        if idx < 0:
            best = v
            idx = ja
            count = 1
        elif v > best:
            best = v
            idx = ja
            count = 1
        elif v == best and k.tie_random:
            count += 1
            if rng.random(stream) * count < 1.0:
                idx = ja
    return idx


@helper
def team_jsal_max(q_row, next_active, k):
    """max_a' Q(s', a') over the joint actions the policy can take in s' (under
    ``jsal_fixed_arrived``, those that keep the robots that will have arrived at 0)."""
    if not k.jsal_fixed_arrived or _all(next_active):
        return row_max(q_row)
    robots = next_active.shape[0]
    best = q_row[0]  # joint action 0 is always allowed
    for ja in range(1, q_row.shape[0]):
        if _allowed(ja, next_active, robots) and q_row[ja] > best:
            best = q_row[ja]
    return best


@helper
def team_joint_bootstrap(s, starts, n_cells, collided, k):
    """Like ``rules.joint_bootstrap_pair`` for n robots: after a collision the start
    cells (of the colliding robots, and of all when the collision ends the episode) or the
    cells moved into, or :data:`~coordlearn.learners.rules.TERMINAL` / ``NO_UPDATE``;
    ``TERMINAL`` once every robot has arrived."""
    robots = s.pos.shape[0]
    if collided:
        mode = k.collision_update
        if mode == UPDATE_TERMINAL:
            return TERMINAL
        if mode != UPDATE_START and mode != UPDATE_NEXT:
            return NO_UPDATE
        idx = 0
        for i in range(robots):
            c = s.nxt[i]
            if mode == UPDATE_START and (s.hit[i] or k.collision_ends):
                c = starts[i]
            idx = idx * n_cells + c
        return idx
    finished = True
    for i in range(robots):
        if s.active[i] and not s.reached[i]:
            finished = False
    if finished:
        return TERMINAL
    return joint_index(s.nxt, n_cells)


@loop
def jsal_n_loop(world, k, stream, episodes, log, q, tr, vmax, s, next_active):
    """Learn ``episodes`` episodes into ``log``; ``q`` is the ``(N^n, 4^n)`` joint table,
    ``vmax`` its cached row maxima (exact, as in ``jsal.jsal_loop``), ``s`` the
    :class:`~coordlearn.env.nrobots.TeamArrays` scratch and ``next_active`` an n-element
    scratch of flags."""
    moves, starts, goals = world
    e, buf, nbuf = tr
    n_cells = moves.shape[0]
    robots = starts.shape[0]
    actions = q.shape[1]
    qf = q.reshape(-1)
    for ep in range(episodes):
        slot = team_start(log, ep, starts, s)
        if k.use_trace:
            traces.clear(e, buf, nbuf, 0)
        t = 0
        while t < k.step_cap:
            js = joint_index(s.pos, n_cells)
            if k.jsal_joint_exploration and rng.random(stream) < k.epsilon:
                ja = rng.randint(stream, actions)
                if k.jsal_fixed_arrived and not _all(s.active):
                    # the arrived robots' parts are held at the first action here too, so
                    # that the update reaches an entry the fixed policy reads (as jsal_loop)
                    ja = _hold_arrived(ja, s.active, robots)
            else:
                ja = team_jsal_greedy(q[js], s.active, k, stream)
            rest = ja
            for i in range(robots - 1, -1, -1):
                s.act[i] = rest % 4
                rest //= 4
            if not k.jsal_joint_exploration:
                ja = 0
                for i in range(robots):
                    if s.active[i] and rng.random(stream) < k.epsilon:
                        s.act[i] = rng.randint(stream, 4)
                    ja = ja * 4 + s.act[i]
            if k.use_trace:
                # Watkins: exploration cuts traces; greedy is over the joint actions the
                # policy can take (those that hold the arrived robots under
                # jsal_fixed_arrived; team_jsal_max is row_max otherwise), as jsal_loop
                if q[js, ja] != team_jsal_max(q[js], s.active, k):
                    traces.clear(e, buf, nbuf, 0)
                traces.visit(e, buf, nbuf, 0, js * actions + ja)
            collided = team_step(moves, goals, s, k, stream)
            b = team_joint_bootstrap(s, starts, n_cells, collided, k)
            if b != NO_UPDATE:
                # the joint learner earns every robot's reward and pays a move cost for each
                # active robot (td_target takes one)
                reward = 0.0
                n_active = 0
                for i in range(robots):
                    if s.active[i]:
                        reward += s.rew[i]
                        n_active += 1
                    next_active[i] = s.active[i] and not s.reached[i]
                nmax = 0.0
                if b >= 0 and k.jsal_fixed_arrived:
                    nmax = team_jsal_max(q[b], next_active, k)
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
            team_record(log, ep, t, slot, s)
            if collided:
                log.collided[ep] = True
            t += 1
            if team_advance(s, collided, starts, k):
                break
        log.steps[ep] = t


def joint_table_bytes(n_cells: int, robots: int) -> float:
    """The bytes of JSAL's run for ``robots`` robots: the joint Q (4^n per joint state), its
    row maxima, and as much again as the Q for the traces (264 N^2 at n = 2)."""
    return 8.0 * float(n_cells) ** robots * (2 * 4.0**robots + 1)


class JSALN(TeamApproach):
    """Joint-state-action learning for n robots: States = N^n, Actions = 4^n."""

    name = "JSAL-N"
    two_robot = "JSAL"

    def _run(self, ctx: Context) -> RunResult:
        n = ctx.domain.n_cells
        robots = len(ctx.domain.starts)
        states, actions = n**robots, 4**robots
        if states * actions > MAX_ENTRIES:
            raise ValueError(
                f"JSAL's joint table for {robots} robots on {ctx.domain.name} would hold "
                f"{states:,} x {actions:,} values, beyond what can be indexed"
            )
        q = np.full((states, actions), ctx.kernel.initial_q)
        jsal_n_loop(
            ctx.world,
            ctx.kernel,
            ctx.stream,
            ctx.params.episodes,
            ctx.log.arrays,
            q,
            traces.allocate(1, q.size if ctx.kernel.use_trace else 1),
            np.full(states, ctx.kernel.initial_q),
            TeamArrays.allocate(robots),
            np.zeros(robots, np.bool_),
        )
        return RunResult(
            ctx.log,
            states=states,
            actions=actions,
            q_values=float(states) * actions,
            tables=QTables(q),
        )


register(
    "JSAL-N",
    lambda _: JSALN(),
    memory=lambda n: joint_table_bytes(n, 2),
    team_memory=joint_table_bytes,
    order=51,
    color="#9467bd",
    cost=lambda n: float(n * n),
    extra=True,
    team_of="JSAL",
    description="JSAL for n robots (beyond the paper)",
)
