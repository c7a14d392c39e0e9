"""CL: coordinated learning with an off-line coordinated region (Section V-A-1c).

**A reconstruction.**  The paper's benchmark CL is its references [36] (Yu, Zhang & Ren,
Concurrency and Computation: Practice and Experience 26(1), 2014) and [43] (AI 2011, LNAI
7106), whose full text is not public here.  This module rebuilds it from what the paper says
(the reproduction notes, ``book/notes.md``, section 4) and from the counts of Tables II/III
(section 3),
behind the same :class:`~.base.Approach` interface, so that a more faithful version can
replace it without touching anything else.  What the paper states: CL first learns
independently for N_off = 1,000 episodes while collecting statistics; a statistical method
with threshold delta = 95% determines "the center of coordinated states"; R_1 = 2 (CL1) or
R_2 = 4 (CL2) is the scanning distance; in coordinated states the robots use joint
state-action information; Q values are updated "according to the different transitions
between independent and coordinated states" with "an optimistic estimation of the unobserved
agents", which "always chooses the highest Q value based on the available information".

The reconstruction, one compiled loop (:func:`cl_loop`) with an off-line and an on-line phase:

1. **Off-line phase** (episodes 1..N_off): independent Q-learning, step for step the same as
   IL (:mod:`.il`; with the same seed the first N_off episodes are identical to IL's), while
   counting robot-robot collisions per cell.  *The cell of a collision* is the cell both robots
   moved into; a swap (when the dynamics count one as a collision) puts half a collision in
   each of the two cells, so every collision weighs 1.
2. **Centres and region** (after episode N_off): the centres are chosen from the collision
   counts by :attr:`CLOptions.centre_rule` with threshold delta (below); the coordinated region
   C is every cell within R/2 grid steps (shortest path, ``domain.distances``) of a centre.
   No collision at all in the off-line phase gives no centre, C is empty and CL stays IL.
3. **Observation and coordinated step**: a robot in C scans for its partner; it observes the
   partner when the partner is active and (:attr:`CLOptions.scan_check`) within R grid steps,
   or (without the check) in C.  When both robots are in C and observe each other, the step is
   *coordinated*: they act on one joint table over (s_1, s_2) and the 16 joint actions
   a_1 * 4 + a_2 (robot 1 first, as JSAL), each executing its part of the greedy joint action
   and exploring on its own part with probability epsilon (per robot, as JSAL's
   ``per_robot``).  With a single centre every two cells of C are within R of each other, so
   the scan check matters only with several centres.
4. **Optimistic estimate**: a robot in C that does *not* observe its active partner acts
   epsilon-greedily on est(a_i) = max over the partner's cells s_j in C (s_j != s_i) and
   actions a_j of the *created* joint entries; when no joint state with the robot at s_i was
   created yet it falls back to its own Q_i(s_i, .).  A robot in C that observes its partner
   outside C knows the joint state is independent and acts on Q_i (the paper's estimate is "of
   the unobserved agents"; :attr:`CLOptions.seen_outside` = ``optimistic`` uses the estimate
   then too).  A robot outside C, or alone on the grid (its partner has arrived and left), is
   independent and acts on Q_i.
5. **Updates**, the four cases of sparse tabular Q-learning (Kok & Vlassis 2004), classifying
   the state a step starts from (coordinated as in 3, else independent) and the state it
   bootstraps from (the cells :func:`~coordlearn.learners.rules.bootstrap_cell` gives; coordinated
   when both are non-terminal and pass the test of 3):

   * independent -> independent: Q_i(s_i, a_i) <- r_i + gamma max Q_i(s_i', .) (exactly IL);
   * independent -> coordinated: Q_i(s_i, a_i) <- r_i + gamma (1/2) max_a Q(s', a);
   * coordinated -> coordinated: Q(s, a) <- r_1 + r_2 + gamma max_a Q(s', a);
   * coordinated -> independent: Q(s, a) <- sum_i (r_i + gamma max Q_i(s_i', .)), a robot that
     arrives (or a terminal collision) contributing its reward alone.

   Collisions, goal arrival, ``collision_update`` and the learning-only ``move_cost`` (one per
   active robot) follow the shared dynamics exactly as IL and JSAL do (CL always learns by
   one-step Q-learning: ``baseline_trace``, the baselines' Q(lambda) variant, is ignored, so
   with it set the off-line phase is no longer IL's).  A step in which a robot
   acted on the optimistic estimate is an independent step: it updates Q_i, so the estimate
   itself learns nothing from it (the over-estimation the paper blames for CL's collisions).
   With :attr:`CLOptions.optimistic_bootstrap` the independent value max Q_i(s_i', .) of a
   next cell where the robot would act on the estimate is replaced by (1/2) max of the estimate
   (the paper's "update Q values ... by giving an optimistic estimation"); off by default.

**Joint entries** are created when first used: the first time a joint state is acted in or
bootstrapped from, all its 16 entries are created at once, each initialised to
Q_1(s_1, a_1) + Q_2(s_2, a_2); a boolean flag per entry makes the count exact.  The optimistic
estimate reads created entries only and creates none.  With ``collision_update =
bootstrap_next`` a collision inside C bootstraps from the joint state (s, s) the robots
collided in, which is then created too, so up to c^2 (not c (c - 1)) joint states can exist.
Q_i is kept for the cells of C too (the fallback of 4 and the independent bootstrap values
need it); the counts below follow the tables, which do not count it.

**Counts** (the tables' formula, the reproduction notes' section 3), with N free cells and
c = |C|: States = N - c + c^2 / 2 (c local states replaced by c^2 joint states counted half per
robot), Q values = 4 (N - c) + (created joint entries) / 2, Actions = Q values / States.

**The centre statistic** (:attr:`CLOptions.centre_rule`, :mod:`.cl_regions`): the default,
``peak``, takes as centres the cells whose collision count is at least delta of the most-hit
cell's; the measurements behind that choice (each rule's region sizes against the tables' on
HG and TR, 25 seeds) are in the reproduction notes, ``book/notes.md``, section 4.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np

from coordlearn.compiled import helper, loop
from coordlearn.env import rng
from coordlearn.env.dynamics import StepArrays, advance, env_step, record_step, start_episode
from coordlearn.learners.base import Approach, Context, RunResult
from coordlearn.learners.cl_regions import CENTRE_RULES, find_centres, mark_region
from coordlearn.learners.registry import register
from coordlearn.learners.rules import (
    NO_UPDATE,
    bootstrap_cell,
    epsilon_greedy,
    greedy,
    joint_bootstrap,
    row_max,
    td_target,
)
from coordlearn.open_points import check_closed, code, open_point

JOINT_EXPLORATIONS = ("per_robot", "joint")
SEEN_OUTSIDE = ("independent", "optimistic")


@dataclass(frozen=True)
class CLOptions:
    """The points the reconstruction of CL leaves open.

    Attributes:
        centre_rule: how the centres of coordinated states follow from the collision counts
            with threshold delta: ``peak`` (every cell holding at least delta of the most-hit
            cell's count), ``cover`` (add centres greedily, each the one whose R/2-region adds
            the most collisions, until the region holds at least delta of them), ``mass`` (the
            fewest cells that together hold at least delta of all counted collisions, most-hit
            first), ``share_total`` (every cell holding at least 1 - delta of all collisions)
            or ``share_max`` (at least 1 - delta of the most-hit cell's count).  Ties go to
            the lower cell index.
        scan_check: a robot in C observes its partner only within R grid steps (shortest
            path); otherwise it observes it whenever the partner is in C.
        seen_outside: what a robot in C does when it observes its partner outside C:
            ``independent`` (acts on Q_i) or ``optimistic`` (acts on the optimistic estimate,
            as when the partner is unobserved).
        optimistic_bootstrap: an independent update whose next cell is one where the robot
            would act on the optimistic estimate bootstraps from (1/2) max of that estimate
            instead of max Q_i.
        joint_exploration: in a coordinated step, ``per_robot`` (each robot's part of the
            joint action is random with probability epsilon) or ``joint`` (the whole joint
            action is random with probability epsilon).
    """

    centre_rule: str = open_point(
        "peak",
        group="cl",
        section="4",
        point="CL's centres of coordinated states",
        wording="CL's centres follow the {} rule",
        values=CENTRE_RULES,
        closed=True,
        evidence="[tables] gives HG's c = 3 / 9 in 25 of 25 seeds (cl module)",
    )
    scan_check: bool = open_point(
        True,
        group="cl",
        section="4",
        point="CL scans only within R",
        wording="a CL robot in C {}",
        values=(True, False),
        labels={True: "observes its partner only within R", False: "observes it anywhere in C"},
        evidence="[paper] R is the scanning distance",
    )
    seen_outside: str = open_point(
        "independent",
        group="cl",
        section="4",
        point="CL robot that sees its partner outside C",
        wording="a CL robot that sees its partner outside C acts {}",
        values=SEEN_OUTSIDE,
        closed=True,
        labels={"independent": "on Q_i", "optimistic": "on the optimistic estimate"},
        evidence="[paper] the estimate is 'of the unobserved agents'",
    )
    optimistic_bootstrap: bool = open_point(
        False,
        group="cl",
        section="4",
        point="CL bootstraps from the optimistic estimate",
        wording="CL's independent updates bootstrap from the optimistic estimate: {}",
        values=(False, True),
        evidence="[choice] off",
    )
    joint_exploration: str = open_point(
        "per_robot",
        group="cl",
        section="4",
        point="CL's joint exploration",
        wording="CL explores {} in coordinated states",
        values=JOINT_EXPLORATIONS,
        closed=True,
        labels={"per_robot": "per robot", "joint": "on the joint action"},
        evidence="[choice] as JSAL's per-robot exploration",
    )

    def __post_init__(self) -> None:
        check_closed(self)

    def replace(self, **changes: Any) -> CLOptions:
        return replace(self, **changes)


class CLTables(NamedTuple):
    """What one CL run learnt and found.

    ``q`` (2, N, 4) the local tables Q_i; ``joint`` (N, N, 16) the joint table, entry
    [s_1, s_2, a_1 * 4 + a_2], meaningful only where ``created`` (N, N, 16) is set;
    ``collisions`` (N,) the off-line collision counts per cell; ``centres`` and ``region``
    (N,) the centre cells and the coordinated region C.
    """

    q: np.ndarray
    joint: np.ndarray
    created: np.ndarray
    collisions: np.ndarray
    centres: np.ndarray
    region: np.ndarray

    @property
    def coordinated_cells(self) -> int:
        return int(self.region.sum())

    @property
    def joint_entries(self) -> int:
        return int(self.created.sum())


class CLSetup(NamedTuple):
    """The per-run constants of :func:`cl_loop`: the geometry and the options."""

    dist: np.ndarray  # (N, N) shortest paths in moves (-1: unreachable)
    n_off: int  # N_off, the off-line episodes
    delta: float  # the threshold of the centre statistic
    radius: int  # R, the scanning distance
    rule: int  # code(CLOptions.centre_rule): its index in CENTRE_RULES
    scan_check: bool  # CLOptions.scan_check
    seen_outside_optimistic: bool  # CLOptions.seen_outside == "optimistic"
    optimistic_bootstrap: bool  # CLOptions.optimistic_bootstrap
    joint_explore: bool  # CLOptions.joint_exploration == "joint"


class CLScratch(NamedTuple):
    """Scratch space of :func:`cl_loop` (a compiled loop cannot allocate)."""

    step: StepArrays
    bcell: np.ndarray  # (2,) the cell each robot's update bootstraps from
    est: np.ndarray  # (4,) an optimistic estimate
    members: np.ndarray  # (N,) the cells of C, first n_members of them

    @classmethod
    def allocate(cls, n_cells: int) -> CLScratch:
        return cls(
            StepArrays.allocate(), np.zeros(2, np.int64), np.zeros(4), np.zeros(n_cells, np.int64)
        )


# --------------------------------------------------------------------------- compiled core


@helper
def partner_seen(s_i, s_j, region, dist, radius, scan_check):
    """Whether a robot in cell s_i observes its (present) partner in cell s_j: within R grid
    steps (``scan_check``), or else whenever the partner is in C."""
    if scan_check:
        return dist[s_i, s_j] >= 0 and dist[s_i, s_j] <= radius
    return region[s_j]


@helper
def coordinated_pair(s0, s1, region, dist, radius, scan_check):
    """Whether two present robots in cells s0 and s1 are in a coordinated joint state: both
    in C and observing each other."""
    return region[s0] and region[s1] and partner_seen(s0, s1, region, dist, radius, scan_check)


@helper
def uses_estimate(s_i, s_j, region, dist, radius, scan_check, seen_outside_optimistic):
    """Whether robot i in s_i (in C, not coordinated, partner present in s_j) acts on (and,
    with the option, bootstraps from) the optimistic estimate rather than on Q_i."""
    if not region[s_i]:
        return False
    if seen_outside_optimistic:
        return True
    return not partner_seen(s_i, s_j, region, dist, radius, scan_check)


@helper
def ensure_joint(s0, s1, q, joint, created):
    """Create the 16 joint entries of (s0, s1) on first use, from Q_1(s0, a1) + Q_2(s1, a2)."""
    if created[s0, s1, 0]:
        return
    for a0 in range(4):
        for a1 in range(4):
            joint[s0, s1, a0 * 4 + a1] = q[0, s0, a0] + q[1, s1, a1]
            created[s0, s1, a0 * 4 + a1] = True


@helper
def optimistic_row(i, s, members, n_members, joint, created, est):
    """est[a_i] = max over the partner's cells of C (other than s) and its actions of the
    created joint entries with robot i at s; return False when none exists."""
    found = False
    for a in range(4):
        est[a] = -np.inf
    for m in range(n_members):
        z = members[m]
        if z == s:
            continue
        # the joint table is indexed (robot 1's cell, robot 2's cell)
        s0, s1 = (s, z) if i == 0 else (z, s)
        if not created[s0, s1, 0]:
            continue
        found = True
        for a0 in range(4):
            for a1 in range(4):
                v = joint[s0, s1, a0 * 4 + a1]
                mine = a0 if i == 0 else a1
                if v > est[mine]:
                    est[mine] = v
    return found


@helper
def independent_value(i, b, b_other, tables, setup, members, n_members, est):
    """The value an independent next state b of robot i bootstraps from: max_a Q_i(b, a), or
    (``optimistic_bootstrap``) half the optimistic estimate when robot i would act on it there
    (``b_other`` is the partner's next cell, negative when it is gone)."""
    q, joint, created, region = tables.q, tables.joint, tables.created, tables.region
    if (
        setup.optimistic_bootstrap
        and b_other >= 0
        and uses_estimate(
            b,
            b_other,
            region,
            setup.dist,
            setup.radius,
            setup.scan_check,
            setup.seen_outside_optimistic,
        )
    ):
        if optimistic_row(i, b, members, n_members, joint, created, est):
            return 0.5 * row_max(est)
    return row_max(q[i, b])


@loop
def cl_loop(world, k, stream, episodes, log, tables, setup, scratch):
    """Learn ``episodes`` episodes (the module docstring's steps 1 to 5) into ``log``
    (:class:`~coordlearn.env.dynamics.LogArrays`).

    ``tables`` (:class:`CLTables`: the tables, and the collision counts, centres and region,
    all (N,)) are filled in place; ``setup`` is :class:`CLSetup`, ``scratch``
    :class:`CLScratch`.  Returns the number of centres.
    """
    moves, starts, goals = world
    q, joint, created, counts, centres, region = tables
    (
        dist,
        n_off,
        delta,
        radius,
        rule,
        scan_check,
        seen_outside_optimistic,
        optimistic_bootstrap,
        joint_explore,
    ) = setup
    s_arrays, bcell, est, members = scratch
    pos, active, act, nxt, rew, reached = s_arrays
    n = moves.shape[0]
    n_members = 0
    n_centres = 0
    for s in range(n):
        region[s] = False
    for ep in range(episodes + 1):
        if ep == min(n_off, episodes):  # end of the off-line phase: centres and region
            n_centres = find_centres(counts, delta, rule, dist, radius, centres)
            mark_region(centres, dist, radius, region)
            n_members = 0
            for s in range(n):
                if region[s]:
                    members[n_members] = s
                    n_members += 1
        if ep == episodes:
            break
        start_episode(log, ep, starts, s_arrays)
        t = 0
        while t < k.step_cap:
            coord = (
                active[0]
                and active[1]
                and coordinated_pair(pos[0], pos[1], region, dist, radius, scan_check)
            )
            ja = 0
            if coord:
                ensure_joint(pos[0], pos[1], q, joint, created)
                if joint_explore and rng.random(stream) < k.epsilon:
                    ja = rng.randint(stream, 16)
                    act[0] = ja // 4
                    act[1] = ja % 4
                else:
                    ja = greedy(joint[pos[0], pos[1]], k.tie_random, stream)
                    act[0] = ja // 4
                    act[1] = ja % 4
                    if not joint_explore:
                        for i in range(2):
                            if rng.random(stream) < k.epsilon:
                                act[i] = rng.randint(stream, 4)
                        ja = act[0] * 4 + act[1]
            else:
                for i in range(2):
                    if active[i]:
                        if (
                            active[1 - i]
                            and uses_estimate(
                                pos[i],
                                pos[1 - i],
                                region,
                                dist,
                                radius,
                                scan_check,
                                seen_outside_optimistic,
                            )
                            and optimistic_row(i, pos[i], members, n_members, joint, created, est)
                        ):
                            act[i] = epsilon_greedy(est, k.epsilon, k.tie_random, stream)
                        else:
                            act[i] = epsilon_greedy(q[i, pos[i]], k.epsilon, k.tie_random, stream)
            collided = env_step(world, k, s_arrays, stream)
            if collided and ep < n_off:
                if nxt[0] == nxt[1]:
                    counts[nxt[0]] += 1.0
                else:  # a swap: half a collision in each cell
                    counts[nxt[0]] += 0.5
                    counts[nxt[1]] += 0.5
            # the state each robot's update bootstraps from, and whether it is coordinated
            for i in range(2):
                bcell[i] = (
                    bootstrap_cell(i, collided, s_arrays, starts, k) if active[i] else NO_UPDATE
                )
            next_coord = (
                bcell[0] >= 0
                and bcell[1] >= 0
                and coordinated_pair(bcell[0], bcell[1], region, dist, radius, scan_check)
            )
            if coord:
                b = joint_bootstrap(collided, s_arrays, starts, n, k)
                if b != NO_UPDATE:
                    if next_coord:  # coordinated -> coordinated
                        ensure_joint(bcell[0], bcell[1], q, joint, created)
                        nmax = row_max(joint[bcell[0], bcell[1]])
                        # td_target takes one move cost; the joint entry pays one per robot
                        target = td_target(rew[0] + rew[1], b, nmax, k) - k.move_cost
                    else:  # coordinated -> independent
                        target = 0.0
                        for i in range(2):
                            nmax = 0.0
                            if bcell[i] >= 0:
                                nmax = independent_value(
                                    i,
                                    bcell[i],
                                    bcell[1 - i],
                                    tables,
                                    setup,
                                    members,
                                    n_members,
                                    est,
                                )
                            target += td_target(rew[i], bcell[i], nmax, k)
                    joint[pos[0], pos[1], ja] += k.alpha * (target - joint[pos[0], pos[1], ja])
            else:
                for i in range(2):
                    if not active[i] or bcell[i] == NO_UPDATE:
                        continue
                    nmax = 0.0
                    if next_coord:  # independent -> coordinated
                        ensure_joint(bcell[0], bcell[1], q, joint, created)
                        nmax = 0.5 * row_max(joint[bcell[0], bcell[1]])
                    elif bcell[i] >= 0:  # independent -> independent
                        nmax = independent_value(
                            i, bcell[i], bcell[1 - i], tables, setup, members, n_members, est
                        )
                    target = td_target(rew[i], bcell[i], nmax, k)
                    q[i, pos[i], act[i]] += k.alpha * (target - q[i, pos[i], act[i]])
            record_step(log, ep, t, s_arrays)
            if collided:
                log.collided[ep] = True
            t += 1
            if advance(s_arrays, collided, starts, k):
                break
        log.steps[ep] = t
    return n_centres


# --------------------------------------------------------------------------- interface


def cl_counts(
    n_cells: int, coordinated_cells: int, joint_entries: int
) -> tuple[float, float, float]:
    """(States, Actions, Q values) as Tables II/III count them for CL."""
    c = coordinated_cells
    states = n_cells - c + c * c / 2.0
    q_values = 4.0 * (n_cells - c) + joint_entries / 2.0
    return states, q_values / states, q_values


class CL(Approach):
    """Coordinated learning with an off-line region (a reconstruction of refs [36], [43]).

    ``variant`` 1 uses the scanning distance R_1 (``params.scanning_distance_cl1``), 2 uses
    R_2 (``params.scanning_distance_cl2``).  The run's result holds the learnt tables and the
    region (:class:`CLTables`) as ``tables``.
    """

    def __init__(self, variant: int = 1, options: CLOptions | None = None) -> None:
        if variant not in (1, 2):
            raise ValueError(f"variant must be 1 or 2, got {variant!r}")
        self.variant = int(variant)
        self.options = options or CLOptions()

    @property
    def name(self) -> str:  # type: ignore[override]
        return f"CL{self.variant}"

    def scanning_distance(self, params) -> int:
        return int(
            params.scanning_distance_cl1 if self.variant == 1 else params.scanning_distance_cl2
        )

    def _run(self, ctx: Context) -> RunResult:
        n = ctx.domain.n_cells
        opts = self.options
        q = np.full((2, n, 4), ctx.kernel.initial_q)
        joint = np.zeros((n, n, 16))
        created = np.zeros((n, n, 16), dtype=np.bool_)
        tables = CLTables(
            q, joint, created, np.zeros(n), np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.bool_)
        )
        setup = CLSetup(
            np.ascontiguousarray(ctx.domain.distances, dtype=np.int64),
            int(ctx.params.offline_episodes),
            float(ctx.params.delta),
            self.scanning_distance(ctx.params),
            code(opts, "centre_rule"),
            bool(opts.scan_check),
            opts.seen_outside == "optimistic",
            bool(opts.optimistic_bootstrap),
            opts.joint_exploration == "joint",
        )
        log = ctx.log
        n_centres = cl_loop(
            ctx.world,
            ctx.kernel,
            ctx.stream,
            ctx.params.episodes,
            log.arrays,
            tables,
            setup,
            CLScratch.allocate(n),
        )
        c = tables.coordinated_cells
        states, actions, q_values = cl_counts(n, c, tables.joint_entries)
        degree = np.tile(np.where(tables.region, 0.0, 1.0), (2, 1))
        return RunResult(
            log,
            states=states,
            actions=actions,
            q_values=q_values,
            independent_degree=degree,
            extras={
                "coordinated_cells": float(c),
                "centres": float(n_centres),
                "joint_entries": float(tables.joint_entries),
            },
            tables=tables,
        )


def _cl_factory(variant: int) -> Callable[[CLOptions], CL]:
    return lambda options: CL(variant, options)


for _variant, _color in ((1, "#ff7f0e"), (2, "#bcbd22")):
    register(
        f"CL{_variant}",
        _cl_factory(_variant),
        options="cl",
        default_options=CLOptions(),
        memory=lambda n: 152.0 * n * n,  # the joint table, its flags and the distances
        order=20 + _variant,
        color=_color,
        in_paper=True,
        description=f"coordinated learning, scanning distance R_{_variant} "
        "(a reconstruction, Section V-A-1c)",
    )
