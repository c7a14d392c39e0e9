"""IDL-pooled: IDL for n robots with one independent degree and no identities (beyond the
paper: the second of Section IV's two solutions).

Section IV: "The other solution is simply to disregard agents' identities and build a joint
Q-value table for all the agents.  Only an overall independent degree is estimated during
learning in this case.  This solution is based on the idea that when an agent detects a
conflict, this agent might not care who caused this conflict."  So each robot i keeps, as
in IDL (:mod:`coordlearn.learners.idl`), a local table Q_i(s_i, a_i), one independent degree
xi_i(s) per cell and one sparse joint-state table Q_c, and Algorithm 3 runs on xi_i after a
collision with *any* robot.

**How Q_c is keyed.**  A joint state is the robot's cell and the set of cells of every
robot it sees (active, within the perception distance R by IDL's ``vision_metric``, as
Algorithm 2, line 6), without identities.  The cells a robot in cell s can see are s plus
one of K fixed offsets (dr, dc): every offset at which two cells of the map are within
vision, listed in increasing (dr, dc) order (K = 12 for R = 2 and the Euclidean metric:
the cells at most 2 grid steps away); offset (0, 0), a robot on the same cell, is never
seen.  The robots seen make a K-bit mask m (bit b set when a robot stands at offset b),
and with n robots at most n - 1 bits are set.  The row of the joint state is

    row(s, m) = s * M + rank(m),

where rank numbers the M masks with at most n - 1 bits set in increasing order (rank(0) =
0: no robot seen, never a row of Q_c).  So two robots seen at the same two cells give the
same row whichever robots they are, and at n = 2 (M = K + 1) a row is the pair (s_i, s_j) of
IDL's ``s_i * N + s_j``, and the run is IDL's number for number.

A step: a robot draws tau (line 4); with xi_i(s_i) <= tau and at least one robot in vision
it acts on Q_c(row, .) (lines 5-10), else on Q_i; the update (lines 14-17) and Algorithm 3
are IDL's.  States = N + |Q_c| (the rows added, averaged over the robots), Q values = 4
States, as Tables II and III count them.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from coordlearn.compiled import loop
from coordlearn.env import rng
from coordlearn.env.domains import Domain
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
from coordlearn.learners.registry import register
from coordlearn.learners.rules import NO_UPDATE, epsilon_greedy, row_max, td_target
from coordlearn.learners.team import TeamApproach, masks_up_to, team_bootstrap
from coordlearn.open_points import code

#: Most offsets a pooled joint state may use (the mask rank table has 2**K entries).
MAX_OFFSETS = 20


class PooledTables(NamedTuple):
    """What one IDL-pooled run learnt, per robot (first axis): ``q`` (n, N, 4); ``qc``
    (n, N * M, 4) and ``present`` (n, N * M) the joint-state table by ``row(s, m)``;
    ``xi``, ``trace``, ``psi`` (n, N)."""

    q: np.ndarray
    qc: np.ndarray
    present: np.ndarray
    xi: np.ndarray
    trace: np.ndarray
    psi: np.ndarray

    @property
    def joint_states(self) -> np.ndarray:
        return self.present.sum(axis=1)


class PooledSetup(NamedTuple):
    """The per-run constants of :func:`idl_pooled_loop`."""

    offset_bit: np.ndarray  # (N, N) the bit of t's offset from s when s sees t, else -1
    mask_rank: np.ndarray  # (2**K,) rank of a mask with at most n - 1 bits, else -1
    masks: int  # M, the masks with at most n - 1 bits
    diffusion: np.ndarray  # (N, N) equation (11)
    decay: float  # the trace decay of equation (12)
    normalise_episode: bool
    qc_init: int
    reset_trajectory: bool
    conflict_next: bool
    xi_window: int


class PooledScratch(NamedTuple):
    step: TeamArrays
    perceived: np.ndarray  # (n,) robot i acts on Q_c in this step
    js: np.ndarray  # (n,) its joint-state row
    in_traj: np.ndarray  # (n, N) trajectory_list as membership flags


def offsets(domain: Domain, vision: np.ndarray, radius: float) -> list[tuple[int, int]]:
    """The offsets (dr, dc) at which some cell of the map sees another, sorted."""
    s, t = np.nonzero(vision <= radius)
    keep = s != t
    diff = domain.coords[t[keep]] - domain.coords[s[keep]]
    return sorted({(int(dr), int(dc)) for dr, dc in diff})


def pooled_keys(
    domain: Domain, vision: np.ndarray, radius: float, robots: int
) -> tuple[np.ndarray, np.ndarray, int]:
    """``offset_bit``, ``mask_rank`` and M of :class:`PooledSetup` (the module docstring)."""
    offs = offsets(domain, vision, radius)
    if len(offs) > MAX_OFFSETS:
        raise ValueError(
            f"IDL-pooled keys a joint state by the offsets of the robots it sees: "
            f"{len(offs)} offsets within R = {radius:g} on {domain.name}, more than "
            f"{MAX_OFFSETS} (a table of 2**{len(offs)} masks per cell); use a smaller R"
        )
    bit = {o: b for b, o in enumerate(offs)}
    n = domain.n_cells
    diff = domain.coords[None, :, :] - domain.coords[:, None, :]
    offset_bit = np.full((n, n), -1, np.int64)
    for s in range(n):
        for t in range(n):
            if s != t and vision[s, t] <= radius:
                offset_bit[s, t] = bit[(int(diff[s, t, 0]), int(diff[s, t, 1]))]
    k = len(offs)
    popcount = np.array([bin(m).count("1") for m in range(2**k)])
    allowed = popcount <= robots - 1
    rank = np.full(2**k, -1, np.int64)
    rank[allowed] = np.arange(int(allowed.sum()), dtype=np.int64)
    return offset_bit, rank, int(allowed.sum())


@loop
def idl_pooled_loop(world, k, stream, episodes, log, tables, setup, counts, scratch):
    """Algorithm 2 for n robots with pooled joint states (the module docstring) into
    ``log``; ``counts[i]`` collects robot i's (actions taken, actions taken from Q_c)."""
    moves, starts, goals = world
    q, qc, present, xi, trace, psi = tables
    (
        offset_bit,
        mask_rank,
        masks,
        diffusion,
        decay,
        normalise_episode,
        qc_init,
        reset_trajectory,
        conflict_next,
        xi_window,
    ) = setup
    s, perceived, js, in_traj = scratch
    robots = starts.shape[0]
    in_traj[:, :] = False
    for ep in range(episodes):
        slot = team_start(log, ep, starts, s)
        if reset_trajectory:
            in_traj[:, :] = False
        t = 0
        while t < k.step_cap:
            for i in range(robots):
                perceived[i] = False
                if not s.active[i]:
                    continue
                tau = rng.random(stream)  # line 4
                p = s.pos[i]
                mask = 0
                if xi[i, p] <= tau:  # line 5; line 6: the robots in vision, without identities
                    for j in range(robots):
                        if j != i and s.active[j]:
                            b = offset_bit[p, s.pos[j]]
                            if b >= 0:
                                mask |= np.int64(1) << b
                if mask != 0:
                    perceived[i] = True
                    row = p * masks + mask_rank[mask]
                    js[i] = row
                    if not present[i, row]:  # lines 8-9
                        present[i, row] = True
                        if qc_init == QC_COPY:
                            for a in range(4):
                                qc[i, row, a] = q[i, p, a]
                        elif qc_init == QC_ZERO:
                            qc[i, row] = 0.0
                        else:
                            qc[i, row] = k.initial_q
                    s.act[i] = epsilon_greedy(qc[i, row], k.epsilon, k.tie_random, stream)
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
                    if perceived[i]:
                        qc[i, js[i], a] += k.alpha * (target - qc[i, js[i], a])
                    else:
                        q[i, s.pos[i], a] += k.alpha * (target - q[i, s.pos[i], a])
            if collided:  # line 18: whoever it collided with, the one xi of the robot
                for i in range(robots):
                    if s.hit[i]:
                        conflict = s.nxt[i] if conflict_next else s.pos[i]
                        adjust_degrees(
                            conflict,
                            in_traj[i],
                            trace[i],
                            psi[i],
                            xi[i],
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
                normalise_xi(psi[i], xi[i])


def idl_decay(options: IDLOptions, gamma: float, lam: float) -> float:
    """The trace decay of equation (12) under IDL's ``decay`` option."""
    return float(gamma**lam if options.decay == "gamma_pow_lambda" else gamma * lam)


class IDLPooled(TeamApproach):
    """IDL for n robots, pooled: one xi per robot and cell, Q_c keyed by the robot's cell
    and the set of cells it sees robots in."""

    name = "IDL-POOLED"
    two_robot = "IDL"

    def __init__(self, options: IDLOptions | None = None) -> None:
        self.options = options or IDLOptions()

    def _run(self, ctx: Context) -> RunResult:
        o = self.options
        n = ctx.domain.n_cells
        robots = len(ctx.domain.starts)
        radius = float(ctx.params.perception_distance)
        offset_bit, mask_rank, masks = pooled_keys(
            ctx.domain, vision_distances(ctx.domain, o.vision_metric), radius, robots
        )
        q0 = ctx.kernel.initial_q
        tables = PooledTables(
            q=np.full((robots, n, 4), q0),
            qc=np.full((robots, n * masks, 4), q0),
            present=np.zeros((robots, n * masks), dtype=np.bool_),
            xi=np.ones((robots, n)),
            trace=np.zeros((robots, n)),
            psi=np.zeros((robots, n)),
        )
        setup = PooledSetup(
            offset_bit,
            mask_rank,
            masks,
            diffusion_matrix(ctx.domain),
            idl_decay(o, ctx.params.gamma, ctx.params.trace_decay),
            o.normalise == "episode",
            code(o, "qc_init"),
            o.trajectory_reset == "episode",
            o.conflict_cell == "next",
            int(o.xi_window),
        )
        counts = np.zeros((robots, 2), dtype=np.int64)
        scratch = PooledScratch(
            TeamArrays.allocate(robots),
            np.zeros(robots, np.bool_),
            np.zeros(robots, np.int64),
            np.zeros((robots, n), np.bool_),
        )
        idl_pooled_loop(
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
        return RunResult(
            ctx.log,
            states=states,
            actions=4,
            q_values=4 * states,
            independent_degree=tables.xi.copy(),
            extras={"joint_states": joint, "coordinated_fraction": coordinated},
            tables=tables,
        )


def pooled_bytes(n_cells: int, robots: int) -> float:
    """The bytes of an IDL-pooled run at R = 2 (Euclidean: K = 12 offsets): every robot's
    Q_c (4 values and a flag per row), and the (N, N) offset, vision and diffusion tables."""
    rows = n_cells * masks_up_to(12, robots - 1)
    return robots * 33.0 * rows + 24.0 * n_cells * n_cells + 8.0 * 2**12


register(
    "IDL-POOLED",
    IDLPooled,
    options="idl",
    default_options=IDLOptions(),
    memory=lambda n: pooled_bytes(n, 2),
    team_memory=pooled_bytes,
    order=42,
    color="#bcbd22",
    extra=True,
    description="IDL for n robots, one xi and anonymous joint states (Section IV's second "
    "solution; beyond the paper)",
)
