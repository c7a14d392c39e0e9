"""IDL-pairwise: IDL for n robots with one independent degree per pair of robots (beyond the
paper: the first of Section IV's two solutions).

Section IV: "One is to differentiate the identity of each agent and let an agent estimate
the independent degrees with each of other agents individually.  In this case, a joint
Q-value table is built for each pair of agents during the CL process. ... The former
solution seems to have the potential to achieve a better performance than the latter but
costs a higher computational complexity."  So each robot i keeps a local table Q_i, and for
every other robot j an independent degree xi_ij(s) per cell (with its own eligibility
traces and psi) and a sparse joint-state table Q_c^ij over (s_i, s_j), row s_i * N + s_j,
exactly IDL's (:mod:`coordlearn.learners.idl`) table for the pair.

A step of robot i: it draws one tau (Algorithm 2, line 4).  The partners it may coordinate
with are the active robots j in vision (line 6) with xi_ij(s_i) <= tau (line 5); if there
are any it acts on Q_c^ij of the one it depends on most (the smallest xi_ij(s_i); ties to
the lower robot number) and updates that row (line 15), else it acts on and updates Q_i.
A collision of robots i and j runs Algorithm 3 on xi_ij (and on xi_ji for robot j), with
robot i's trajectory; a robot that collides with several at once adjusts each pair.  At
n = 2 this is IDL, number for number.  States = N + the joint states of all of a robot's
tables (averaged over the robots), Q values = 4 States, as Tables II and III count them;
the run's independent degree per robot and cell is its smallest xi_ij over the partners.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from coordlearn.compiled import loop
from coordlearn.env import rng
from coordlearn.env.nrobots import (
    TeamArrays,
    team_advance,
    team_record,
    team_start,
    team_step,
)
from coordlearn.learners.base import Context, RunResult
from coordlearn.learners.idl import (
    QC_COPY,
    QC_ZERO,
    IDLOptions,
    adjust_degrees,
    diffusion_matrix,
    normalise_xi,
    vision_distances,
)
from coordlearn.learners.idl_pooled import idl_decay
from coordlearn.learners.registry import register
from coordlearn.learners.rules import NO_UPDATE, epsilon_greedy, row_max, td_target
from coordlearn.learners.team import TeamApproach, team_bootstrap
from coordlearn.open_points import code


class PairwiseTables(NamedTuple):
    """What one IDL-pairwise run learnt: ``q`` (n, N, 4) the robots' Q_i; ``qc``
    (n, n, N * N, 4) and ``present`` (n, n, N * N) robot i's table Q_c^ij for partner j;
    ``xi``, ``trace``, ``psi`` (n, n, N) robot i's degrees with partner j (the diagonal is
    unused and xi stays 1 there)."""

    q: np.ndarray
    qc: np.ndarray
    present: np.ndarray
    xi: np.ndarray
    trace: np.ndarray
    psi: np.ndarray

    @property
    def joint_states(self) -> np.ndarray:
        """The joint states of all of each robot's tables."""
        return self.present.reshape(self.present.shape[0], -1).sum(axis=1)


class PairwiseSetup(NamedTuple):
    vision: np.ndarray  # (N, N) the distances that line 6 compares with radius
    radius: float
    diffusion: np.ndarray
    decay: float
    normalise_episode: bool
    qc_init: int
    reset_trajectory: bool
    conflict_next: bool
    xi_window: int


class PairwiseScratch(NamedTuple):
    step: TeamArrays
    partner: np.ndarray  # (n,) the robot whose Q_c robot i acts on in this step, else -1
    js: np.ndarray  # (n,) its joint-state row s_i * N + s_j
    in_traj: np.ndarray  # (n, N)


@loop
def idl_pairwise_loop(world, k, stream, episodes, log, tables, setup, counts, scratch):
    """Algorithm 2 for n robots with pairwise degrees and tables (the module docstring)
    into ``log``; ``counts[i]`` collects robot i's (actions taken, actions from a Q_c)."""
    moves, starts, goals = world
    q, qc, present, xi, trace, psi = tables
    (
        vision,
        radius,
        diffusion,
        decay,
        normalise_episode,
        qc_init,
        reset_trajectory,
        conflict_next,
        xi_window,
    ) = setup
    s, partner, js, in_traj = scratch
    n_cells = moves.shape[0]
    robots = starts.shape[0]
    in_traj[:, :] = False
    for ep in range(episodes):
        slot = team_start(log, ep, starts, s)
        if reset_trajectory:
            in_traj[:, :] = False
        t = 0
        while t < k.step_cap:
            for i in range(robots):
                partner[i] = -1
                if not s.active[i]:
                    continue
                tau = rng.random(stream)  # line 4
                p = s.pos[i]
                best = 2.0
                for j in range(robots):  # lines 5-6, pair by pair
                    if j == i or not s.active[j] or vision[p, s.pos[j]] > radius:
                        continue
                    if xi[i, j, p] <= tau and xi[i, j, p] < best:
                        best = xi[i, j, p]
                        partner[i] = j
                j = partner[i]
                if j >= 0:
                    row = p * n_cells + s.pos[j]
                    js[i] = row
                    if not present[i, j, row]:  # lines 8-9
                        present[i, j, row] = True
                        if qc_init == QC_COPY:
                            for a in range(4):
                                qc[i, j, row, a] = q[i, p, a]
                        elif qc_init == QC_ZERO:
                            qc[i, j, row] = 0.0
                        else:
                            qc[i, j, row] = k.initial_q
                    s.act[i] = epsilon_greedy(qc[i, j, row], k.epsilon, k.tie_random, stream)
                    counts[i, 1] += 1
                else:
                    s.act[i] = epsilon_greedy(q[i, p], k.epsilon, k.tie_random, stream)
                counts[i, 0] += 1
                in_traj[i, p] = True  # line 13
            collided = team_step(moves, goals, s, k, stream)
            for i in range(robots):
                if not s.active[i]:
                    continue
                b = team_bootstrap(i, s, starts, k)
                if b != NO_UPDATE:
                    nmax = row_max(q[i, b]) if b >= 0 else 0.0
                    target = td_target(s.rew[i], b, nmax, k)
                    a = s.act[i]
                    j = partner[i]
                    if j >= 0:
                        qc[i, j, js[i], a] += k.alpha * (target - qc[i, j, js[i], a])
                    else:
                        q[i, s.pos[i], a] += k.alpha * (target - q[i, s.pos[i], a])
            if collided:  # line 18, per pair: robot i's degrees with each robot it hit
                for i in range(robots):
                    if not s.hit[i]:
                        continue
                    conflict = s.nxt[i] if conflict_next else s.pos[i]
                    for j in range(robots):
                        if (s.partners[i] >> j) & 1:
                            adjust_degrees(
                                conflict,
                                in_traj[i],
                                trace[i, j],
                                psi[i, j],
                                xi[i, j],
                                diffusion,
                                decay,
                                not normalise_episode and xi_window == 1,
                            )
            team_record(log, ep, t, slot, s)
            if collided:
                log.collided[ep] = True
            t += 1
            if team_advance(s, collided, starts, k):
                break
        log.steps[ep] = t
        if (normalise_episode and xi_window == 1) or (xi_window > 1 and (ep + 1) % xi_window == 0):
            for i in range(robots):
                for j in range(robots):
                    if j != i:
                        normalise_xi(psi[i, j], xi[i, j])


class IDLPairwise(TeamApproach):
    """IDL for n robots, pairwise: one xi and one Q_c per ordered pair of robots."""

    name = "IDL-PAIRWISE"
    two_robot = "IDL"

    def __init__(self, options: IDLOptions | None = None) -> None:
        self.options = options or IDLOptions()

    def _run(self, ctx: Context) -> RunResult:
        o = self.options
        n = ctx.domain.n_cells
        robots = len(ctx.domain.starts)
        q0 = ctx.kernel.initial_q
        tables = PairwiseTables(
            q=np.full((robots, n, 4), q0),
            qc=np.full((robots, robots, n * n, 4), q0),
            present=np.zeros((robots, robots, n * n), dtype=np.bool_),
            xi=np.ones((robots, robots, n)),
            trace=np.zeros((robots, robots, n)),
            psi=np.zeros((robots, robots, n)),
        )
        setup = PairwiseSetup(
            vision_distances(ctx.domain, o.vision_metric),
            float(ctx.params.perception_distance),
            diffusion_matrix(ctx.domain),
            idl_decay(o, ctx.params.gamma, ctx.params.trace_decay),
            o.normalise == "episode",
            code(o, "qc_init"),
            o.trajectory_reset == "episode",
            o.conflict_cell == "next",
            int(o.xi_window),
        )
        counts = np.zeros((robots, 2), dtype=np.int64)
        scratch = PairwiseScratch(
            TeamArrays.allocate(robots),
            np.zeros(robots, np.int64),
            np.zeros(robots, np.int64),
            np.zeros((robots, n), np.bool_),
        )
        idl_pairwise_loop(
            ctx.world,
            ctx.kernel,
            ctx.stream,
            ctx.params.episodes,
            ctx.log.arrays,
            tables,
            setup,
            counts,
            scratch,
        )
        joint = float(tables.joint_states.mean())
        states = n + joint
        coordinated = float(counts[:, 1].sum() / max(int(counts[:, 0].sum()), 1))
        others = ~np.eye(robots, dtype=bool)
        xi = np.array([tables.xi[i][others[i]].min(axis=0) for i in range(robots)])
        return RunResult(
            ctx.log,
            states=states,
            actions=4,
            q_values=4 * states,
            independent_degree=xi,
            extras={"joint_states": joint, "coordinated_fraction": coordinated},
            tables=tables,
        )


def pairwise_bytes(n_cells: int, robots: int) -> float:
    """The bytes of an IDL-pairwise run: a Q_c (4 values and a flag per joint state) per
    ordered pair of robots, and the (N, N) vision and diffusion tables."""
    return robots * robots * 33.0 * n_cells * n_cells + 16.0 * n_cells * n_cells


register(
    "IDL-PAIRWISE",
    IDLPairwise,
    options="idl",
    default_options=IDLOptions(),
    memory=lambda n: pairwise_bytes(n, 2),
    team_memory=pairwise_bytes,
    order=41,
    color="#17becf",
    extra=True,
    description="IDL for n robots, one xi and one Q_c per pair (Section IV's first "
    "solution; beyond the paper)",
)
