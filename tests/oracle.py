"""A plain-Python oracle of the two-robot dynamics and of IL, written from the rules in the
docstrings of :mod:`coordlearn.env.dynamics` and its ``DynamicsConfig`` (Section V-A of the paper),
not from the compiled code.

Only the data classes are shared with the package (``Domain``, ``DynamicsConfig``,
``Parameters``); everything here is ordinary Python on lists and tuples, slow and easy to read.

The rules of one step, for the robots still active:

1. each active robot moves to ``moves[pos][act]`` (its own cell when a wall is in the way); an
   arrived robot stays where it is;
2. if arrived robots stay on the grid (``arrived_leaves`` False), an active robot that tries to
   enter the cell of an arrived robot is bounced back, like a wall bump;
3. the robots collide when both are active and end in the same cell, or (``swap_is_collision``)
   exchange cells;
4. rewards of active robots: collision -> collision reward; else staying in place (a bump) ->
   wall reward; else entering its own goal -> goal reward and the robot arrives; else 0;
5. a collision ends the episode (``collision_ends_episode``) or sends both robots back to their
   start cells; the episode also ends when both have arrived, or after ``step_cap`` steps.

With ``action_noise`` (an invented rule) each active robot's move first fails with that
probability, robot 1 drawing first: it stays where it is and earns 0, not the wall reward.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from coordlearn.env.config import DynamicsConfig
from coordlearn.env.domains import Domain
from coordlearn.params import Parameters

TERMINAL = -1  # the update target is the reward alone
NO_UPDATE = -2  # the update is skipped


@dataclass(frozen=True)
class Step:
    nxt: tuple[int, int]  # the cell each robot ends in (before any reset)
    rew: tuple[float, float]  # the environment reward of each robot
    reached: tuple[bool, bool]  # whether the robot entered its goal in this step
    collided: bool


def move_table(domain: Domain, action_order: str = "NESW") -> list[list[int]]:
    """``table[s][j]``: the cell reached from ``s`` by the j-th action of ``action_order``."""
    columns = ["NESW".index(a) for a in action_order]
    return [[int(domain.moves[s][c]) for c in columns] for s in range(domain.n_cells)]


def step(moves, goals, pos, active, act, cfg: DynamicsConfig, params: Parameters, rng=None) -> Step:
    """One simultaneous step of both robots (rules 1 to 4); ``rng`` draws the failures of
    ``action_noise`` (unused without noise)."""
    failed = [False, False]
    if cfg.action_noise > 0:
        failed = [bool(active[i] and rng.random() < cfg.action_noise) for i in (0, 1)]
    nxt = [moves[pos[i]][act[i]] if active[i] and not failed[i] else pos[i] for i in (0, 1)]
    if not cfg.arrived_leaves:
        for i, j in ((0, 1), (1, 0)):
            if active[i] and not active[j] and nxt[i] == pos[j]:
                nxt[i] = pos[i]
    collided = bool(
        active[0]
        and active[1]
        and (nxt[0] == nxt[1] or (cfg.swap_is_collision and nxt[0] == pos[1] and nxt[1] == pos[0]))
    )
    rew, reached = [0.0, 0.0], [False, False]
    for i in (0, 1):
        if not active[i]:
            continue
        if collided:
            rew[i] = params.collision_reward
        elif nxt[i] == pos[i]:
            rew[i] = 0.0 if failed[i] else params.wall_reward
        elif nxt[i] == goals[i]:
            rew[i] = params.goal_reward
            reached[i] = True
    return Step((nxt[0], nxt[1]), (rew[0], rew[1]), (reached[0], reached[1]), collided)


def advance(pos, active, s: Step, starts, cfg: DynamicsConfig):
    """Rule 5 without the step cap: the new positions and active flags, and whether it ended."""
    if s.collided:
        if cfg.collision_ends_episode:
            return list(pos), list(active), True
        return list(starts), list(active), False
    new_pos = [s.nxt[i] if active[i] else pos[i] for i in (0, 1)]
    new_active = [bool(active[i] and not s.reached[i]) for i in (0, 1)]
    return new_pos, new_active, not any(new_active)


def bootstrap(i: int, s: Step, starts, cfg: DynamicsConfig) -> int:
    """The cell robot i's Q update bootstraps from, or TERMINAL / NO_UPDATE."""
    if s.collided:
        return {
            "terminal": TERMINAL,
            "bootstrap_start": starts[i],
            "bootstrap_next": s.nxt[i],
            "none": NO_UPDATE,
        }[cfg.collision_update]
    return TERMINAL if s.reached[i] else s.nxt[i]


def target(
    reward: float, boot: int, next_max: float, cfg: DynamicsConfig, params: Parameters
) -> float:
    """Equation (2): r - move_cost + gamma max_a' Q(s', a') (no bootstrap when terminal)."""
    value = reward - cfg.move_cost
    if boot >= 0:
        value += params.gamma * next_max
    return value


# ------------------------------------------------------------------------------ IL


class UniformStream:
    """``random()`` and ``randint(n)`` read off an explicit iterator of uniforms in [0, 1).

    ``numpy.random.RandomState`` has the same two methods and may be used in its place.
    """

    def __init__(self, uniforms):
        self._u = iter(uniforms)

    def random(self) -> float:
        return next(self._u)

    def randint(self, n: int) -> int:
        return min(int(self.random() * n), n - 1)


def uniforms(seed: int) -> UniformStream:
    """An endless stream from Python's own Mersenne Twister (independent of numpy and numba)."""
    return UniformStream(iter(random.Random(seed).random, None))


def epsilon_greedy(row, epsilon: float, tie_break: str, rng) -> int:
    """With probability epsilon a uniform action, else a maximal one (first or uniform tie).

    No number is drawn when epsilon is 0 and ties go to the first action: ``rng`` may be None.
    """
    if epsilon > 0 and rng.random() < epsilon:
        return rng.randint(len(row))
    best = max(row)
    ties = [a for a, v in enumerate(row) if v == best]
    if tie_break == "first" or len(ties) == 1:
        return ties[0]
    return ties[rng.randint(len(ties))]


@dataclass
class ILResult:
    q: list  # q[i][s][a], in the action order of the config
    returns: list  # per episode, (return of robot 1, return of robot 2)
    collided: list  # per episode, bool
    steps: list  # per episode, the number of steps taken
    arrival: list  # per episode, (arrival step of robot 1, of robot 2), -1 if not


def il(domain: Domain, params: Parameters, cfg: DynamicsConfig, episodes: int, rng) -> ILResult:
    """Two independent one-step Q-learners with epsilon-greedy exploration."""
    if getattr(cfg, "baseline_trace", False):
        raise NotImplementedError("the oracle learns by one-step Q-learning only")
    moves = move_table(domain, cfg.action_order)
    starts, goals = domain.starts, domain.goals
    q = [[[cfg.initial_q] * 4 for _ in range(domain.n_cells)] for _ in range(2)]
    out = ILResult(q, [], [], [], [])
    for _ in range(episodes):
        pos, active = list(starts), [True, True]
        ret, arrival, hit, t = [0.0, 0.0], [-1, -1], False, 0
        while t < cfg.step_cap:
            act = [
                epsilon_greedy(q[i][pos[i]], params.epsilon, cfg.tie_break, rng) if active[i] else 0
                for i in (0, 1)
            ]
            s = step(moves, goals, pos, active, act, cfg, params, rng)
            for i in (0, 1):
                if not active[i]:
                    continue
                b = bootstrap(i, s, starts, cfg)
                if b != NO_UPDATE:
                    y = target(s.rew[i], b, max(q[i][b]) if b >= 0 else 0.0, cfg, params)
                    q[i][pos[i]][act[i]] += params.alpha * (y - q[i][pos[i]][act[i]])
                ret[i] += s.rew[i]
                if s.reached[i]:
                    arrival[i] = t + 1
            hit = hit or s.collided
            t += 1
            pos, active, done = advance(pos, active, s, starts, cfg)
            if done:
                break
        out.returns.append(tuple(ret))
        out.collided.append(hit)
        out.steps.append(t)
        out.arrival.append(tuple(arrival))
    return out
