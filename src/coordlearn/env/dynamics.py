"""Two-robot dynamics of Section V-A, compiled with Numba: one step, its log and the episode's end.

The paper states: four moves; a robot that hits a wall stays where it was and gets -1;
reaching the goal gives +20; when the robots collide both get -10, "break down and are
transferred back to their original states".  Everything else (the book's reproduction notes,
``book/notes.md``, section 1) is a field of
:class:`~coordlearn.env.config.DynamicsConfig`, which reaches these functions as the
:class:`~coordlearn.env.config.Kernel` ``k``.

One step, for the robots still active (not yet arrived):

1. each active robot i moves to ``nxt[i] = moves[pos[i], act[i]]`` (its own cell on a wall);
2. the two robots collide when they end in the same cell, or (``swap_is_collision``) when
   they exchange cells;
3. rewards: collision -> ``collision_reward`` for both; otherwise a wall bump ->
   ``wall_reward``, reaching the own goal -> ``goal_reward`` (and the robot stops acting),
   any other move -> 0;
4. the episode ends at a collision (``collision_ends_episode``), when both have arrived, or
   after ``step_cap`` steps.

``move_cost`` is a *learning-only* cost per action: it is subtracted from the reward that
the learners see, never from the returns reported in the tables.

The learners' rules that use a step (what an update bootstraps from, greedy choice, the
one-step target) are :mod:`coordlearn.learners.rules`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from coordlearn.compiled import helper
from coordlearn.env import rng


class World(NamedTuple):
    """The static arrays of a run: the move table (columns in the reading's action order),
    and the two robots' start and goal cells."""

    moves: np.ndarray  # (N, 4)
    starts: np.ndarray  # (2,)
    goals: np.ndarray  # (2,)


@helper
def step_pair(moves, goals, p0, p1, a0, a1, on0, on1, k, stream):
    """One simultaneous step (steps 1 to 3 of the module docstring) on scalars.

    ``p0, p1`` are the robots' cells, ``a0, a1`` their actions, ``on0, on1`` whether each is
    still active.  Returns ``(n0, n1, r0, r1, reached0, reached1, collided)``: the cells they
    end in (before any reset), their environment rewards, whether each reached its goal, and
    whether they collided.  Inactive (arrived) robots stay put and earn 0.  The compiled
    loops keep the robots' state in scalars: with 2-element arrays they run half as fast.

    With ``action_noise`` (an invented rule, off in both readings) each active robot's move
    fails with that probability, one draw from ``stream`` per active robot, robot 1 first; a
    robot whose move failed stays where it was and earns 0 (it did not bump into a wall).
    Without noise nothing is drawn, so the runs are those of the deterministic rules.
    """
    f0 = False
    f1 = False
    if k.action_noise > 0.0:
        f0 = on0 and rng.random(stream) < k.action_noise
        f1 = on1 and rng.random(stream) < k.action_noise
    n0 = moves[p0, a0] if on0 and not f0 else p0
    n1 = moves[p1, a1] if on1 and not f1 else p1
    if not k.arrived_leaves:
        # an arrived robot that stays on the grid is an obstacle: moving into it is a bump
        if on0 and not on1 and n0 == p1:
            n0 = p0
        if on1 and not on0 and n1 == p0:
            n1 = p1
    collided = False
    if on0 and on1:
        if n0 == n1:
            collided = True
        elif k.swap_is_collision and n0 == p1 and n1 == p0:
            collided = True
    r0, g0 = _reward(on0, collided, p0, n0, goals[0], k, f0)
    r1, g1 = _reward(on1, collided, p1, n1, goals[1], k, f1)
    return n0, n1, r0, r1, g0, g1, collided


@helper
def _reward(on, collided, p, n, goal, k, failed):
    if not on:
        return 0.0, False
    if collided:
        return k.collision_reward, False
    if n == p:
        return (0.0 if failed else k.wall_reward), False
    if n == goal:
        return k.goal_reward, True
    return 0.0, False


class StepArrays(NamedTuple):
    """Both robots' state as 2-element arrays, for the array helpers (:func:`env_step`,
    :func:`advance`, :func:`start_episode`, :func:`record_step`) that IDL and CL use.

    Allocated once per run by :meth:`allocate`, outside the compiled loop: a
    :data:`~coordlearn.compiled.loop` cannot allocate.
    """

    pos: np.ndarray  # the cells
    active: np.ndarray  # not yet arrived
    act: np.ndarray  # the actions chosen
    nxt: np.ndarray  # the cells moved into
    rew: np.ndarray  # the environment rewards
    reached: np.ndarray  # reached the own goal in this step

    @classmethod
    def allocate(cls) -> StepArrays:
        return cls(
            np.zeros(2, np.int64),
            np.zeros(2, np.bool_),
            np.zeros(2, np.int64),
            np.zeros(2, np.int64),
            np.zeros(2),
            np.zeros(2, np.bool_),
        )


@helper
def env_step(world, k, s, stream):
    """:func:`step_pair` on the :class:`StepArrays` ``s``: writes the cells moved into into
    ``s.nxt``, the rewards into ``s.rew`` and the arrivals into ``s.reached``; returns
    whether the robots collided."""
    n0, n1, r0, r1, g0, g1, collided = step_pair(
        world.moves,
        world.goals,
        s.pos[0],
        s.pos[1],
        s.act[0],
        s.act[1],
        s.active[0],
        s.active[1],
        k,
        stream,
    )
    s.nxt[0], s.nxt[1], s.rew[0], s.rew[1], s.reached[0], s.reached[1] = n0, n1, r0, r1, g0, g1
    return collided


class LogArrays(NamedTuple):
    """The six per-episode arrays of an :class:`EpisodeLog` that the compiled loops fill."""

    returns: np.ndarray  # (E, 2)
    collided: np.ndarray  # (E,)
    steps: np.ndarray  # (E,)
    arrival_step: np.ndarray  # (E, 2)
    sample_of: np.ndarray  # (E,)
    trajectories: np.ndarray  # (samples, T + 1, 2)


@helper
def record_pair(log, ep, t, slot, n0, n1, on0, on1, r0, r1, g0, g1):
    """Accumulate the reported (environment) returns, arrival steps and sampled trajectories.

    Called after step ``t`` (0-based) with the robots' active flags from before the step and
    ``n0, n1``, the cells they moved into; ``slot`` is the episode's row in the trajectories
    (-1 when it is not sampled), looked up once per episode because it is most of this
    function's cost.
    """
    if on0:
        log.returns[ep, 0] += r0
        if g0:
            log.arrival_step[ep, 0] = t + 1
    if on1:
        log.returns[ep, 1] += r1
        if g1:
            log.arrival_step[ep, 1] = t + 1
    if slot >= 0 and t + 1 < log.trajectories.shape[1]:
        log.trajectories[slot, t + 1, 0] = n0 if on0 else -1
        log.trajectories[slot, t + 1, 1] = n1 if on1 else -1


@helper
def record_step(log, ep, t, s):
    """:func:`record_pair` on the :class:`StepArrays` ``s``."""
    record_pair(
        log,
        ep,
        t,
        log.sample_of[ep],
        s.nxt[0],
        s.nxt[1],
        s.active[0],
        s.active[1],
        s.rew[0],
        s.rew[1],
        s.reached[0],
        s.reached[1],
    )


@helper
def record_start(log, ep, starts):
    """Record t = 0 (the start cells) of a sampled episode."""
    slot = log.sample_of[ep]
    if slot >= 0:
        log.trajectories[slot, 0, 0] = starts[0]
        log.trajectories[slot, 0, 1] = starts[1]


@helper
def start_episode(log, ep, starts, s):
    """Put both robots on their start cells (and record t = 0 of a sampled episode)."""
    for i in range(2):
        s.pos[i] = starts[i]
        s.active[i] = True
    record_start(log, ep, starts)


@dataclass
class EpisodeLog:
    """Per-episode records of one run (filled in place by the compiled loops).

    ``returns[e, i]`` robot i's undiscounted environment return in episode e;
    ``collided[e]``; ``steps[e]`` the episode length; ``arrival_step[e, i]`` the step at which
    robot i arrived (-1 if not); ``trajectories[k, t, i]`` the cell of robot i at time t in the
    k-th sampled episode ``sampled[k]`` (-1 when off the grid or past the end).
    """

    returns: np.ndarray
    collided: np.ndarray
    steps: np.ndarray
    arrival_step: np.ndarray
    sampled: np.ndarray
    sample_of: np.ndarray
    trajectories: np.ndarray = field(repr=False)

    @classmethod
    def allocate(cls, episodes: int, step_cap: int, sampled: np.ndarray) -> EpisodeLog:
        sample_of = -np.ones(episodes, dtype=np.int64)
        sample_of[sampled] = np.arange(len(sampled))
        return cls(
            np.zeros((episodes, 2)),
            np.zeros(episodes, dtype=np.bool_),
            np.zeros(episodes, dtype=np.int64),
            -np.ones((episodes, 2), dtype=np.int64),
            np.asarray(sampled, dtype=np.int64),
            sample_of,
            -np.ones((len(sampled), step_cap + 1, 2), dtype=np.int64),
        )

    @property
    def arrays(self) -> LogArrays:
        """The arrays the compiled loops fill, as one argument."""
        return LogArrays(
            self.returns,
            self.collided,
            self.steps,
            self.arrival_step,
            self.sample_of,
            self.trajectories,
        )


@helper
def advance_pair(p0, p1, on0, on1, n0, n1, g0, g1, collided, starts, k):
    """Step 4 of the module docstring on scalars: returns the robots' new cells and active
    flags, and whether the episode ended."""
    if collided:
        if k.collision_ends:
            return p0, p1, on0, on1, True
        # "transferred back to their original states", and the episode goes on
        return starts[0], starts[1], on0, on1, False
    if on0:
        p0 = n0
        on0 = not g0
    if on1:
        p1 = n1
        on1 = not g1
    return p0, p1, on0, on1, not (on0 or on1)


@helper
def advance(s, collided, starts, k):
    """:func:`advance_pair` on the :class:`StepArrays` ``s``."""
    s.pos[0], s.pos[1], s.active[0], s.active[1], done = advance_pair(
        s.pos[0],
        s.pos[1],
        s.active[0],
        s.active[1],
        s.nxt[0],
        s.nxt[1],
        s.reached[0],
        s.reached[1],
        collided,
        starts,
        k,
    )
    return done
