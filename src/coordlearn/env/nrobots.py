"""n robots (n >= 2) on the paper's maps: their placements and the compiled step.

The paper studies two robots and leaves more as future work (Section IV: "this paper
restricts discussions to two-agent scenarios"); this module is what the extension needs and
nothing of the paper's own results runs through it.  Everything here is beyond the paper.

**The rules of one step** are those of :mod:`coordlearn.env.dynamics` for every pair of
robots, under the same open points (:class:`~coordlearn.env.config.DynamicsConfig`):

1. each active robot i moves to ``moves[pos[i], act[i]]`` (its own cell at a wall; with
   ``action_noise`` its move first fails with that probability, one draw per active robot,
   robot 1 first); with ``arrived_leaves`` False an active robot that moves into the cell of
   an arrived robot is bounced back, as from a wall;
2. any two active robots collide when they end in the same cell, or (``swap_is_collision``)
   exchange cells; a robot may collide with several at once;
3. rewards: a colliding robot gets ``collision_reward``; any other active robot a wall
   bump's ``wall_reward``, ``goal_reward`` on entering its own goal (and it stops acting),
   else 0;
4. a collision ends the episode of every robot (``collision_ends_episode``, both readings);
   otherwise the colliding robots are sent back to their start cells ("transferred back to
   their original states") while the others move on, and the episode goes on.  The episode
   also ends when every robot has arrived, or after ``step_cap`` steps.

At n = 2 these are exactly the two-robot rules, and the learners built on this step
(:mod:`coordlearn.learners.il_n`, ``jsal_n``, ``idl_pairwise``, ``idl_pooled``) draw the
same random numbers in the same order as the two-robot loops, so their logs are
byte-identical (``tests/test_nrobots.py``); a team of two therefore runs the two-robot
loop, which is faster (:class:`~coordlearn.learners.team.TeamApproach`).  Only under
``collision_ends_episode = False`` can a robot sent back to its start meet a robot that has
just moved there; the next step then counts it as a collision if neither leaves (a case the
two-robot rules cannot meet).

**Placements** (:data:`STANDARD_PLACEMENTS`, :func:`team_domain`): robots 1 and 2 keep
the cells of the two-robot map as the reading places them; the extra robots follow an
*invented rule* (the paper has no third robot):

* on the maps whose goals are marked (HG, TR: two rooms or four rooms crossed
  diagonally), robots 3 and 4 make the trips of robots 1 and 2 in reverse: robot 3 starts
  at robot 1's goal and goes to robot 1's start, robot 4 likewise for robot 2, so that
  every robot's path crosses the doorways the paper's two robots meet at; on TTG, whose
  two robots share the goal G, robots 3 and 4 start in the two other corners of the map
  and share the goal too;
* on the maps whose goals swap (ISR, CIT, CMU), each extra robot starts at the free cell
  farthest (in moves) from every robot already placed (ties to the first cell in row-major
  order), and each robot's goal is the next robot's start, robot n's being robot 1's
  start: the swap of two robots generalised to a cycle.

A placement can also be given cell by cell (:func:`team_domain` with ``starts`` and
``goals``).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, NamedTuple, cast

import numpy as np

from coordlearn.compiled import helper
from coordlearn.env import rng
from coordlearn.env.domains import Domain
from coordlearn.env.dynamics import EpisodeLog

Cell = tuple[int, int]

#: The robot counts with a standard placement, beside the map's own two.
STANDARD_ROBOTS: tuple[int, ...] = (3, 4)
#: The largest robot count a learner supports (partners are kept as bits of an int64).
MAX_ROBOTS = 62

#: How the extra robots of each map are placed: ``reverse`` (robots 3 and 4 make the trips
#: of robots 1 and 2 backwards), ``corners`` (TTG: the two other corners, the shared goal)
#: or ``cycle`` (the farthest free cells; each goal is the next robot's start).
PLACEMENT_RULES: dict[str, str] = {
    "HG": "reverse",
    "TTG": "corners",
    "TR": "reverse",
    "ISR": "cycle",
    "CIT": "cycle",
    "CMU": "cycle",
}

#: The standard placements, as (row, col) cells per robot, robots 1 and 2 first (the map
#: files' cells).  Written out so that a reader sees them; ``tests/test_nrobots.py`` checks
#: that they follow :data:`PLACEMENT_RULES` (an invented rule: the paper has two robots).
STANDARD_PLACEMENTS: dict[str, dict[int, tuple[tuple[Cell, ...], tuple[Cell, ...]]]] = {
    "HG": {
        3: (((0, 0), (0, 4), (4, 4)), ((4, 4), (4, 0), (0, 0))),
        4: (((0, 0), (0, 4), (4, 4), (4, 0)), ((4, 4), (4, 0), (0, 0), (0, 4))),
    },
    "TTG": {
        3: (((0, 0), (4, 0), (0, 4)), ((2, 0), (2, 0), (2, 0))),
        4: (((0, 0), (4, 0), (0, 4), (4, 4)), ((2, 0), (2, 0), (2, 0), (2, 0))),
    },
    "TR": {
        3: (((0, 1), (0, 5), (6, 5)), ((6, 5), (6, 1), (0, 1))),
        4: (((0, 1), (0, 5), (6, 5), (6, 1)), ((6, 5), (6, 1), (0, 1), (0, 5))),
    },
    "ISR": {
        3: (((6, 3), (7, 0), (0, 5)), ((7, 0), (0, 5), (6, 3))),
        4: (((6, 3), (7, 0), (0, 5), (5, 8)), ((7, 0), (0, 5), (5, 8), (6, 3))),
    },
    "CIT": {
        3: (((3, 0), (5, 8), (0, 10)), ((5, 8), (0, 10), (3, 0))),
        4: (((3, 0), (5, 8), (0, 10), (10, 3)), ((5, 8), (0, 10), (10, 3), (3, 0))),
    },
    "CMU": {
        3: (((6, 32), (6, 3), (1, 17)), ((6, 3), (1, 17), (6, 32))),
        4: (((6, 32), (6, 3), (1, 17), (0, 32)), ((6, 3), (1, 17), (0, 32), (6, 32))),
    },
}


class PlacementError(ValueError):
    """No placement of that many robots on that map, or an invalid one (one line)."""


def robot_count(domain: Domain) -> int:
    """How many robots a domain places (2 for the paper's maps)."""
    return len(domain.starts)


def cell_of(domain: Domain, cell: int) -> Cell:
    """The (row, col) of free cell ``cell``."""
    r, c = (int(x) for x in domain.coords[cell])
    return r, c


def farthest_cells(domain: Domain, placed: list[int], count: int) -> list[int]:
    """``count`` free cells, each the farthest in moves from every cell already placed (the
    largest smallest distance; ties to the first in row-major order), excluding the placed
    cells and the goals: the rule of the ``cycle`` placements."""
    dist = [domain.distances_from(s) for s in placed]
    taken = set(placed) | set(domain.goals)
    out: list[int] = []
    for _ in range(count):
        best, best_score = -1, -1
        for c in range(domain.n_cells):
            if c in taken:
                continue
            score = min(int(d[c]) for d in dist)
            if score > best_score:
                best, best_score = c, score
        out.append(best)
        taken.add(best)
        dist.append(domain.distances_from(best))
    return out


def rule_placement(domain: Domain, robots: int) -> tuple[tuple[Cell, ...], tuple[Cell, ...]]:
    """The placement that :data:`PLACEMENT_RULES` gives (robots 1 and 2 where ``domain`` has
    them), as (row, col) starts and goals; for 3 or 4 robots."""
    rule = PLACEMENT_RULES[domain.name]
    s = list(domain.starts)
    g = list(domain.goals)
    if rule == "reverse":
        starts, goals = s + g, g + s
    elif rule == "corners":
        corners = [
            domain.cell(r, c)
            for r, c in ((0, domain.width - 1), (domain.height - 1, domain.width - 1))
        ]
        starts, goals = s + corners, g + [g[0], g[0]]
    else:
        starts = s + farthest_cells(domain, s, robots - 2)
        goals = [starts[(i + 1) % robots] for i in range(robots)]
    return (
        tuple(cell_of(domain, c) for c in starts[:robots]),
        tuple(cell_of(domain, c) for c in goals[:robots]),
    )


def team_domain(
    domain: Domain,
    robots: int | None = None,
    starts: tuple[Cell, ...] | None = None,
    goals: tuple[Cell, ...] | None = None,
) -> Domain:
    """``domain`` with ``robots`` robots: robots 1 and 2 as ``domain`` places them and the
    others from :data:`STANDARD_PLACEMENTS` (or, where the reading places robots 1 and 2
    elsewhere than the map file, by :data:`PLACEMENT_RULES` from where it puts them); or
    every robot's (row, col) ``starts`` and ``goals`` as given.  ``robots = 2`` returns
    ``domain`` itself.

    The copy's ``starts`` and ``goals`` hold one cell per robot (the rest of the package
    reads ``len(domain.starts)`` as the robot count).

    Raises:
        PlacementError: fewer than 2 robots, a map or count without a standard placement
            (the message names those that exist), or given cells that are not free, not distinct, or
            whose goals cannot be reached.
    """
    if starts is None:
        n = 2 if robots is None else int(robots)
        if n < 2:
            raise PlacementError(f"a team needs at least 2 robots, got {n}")
        if n == 2:
            return domain
        table = STANDARD_PLACEMENTS.get(domain.name, {})
        if n not in table:
            maps = ", ".join(STANDARD_PLACEMENTS)
            counts = " or ".join(str(c) for c in STANDARD_ROBOTS)
            raise PlacementError(
                f"no standard placement of {n} robots on {domain.name}; the standard "
                f"placements are for {maps} with {counts} robots (or give every robot's "
                "start and goal)"
            )
        starts, goals = table[n]
        own = tuple(cell_of(domain, c) for c in domain.starts)
        if own != starts[:2]:
            # a reading that moves robots 1 and 2 (the identified reading's robot cells on
            # CIT): the same rule, applied to where this reading puts them
            starts, goals = rule_placement(domain, n)
    if goals is None or len(goals) != len(starts):
        raise PlacementError("give one goal per robot")
    if len(starts) < 2:
        raise PlacementError(f"a team needs at least 2 robots, got {len(starts)}")
    if len(starts) > MAX_ROBOTS:
        raise PlacementError(f"at most {MAX_ROBOTS} robots, got {len(starts)}")
    try:
        s = tuple(domain.cell(int(r), int(c)) for r, c in starts)
        g = tuple(domain.cell(int(r), int(c)) for r, c in goals)
    except ValueError as exc:
        raise PlacementError(str(exc)) from None
    if len(set(s)) != len(s):
        raise PlacementError(f"{domain.name}: two robots start on one cell: {list(starts)}")
    for i, (a, b) in enumerate(zip(s, g)):
        if a == b:
            raise PlacementError(f"{domain.name}: robot {i + 1} starts on its goal {starts[i]}")
        if domain.distances_from(a)[b] < 0:
            raise PlacementError(
                f"{domain.name}: robot {i + 1} cannot reach its goal {goals[i]} from {starts[i]}"
            )
    # Domain types its robot cells as pairs; a team's have one cell per robot
    return replace(domain, starts=cast(Any, s), goals=cast(Any, g))


def render_team(domain: Domain) -> str:
    """The map as text: robot k's start as the digit k, its goal as the k-th letter (``G``
    for a goal several robots share), ``#`` blocked."""
    marks: dict[int, str] = {}
    for k, goal in enumerate(domain.goals):
        shared = list(domain.goals).count(goal) > 1
        marks[int(goal)] = "G" if shared else "abcdefghijklmnopqrstuvwxyz"[k % 26]
    for k, start in enumerate(domain.starts):
        marks[int(start)] = str(k + 1) if k < 9 else "+"
    lines = []
    for r in range(domain.height):
        row = []
        for c in range(domain.width):
            s = int(domain.cell_index[r, c])
            row.append("#" if s < 0 else marks.get(s, "."))
        lines.append(" ".join(row))
    return "\n".join(lines)


# --------------------------------------------------------------------------- compiled step


class TeamArrays(NamedTuple):
    """The robots' state as n-element arrays, allocated once per run (:meth:`allocate`)
    outside the compiled loop, which cannot allocate."""

    pos: np.ndarray  # the cells
    active: np.ndarray  # not yet arrived
    act: np.ndarray  # the actions chosen
    nxt: np.ndarray  # the cells moved into
    rew: np.ndarray  # the environment rewards
    reached: np.ndarray  # reached the own goal in this step
    hit: np.ndarray  # collided in this step
    partners: np.ndarray  # int64 bit mask of the robots each collided with
    failed: np.ndarray  # its move failed (action_noise; written only with noise)

    @classmethod
    def allocate(cls, robots: int) -> TeamArrays:
        return cls(
            np.zeros(robots, np.int64),
            np.zeros(robots, np.bool_),
            np.zeros(robots, np.int64),
            np.zeros(robots, np.int64),
            np.zeros(robots),
            np.zeros(robots, np.bool_),
            np.zeros(robots, np.bool_),
            np.zeros(robots, np.int64),
            np.zeros(robots, np.bool_),
        )


@helper
def _reward(on, collided, p, n, goal, k, failed):
    # rule 3 of the module docstring, as dynamics._reward for two robots
    if not on:
        return 0.0, False
    if collided:
        return k.collision_reward, False
    if n == p:
        return (0.0 if failed else k.wall_reward), False
    if n == goal:
        return k.goal_reward, True
    return 0.0, False


@helper
def team_step(moves, goals, s, k, stream):
    """Rules 1 to 3 of the module docstring on the :class:`TeamArrays` ``s``: fills
    ``s.nxt``, ``s.rew``, ``s.reached``, ``s.hit`` and ``s.partners``; returns whether any
    two robots collided.  Inactive (arrived) robots stay put and earn 0."""
    n = s.pos.shape[0]
    noise = k.action_noise > 0.0
    # one pass per robot: its failure draw (robot 1 first, as step_pair draws), its move,
    # and its collision flags cleared
    for i in range(n):
        p = s.pos[i]
        q = p
        if s.active[i]:
            failed = False
            if noise:
                failed = rng.random(stream) < k.action_noise
                s.failed[i] = failed
            if not failed:
                q = moves[p, s.act[i]]
        elif noise:
            s.failed[i] = False
        s.nxt[i] = q
        s.hit[i] = False
        s.partners[i] = 0
    if not k.arrived_leaves:
        # an arrived robot that stays on the grid is an obstacle: moving into it is a bump
        for i in range(n):
            if s.active[i]:
                for j in range(n):
                    if not s.active[j] and s.nxt[i] == s.pos[j]:
                        s.nxt[i] = s.pos[i]
    collided = False
    for i in range(n):
        on = s.active[i]
        if on:
            for j in range(i + 1, n):
                if not s.active[j]:
                    continue
                same = s.nxt[i] == s.nxt[j]
                swap = k.swap_is_collision and s.nxt[i] == s.pos[j] and s.nxt[j] == s.pos[i]
                if same or swap:
                    collided = True
                    s.hit[i] = True
                    s.hit[j] = True
                    s.partners[i] |= np.int64(1) << j
                    s.partners[j] |= np.int64(1) << i
        # robot i's collisions are all known now: those with j < i were found before
        failed = noise and s.failed[i]
        s.rew[i], s.reached[i] = _reward(on, s.hit[i], s.pos[i], s.nxt[i], goals[i], k, failed)
    return collided


@helper
def team_advance(s, collided, starts, k):
    """Rule 4 of the module docstring: moves the robots on (or back to their starts) in
    ``s``; returns whether the episode ended."""
    if collided and k.collision_ends:
        return True
    n = s.pos.shape[0]
    done = True
    for i in range(n):
        if s.active[i]:
            if s.hit[i]:
                s.pos[i] = starts[i]  # "transferred back to their original states"
            else:
                s.pos[i] = s.nxt[i]
                s.active[i] = not s.reached[i]
        if s.active[i]:
            done = False
    return done


@helper
def team_start(log, ep, starts, s):
    """Every robot on its start cell (and t = 0 of a sampled episode recorded)."""
    n = s.pos.shape[0]
    slot = log.sample_of[ep]
    for i in range(n):
        s.pos[i] = starts[i]
        s.active[i] = True
        if slot >= 0:
            log.trajectories[slot, 0, i] = starts[i]
    return slot


@helper
def team_record(log, ep, t, slot, s):
    """Accumulate the reported returns, arrival steps and sampled cells after step ``t``
    (0-based), with the active flags from before the step (as ``dynamics.record_pair``)."""
    n = s.pos.shape[0]
    for i in range(n):
        if s.active[i]:
            log.returns[ep, i] += s.rew[i]
            if s.reached[i]:
                log.arrival_step[ep, i] = t + 1
    if slot >= 0 and t + 1 < log.trajectories.shape[1]:
        for i in range(n):
            log.trajectories[slot, t + 1, i] = s.nxt[i] if s.active[i] else -1


def team_log(episodes: int, step_cap: int, sampled: np.ndarray, robots: int) -> EpisodeLog:
    """An :class:`~coordlearn.env.dynamics.EpisodeLog` with one column per robot."""
    sample_of = -np.ones(episodes, dtype=np.int64)
    sample_of[sampled] = np.arange(len(sampled))
    return EpisodeLog(
        np.zeros((episodes, robots)),
        np.zeros(episodes, dtype=np.bool_),
        np.zeros(episodes, dtype=np.int64),
        -np.ones((episodes, robots), dtype=np.int64),
        np.asarray(sampled, dtype=np.int64),
        sample_of,
        -np.ones((len(sampled), step_cap + 1, robots), dtype=np.int64),
    )


def robot_steps(log: EpisodeLog) -> int:
    """The robot-steps of a run: per episode and robot, the steps it acted (until it
    arrived, else the whole episode)."""
    steps = log.steps[:, None]
    acted = np.where(log.arrival_step >= 0, np.minimum(log.arrival_step, steps), steps)
    return int(acted.sum())


__all__ = [
    "MAX_ROBOTS",
    "PLACEMENT_RULES",
    "PlacementError",
    "STANDARD_PLACEMENTS",
    "STANDARD_ROBOTS",
    "TeamArrays",
    "farthest_cells",
    "render_team",
    "robot_count",
    "robot_steps",
    "rule_placement",
    "team_advance",
    "team_domain",
    "team_log",
    "team_record",
    "team_start",
    "team_step",
]
