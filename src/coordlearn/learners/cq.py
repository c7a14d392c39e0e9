"""CQ-learning (De Hauwere, Vrancx & Nowé, AAMAS 2010): a reference, not one of the paper's
approaches.

Section VI of the paper names CQ-learning among the approaches that need prior knowledge:
it "depends on the assumption that each agent has already had an optimal individual policy
so that every agent can have a model of its expected rewards.  In this way, those states
where the expected rewards differed significantly from the observed rewards are marked as
dangerous states in which the other agent's state information should be considered."  The
paper could not run it; this module does, so that its rows can stand beside IDL's.  What is
implemented (the paper does not describe CQ-learning's details; they follow the algorithm
as De Hauwere et al. state it and as the public reimplementation on these maps,
GitHub tkujiraski/MARL, sets it up):

1. **The prior knowledge** (:attr:`CQ.alone_episodes`, 10,000 episodes per robot, the
   protocol's N, before the logged episodes): each robot first learns alone on the map, the
   other robot absent, with the reading's one-step Q-learning (alpha, gamma, epsilon,
   initial Q, ties, rewards, step cap), and keeps its Q_k and the mean immediate reward
   E[r | s, a] of every (cell, action) it tried.  Q_k is then fixed: CQ-learning assumes the
   single-agent policy is learnt, so only the augmented values learn afterwards.
2. **Detection** (:attr:`CQ.window` = 20, :attr:`CQ.significance` = 0.01): together, each
   robot keeps the last 20 rewards of every (cell, action) in a sliding window.  When the
   window is full and a two-sided one-sample Student t-test rejects "the mean is
   E[r | s, a]" at p < 0.01 (|t| > t(0.995, 19) = 2.861; a window of equal rewards is
   significant when it differs from the expectation), the reward also enters a window of
   (cell, action, the other robot's cell); when that window is full and significant too,
   the joint state (own cell, other's cell) is added, its values a copy of Q_k(cell).  An
   (s, a) never tried alone has no expectation and is never marked.
3. **Acting and learning**: in a cell with an added joint state whose other cell holds the
   other robot now, the robot acts epsilon-greedily on the augmented values and updates
   them, Q_aug(js, a) += alpha [r + gamma max_a' Q_k(s', a') - Q_aug(js, a)] (bootstrapping
   from the fixed single-agent values, as IDL's Q_c does, under the reading's collision
   rule); elsewhere it acts on Q_k and updates nothing.  Unlike IDL, a robot reads the other
   robot's cell wherever it is (CQ-learning assumes it can), not only within R.

States = N + the joint states added (averaged over both robots), Actions = 4, Q values = 4
States, as Tables II and III count them (the prior knowledge is not counted).  Two robots.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy import stats

from coordlearn.compiled import helper, loop
from coordlearn.env import rng
from coordlearn.env.dynamics import advance_pair, record_pair, record_start, step_pair
from coordlearn.learners.base import Approach, Context, RunResult
from coordlearn.learners.registry import register
from coordlearn.learners.rules import (
    NO_UPDATE,
    TERMINAL,
    bootstrap,
    epsilon_greedy,
    row_max,
    td_target,
)

#: CQ-learning's settings (De Hauwere et al. 2010; the values of the public reimplementation).
ALONE_EPISODES = 10_000
WINDOW = 20
SIGNIFICANCE = 0.01


class CQTables(NamedTuple):
    """What a CQ-learning run holds, per robot (first axis): ``q`` (2, N, 4) learnt alone;
    ``reward_sum``, ``reward_count`` (2, N, 4) the rewards seen alone; ``window``
    (2, N, 4, W) and ``window_count`` (2, N, 4) the sliding windows; ``joint_window``
    (2, N, 4, N, W) and ``joint_count`` (2, N, 4, N) those by the other robot's cell;
    ``qaug`` (2, N * N, 4) and ``augmented`` (2, N * N) the joint states added, row
    s_k * N + s_l."""

    q: np.ndarray
    reward_sum: np.ndarray
    reward_count: np.ndarray
    window: np.ndarray
    window_count: np.ndarray
    joint_window: np.ndarray
    joint_count: np.ndarray
    qaug: np.ndarray
    augmented: np.ndarray

    @property
    def joint_states(self) -> np.ndarray:
        return self.augmented.sum(axis=1)


class CQSetup(NamedTuple):
    alone_episodes: int
    window: int
    t_critical: float  # |t| above it rejects at the significance level


@helper
def push(buf, count, value):
    """Put ``value`` into the ring buffer ``buf`` whose ``count`` values were pushed before."""
    buf[count % buf.shape[0]] = value


@helper
def significant(buf, expected, t_critical):
    """The two-sided one-sample t-test of a full window against ``expected``."""
    w = buf.shape[0]
    mean = 0.0
    for x in range(w):
        mean += buf[x]
    mean /= w
    var = 0.0
    for x in range(w):
        var += (buf[x] - mean) ** 2
    var /= w - 1
    if var == 0.0:
        return mean != expected
    return abs(mean - expected) / np.sqrt(var / w) > t_critical


@helper
def learn_alone(world, k, stream, i, episodes, tables):
    """Step 1 of the module docstring for robot i: one-step Q-learning alone."""
    moves, starts, goals = world
    q = tables.q
    for _ in range(episodes):
        p = starts[i]
        t = 0
        while t < k.step_cap:
            a = epsilon_greedy(q[i, p], k.epsilon, k.tie_random, stream)
            failed = k.action_noise > 0.0 and rng.random(stream) < k.action_noise
            nxt = p if failed else moves[p, a]
            reached = False
            r = 0.0
            if nxt == p:
                r = 0.0 if failed else k.wall_reward
            elif nxt == goals[i]:
                r = k.goal_reward
                reached = True
            b = TERMINAL if reached else nxt
            nmax = row_max(q[i, b]) if b >= 0 else 0.0
            q[i, p, a] += k.alpha * (td_target(r, b, nmax, k) - q[i, p, a])
            tables.reward_sum[i, p, a] += r
            tables.reward_count[i, p, a] += 1
            p = nxt
            t += 1
            if reached:
                break


@helper
def observe(tables, i, p, a, other, r, n_cells, setup):
    """Step 2 of the module docstring after robot i took a in p, the other robot in cell
    ``other`` (-1 when it has left the grid) and got r."""
    count = tables.window_count[i, p, a]
    push(tables.window[i, p, a], count, r)
    tables.window_count[i, p, a] = count + 1
    seen = tables.reward_count[i, p, a]
    if count + 1 < setup.window or seen == 0 or other < 0:
        return
    expected = tables.reward_sum[i, p, a] / seen
    if not significant(tables.window[i, p, a], expected, setup.t_critical):
        return
    joint = tables.joint_count[i, p, a, other]
    push(tables.joint_window[i, p, a, other], joint, r)
    tables.joint_count[i, p, a, other] = joint + 1
    js = p * n_cells + other
    if tables.augmented[i, js] or joint + 1 < setup.window:
        return
    if significant(tables.joint_window[i, p, a, other], expected, setup.t_critical):
        tables.augmented[i, js] = True
        for b in range(4):
            tables.qaug[i, js, b] = tables.q[i, p, b]


@loop
def cq_loop(world, k, stream, episodes, log, tables, setup, counts):
    """Steps 1 to 3 of the module docstring: both robots learn alone, then ``episodes``
    logged episodes together; ``counts[i]`` collects (actions, actions from Q_aug)."""
    moves, starts, goals = world
    n = moves.shape[0]
    q, qaug, augmented = tables.q, tables.qaug, tables.augmented
    for i in range(2):
        learn_alone(world, k, stream, i, setup.alone_episodes, tables)
    for ep in range(episodes):
        p0, p1, on0, on1 = starts[0], starts[1], True, True
        record_start(log, ep, starts)
        slot = log.sample_of[ep]
        t = 0
        while t < k.step_cap:
            o0 = p1 if on1 else -1  # the other robot's cell as each robot sees it
            o1 = p0 if on0 else -1
            a0 = 0
            a1 = 0
            js0 = -1
            js1 = -1
            if on0:
                if o0 >= 0 and augmented[0, p0 * n + o0]:
                    js0 = p0 * n + o0
                    a0 = epsilon_greedy(qaug[0, js0], k.epsilon, k.tie_random, stream)
                    counts[0, 1] += 1
                else:
                    a0 = epsilon_greedy(q[0, p0], k.epsilon, k.tie_random, stream)
                counts[0, 0] += 1
            if on1:
                if o1 >= 0 and augmented[1, p1 * n + o1]:
                    js1 = p1 * n + o1
                    a1 = epsilon_greedy(qaug[1, js1], k.epsilon, k.tie_random, stream)
                    counts[1, 1] += 1
                else:
                    a1 = epsilon_greedy(q[1, p1], k.epsilon, k.tie_random, stream)
                counts[1, 0] += 1
            n0, n1, r0, r1, g0, g1, collided = step_pair(
                moves, goals, p0, p1, a0, a1, on0, on1, k, stream
            )
            if on0:
                observe(tables, 0, p0, a0, o0, r0, n, setup)
                if js0 >= 0:
                    b = bootstrap(collided, g0, n0, starts[0], k)
                    if b != NO_UPDATE:
                        nmax = row_max(q[0, b]) if b >= 0 else 0.0
                        qaug[0, js0, a0] += k.alpha * (td_target(r0, b, nmax, k) - qaug[0, js0, a0])
            if on1:
                observe(tables, 1, p1, a1, o1, r1, n, setup)
                if js1 >= 0:
                    b = bootstrap(collided, g1, n1, starts[1], k)
                    if b != NO_UPDATE:
                        nmax = row_max(q[1, b]) if b >= 0 else 0.0
                        qaug[1, js1, a1] += k.alpha * (td_target(r1, b, nmax, k) - qaug[1, js1, a1])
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


def t_critical(window: int, significance: float) -> float:
    """|t| beyond which the two-sided one-sample t-test of ``window`` values rejects."""
    return float(stats.t.ppf(1.0 - significance / 2.0, window - 1))


class CQ(Approach):
    """CQ-learning, a reference (the module docstring): States = N + joint states added."""

    name = "CQ"

    def __init__(
        self,
        alone_episodes: int = ALONE_EPISODES,
        window: int = WINDOW,
        significance: float = SIGNIFICANCE,
    ) -> None:
        if alone_episodes < 1 or window < 2 or not 0.0 < significance < 1.0:
            raise ValueError(
                "CQ-learning needs alone_episodes >= 1, window >= 2 and 0 < significance < 1"
            )
        self.alone_episodes = int(alone_episodes)
        self.window = int(window)
        self.significance = float(significance)

    def _run(self, ctx: Context) -> RunResult:
        n = ctx.domain.n_cells
        w = self.window
        q0 = ctx.kernel.initial_q
        tables = CQTables(
            q=np.full((2, n, 4), q0),
            reward_sum=np.zeros((2, n, 4)),
            reward_count=np.zeros((2, n, 4), np.int64),
            window=np.zeros((2, n, 4, w)),
            window_count=np.zeros((2, n, 4), np.int64),
            joint_window=np.zeros((2, n, 4, n, w)),
            joint_count=np.zeros((2, n, 4, n), np.int64),
            qaug=np.full((2, n * n, 4), q0),
            augmented=np.zeros((2, n * n), np.bool_),
        )
        counts = np.zeros((2, 2), np.int64)
        setup = CQSetup(self.alone_episodes, w, t_critical(w, self.significance))
        cq_loop(
            ctx.world,
            ctx.kernel,
            ctx.stream,
            ctx.params.episodes,
            ctx.log.arrays,
            tables,
            setup,
            counts,
        )
        joint = float(tables.joint_states.mean())
        states = n + joint
        marked = tables.augmented.reshape(2, n, n).any(axis=2)
        return RunResult(
            ctx.log,
            states=states,
            actions=4,
            q_values=4 * states,
            independent_degree=1.0 - marked.astype(float),
            extras={
                "joint_states": joint,
                "coordinated_fraction": float(counts[:, 1].sum() / max(counts[:, 0].sum(), 1)),
                "alone_episodes": float(self.alone_episodes),
            },
            tables=tables,
        )


register(
    "CQ",
    lambda _: CQ(),
    # the windows by the other's cell (W per (cell, action, cell)) dominate, then Q_aug
    memory=lambda n: 2 * 4 * n * n * (8.0 * WINDOW + 8) + 2 * 33.0 * n * n,
    order=45,
    color="#8c564b",
    cost=lambda n: 3.0 * n,
    extra=True,
    description="CQ-learning (De Hauwere, Vrancx & Nowe 2010), a reference with prior "
    "single-agent knowledge, not one of the paper's approaches",
)
