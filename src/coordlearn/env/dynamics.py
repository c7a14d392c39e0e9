"""Two-robot dynamics of Section V-A, compiled with Numba, and the open points as parameters.

The paper states: four moves; a robot that hits a wall stays where it was and gets -1;
reaching the goal gives +20; when the robots collide both get -10, "break down and are
transferred back to their original states".  Everything else (the book's reproduction notes,
``book/notes.md``, section 1) is a field of :class:`DynamicsConfig`.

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
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any, NamedTuple

import numpy as np

from coordlearn.compiled import helper
from coordlearn.env import rng
from coordlearn.open_points import open_point
from coordlearn.params import check_choices

COLLISION_UPDATES = ("terminal", "bootstrap_start", "bootstrap_next", "none")
TIE_BREAKS = ("random", "first")
JSAL_EXPLORATIONS = ("per_robot", "joint")
JSAL_ARRIVED = ("free", "fixed")
STEP_METRICS = ("max", "mean")
#: Bootstrap codes returned by :func:`bootstrap_cell`.
TERMINAL = -1
NO_UPDATE = -2


@dataclass(frozen=True)
class DynamicsConfig:
    """The open semantics of the environment and of the baseline learners.

    Attributes:
        step_cap: T, the most steps an episode may take (Algorithm 2, line 3).
        move_cost: a learning-only cost per action (0 in the paper's reward list).
        initial_q: the value every Q entry starts at (unstated in the paper).
        swap_is_collision: whether two robots exchanging cells in one step collide.
        arrived_leaves: a robot that reached its goal leaves the grid (no longer an obstacle);
            otherwise it stays on its goal cell as an obstacle that bounces the other robot.
        collision_ends_episode: a collision ends the episode (the tables' reading); otherwise
            both robots restart from their start cells and the episode goes on.
        collision_update: what the colliding step learns from: ``terminal`` (the reward
            alone), ``bootstrap_start`` (r + gamma max Q at the start cells the robots are
            sent back to), ``bootstrap_next`` (r + gamma max Q at the cell moved into) or
            ``none`` (no update).
        tie_break: how greedy action selection breaks ties between equal Q values.
        action_order: the order of the four actions in the Q rows (matters only for
            ``first`` ties); the paper lists East, South, West, North (``ESWN``).
        jsal_exploration: ``per_robot`` (each robot's part of the joint action is random
            with probability epsilon) or ``joint`` (the whole joint action is).
        jsal_arrived: how JSAL treats an arrived robot's part of the joint action: ``free``
            (the greedy choice ranges over all 16 joint actions, the arrived part is ignored)
            or ``fixed`` (the arrived robot's part is fixed to the first action).
        step_metric: the Step column: ``max`` (time until both arrived) or ``mean`` (mean of
            the two robots' arrival steps).
        baseline_trace: IL and JSAL learn with Watkins's Q(lambda) and replacing traces
            (:mod:`coordlearn.traces`) instead of one-step Q-learning.
    """

    # Every field is an open point (coordlearn.open_points): its metadata says how a reading
    # that departs from the default is worded, which values are defensible, and the evidence.
    # The defaults are the literal reading.
    step_cap: int = open_point(
        1000,
        group="environment",
        section="1",
        point="step cap T",
        wording="episodes are cut after T = {} steps",
        values=(250, 500, 1000),
        evidence="[tables] CMU JSAL's 236.5 steps need T well above 250",
        study=("step_cap=250", "step_cap=500"),
    )
    move_cost: float = open_point(
        0.0,
        group="baselines",
        section="1",
        point="learning-only cost of a move",
        wording="a learning-only cost of {} per move (the returns reported are the paper's "
        "rewards only)",
        values=(0.0, 0.05, 0.2),
        evidence="[choice] 0 in the reward list",
        study=("move_cost=0.05", "move_cost=0.2,initial_q=0"),
        invented=True,
    )
    initial_q: float = open_point(
        0.0,
        group="baselines",
        section="5",
        point="initial Q values",
        wording="every Q value starts at {:+g} (the paper does not say; 0 is the natural value)",
        values=(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0),
        evidence="[choice] unstated",
        study=("initial_q=0", "initial_q=*"),
    )
    swap_is_collision: bool = open_point(
        True,
        group="environment",
        section="1",
        point="swapping cells is a collision",
        wording="robots swapping cells in one step {}",
        values=(True, False),
        labels={True: "collide", False: "do not collide"},
        evidence="[choice] physically it is",
        study=("swap_is_collision",),
    )
    arrived_leaves: bool = open_point(
        True,
        group="environment",
        section="1",
        point="an arrived robot leaves the grid",
        wording="an arrived robot {}",
        values=(True, False),
        labels={True: "leaves the grid", False: "stays on its goal as an obstacle"},
        evidence="[choice] TTG's shared goal needs it",
        study=("arrived_stays",),
    )
    collision_ends_episode: bool = open_point(
        True,
        group="environment",
        section="1",
        point="a collision ends the episode",
        wording="a collision {}",
        values=(True, False),
        labels={
            True: "ends the episode",
            False: "sends both robots back to their starts and the episode goes on",
        },
        evidence="[tables] Reward ~ 20(1 - c) - 10c in 44 of 45 rows",
        study=("collision_restarts",),
    )
    collision_update: str = open_point(
        "terminal",
        group="baselines",
        section="5",
        point="what the colliding step learns from",
        wording="the colliding step learns from {}",
        values=COLLISION_UPDATES,
        labels={
            "terminal": "its reward alone (a terminal step)",
            "bootstrap_start": "the value of the start cells",
            "bootstrap_next": "the value of the cell moved into",
            "none": "nothing (no update)",
        },
        evidence="[choice] unstated",
        study=("collision_update=terminal", "base", "collision_update=none"),
    )
    tie_break: str = open_point(
        "random",
        group="baselines",
        section="5",
        point="greedy ties",
        wording="greedy ties go to the {} action",
        values=TIE_BREAKS,
        labels={"first": "first", "random": "a random tied"},
        evidence="[choice] unstated",
        study=("ties_first_NESW", "ties_first_ESWN"),
    )
    action_order: str = open_point(
        "NESW",
        group="baselines",
        section="5",
        point="action order (for first-index ties)",
        wording="the actions are ordered {}",
        values=("NESW", "ESWN"),
        evidence="[paper] lists E, S, W, N",
        study=("ties_first_ESWN",),
    )
    jsal_exploration: str = open_point(
        "joint",
        group="baselines",
        section="5",
        point="JSAL's exploration",
        wording="JSAL explores {}",
        values=JSAL_EXPLORATIONS,
        labels={
            "per_robot": "per robot (each part of the joint action is random with "
            "probability epsilon)",
            "joint": "on the joint action",
        },
        evidence="[choice]",
        study=("jsal_joint_exploration",),
    )
    jsal_arrived: str = open_point(
        "free",
        group="baselines",
        section="5",
        point="JSAL's arrived robot's part of the joint action",
        wording="JSAL's arrived robot's part of the joint action is {}",
        values=JSAL_ARRIVED,
        labels={"free": "ignored", "fixed": "held at the first action"},
        evidence="[choice]",
        study=("jsal_arrived_fixed",),
    )
    step_metric: str = open_point(
        "max",
        group="metric",
        section="1",
        point="Step column",
        wording="Step is {}",
        values=STEP_METRICS,
        labels={
            "mean": "the mean of the two robots' arrival steps",
            "max": "the time until both robots arrived",
        },
        evidence="[tables] ISR IL 6.28 while each robot needs at least 4",
        study=("step_max",),
    )
    baseline_trace: bool = open_point(
        False,
        group="baselines",
        section="5",
        point="IL and JSAL learn with Q(lambda)",
        wording="IL and JSAL learn with Q(lambda) {}",
        values=(False, True),
        labels={True: "(Watkins, replacing traces)", False: "off"},
        evidence="[paper] lambda = 0.8 is in Table I",
        study=("q_lambda", "q_lambda,initial_q=0"),
    )
    action_noise: float = open_point(
        0.0,
        group="environment",
        section="-",
        point="a move fails and the robot stays",
        wording="a move fails with probability {} and the robot stays where it was (no wall bump)",
        values=(0.0, 0.1, 0.2),
        evidence="[choice] the text's moves are deterministic; stochastic moves are a common "
        "variant of these grids",
        invented=True,
    )

    def __post_init__(self) -> None:
        if not isinstance(self.step_cap, (int, np.integer)) or self.step_cap < 1:
            raise ValueError(f"step_cap must be a whole number >= 1, got {self.step_cap!r}")
        if self.move_cost < 0:
            raise ValueError(f"move_cost must be >= 0, got {self.move_cost}")
        if not 0.0 <= self.action_noise < 1.0:
            raise ValueError(f"action_noise must lie in [0, 1), got {self.action_noise}")
        check_choices(
            self,
            {
                "collision_update": COLLISION_UPDATES,
                "tie_break": TIE_BREAKS,
                "jsal_exploration": JSAL_EXPLORATIONS,
                "jsal_arrived": JSAL_ARRIVED,
                "step_metric": STEP_METRICS,
            },
        )
        if sorted(self.action_order) != sorted("NESW") or len(self.action_order) != 4:
            raise ValueError(
                f"action_order must be a permutation of NESW, got {self.action_order!r}"
            )

    def replace(self, **changes: Any) -> DynamicsConfig:
        return replace(self, **changes)

    def as_dict(self) -> dict[str, object]:
        return asdict(self)

    def differences(self, other: DynamicsConfig) -> dict[str, tuple[object, object]]:
        """The fields where ``other`` differs from this config, as (ours, theirs)."""
        return {
            f.name: (getattr(self, f.name), getattr(other, f.name))
            for f in fields(self)
            if getattr(self, f.name) != getattr(other, f.name)
        }


class Kernel(NamedTuple):
    """The scalars the compiled loops need, passed as an argument (never a module constant,
    which Numba would freeze into its cache)."""

    alpha: float
    gamma: float
    epsilon: float
    goal_reward: float
    wall_reward: float
    collision_reward: float
    move_cost: float
    initial_q: float
    step_cap: int
    swap_is_collision: bool
    arrived_leaves: bool
    collision_ends: bool
    collision_update: int
    tie_random: bool
    jsal_joint_exploration: bool
    jsal_fixed_arrived: bool
    use_trace: bool
    trace_decay: float  # gamma * lambda of Q(lambda)
    action_noise: float  # probability that a robot's move fails (it stays, reward 0)


def kernel_args(params, dynamics: DynamicsConfig) -> Kernel:
    """Pack :class:`~coordlearn.params.Parameters` and a :class:`DynamicsConfig` for Numba."""
    return Kernel(
        float(params.alpha),
        float(params.gamma),
        float(params.epsilon),
        float(params.goal_reward),
        float(params.wall_reward),
        float(params.collision_reward),
        float(dynamics.move_cost),
        float(dynamics.initial_q),
        int(dynamics.step_cap),
        bool(dynamics.swap_is_collision),
        bool(dynamics.arrived_leaves),
        bool(dynamics.collision_ends_episode),
        COLLISION_UPDATES.index(dynamics.collision_update),
        dynamics.tie_break == "random",
        dynamics.jsal_exploration == "joint",
        dynamics.jsal_arrived == "fixed",
        bool(dynamics.baseline_trace),
        float(params.gamma * params.trace_decay),
        float(dynamics.action_noise),
    )


def ordered_moves(moves: np.ndarray, action_order: str) -> np.ndarray:
    """The move table with its columns in ``action_order`` (a permutation of ``NESW``)."""
    return np.ascontiguousarray(moves[:, ["NESW".index(a) for a in action_order]])


# --------------------------------------------------------------------------- compiled core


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


@helper
def bootstrap(collided, reached, nxt, start, k):
    """The cell whose value a robot's update bootstraps from after a step.

    Returns a cell index, :data:`TERMINAL` (target is the reward alone) or
    :data:`NO_UPDATE` (skip the update), following ``collision_update`` after a collision.
    """
    if collided:
        mode = k.collision_update
        if mode == 0:
            return TERMINAL
        if mode == 1:
            return start
        if mode == 2:
            return nxt
        return NO_UPDATE
    if reached:
        return TERMINAL
    return nxt


@helper
def bootstrap_cell(i, collided, s, starts, k):
    """:func:`bootstrap` for robot i on the :class:`StepArrays` ``s``."""
    return bootstrap(collided, s.reached[i], s.nxt[i], starts[i], k)


@helper
def greedy(q_row, tie_random, stream):
    """argmax of a Q row; ties broken uniformly at random (reservoir sampling, drawing from
    the :mod:`~coordlearn.env.rng` ``stream``) or to the first."""
    best = q_row[0]
    idx = 0
    count = 1
    for a in range(1, q_row.shape[0]):
        v = q_row[a]
        if v > best:
            best = v
            idx = a
            count = 1
        elif v == best and tie_random:
            count += 1
            if rng.random(stream) * count < 1.0:
                idx = a
    return idx


@helper
def epsilon_greedy(q_row, epsilon, tie_random, stream):
    """The fixed epsilon-greedy policy of Section V-A."""
    u = rng.random(stream)
    if u < epsilon:
        # reuse the draw: u / epsilon is uniform on [0, 1) given u < epsilon
        return int(u / epsilon * q_row.shape[0])
    return greedy(q_row, tie_random, stream)


@helper
def row_max(q_row):
    best = q_row[0]
    for a in range(1, q_row.shape[0]):
        if q_row[a] > best:
            best = q_row[a]
    return best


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


@helper
def td_target(reward, boot, next_max, k):
    """The one-step Q-learning target of equation (2), r + gamma max_a' Q(s', a').

    ``reward`` is the environment reward; the learning-only ``move_cost`` is taken off here.
    ``next_max`` is ignored when ``boot`` (what :func:`bootstrap` returned) is
    :data:`TERMINAL`.
    """
    target = reward - k.move_cost
    if boot >= 0:
        target += k.gamma * next_max
    return target


@helper
def joint_bootstrap_pair(collided, g0, g1, on0, on1, n0, n1, starts, n_cells, k):
    """Like :func:`bootstrap` for a learner over the joint state s1 * N + s2."""
    if collided:
        mode = k.collision_update
        if mode == 0:
            return TERMINAL
        if mode == 1:
            return starts[0] * n_cells + starts[1]
        if mode == 2:
            return n0 * n_cells + n1
        return NO_UPDATE
    if (g0 or not on0) and (g1 or not on1):
        return TERMINAL
    return n0 * n_cells + n1


@helper
def joint_bootstrap(collided, s, starts, n_cells, k):
    """:func:`joint_bootstrap_pair` on the :class:`StepArrays` ``s``."""
    return joint_bootstrap_pair(
        collided,
        s.reached[0],
        s.reached[1],
        s.active[0],
        s.active[1],
        s.nxt[0],
        s.nxt[1],
        starts,
        n_cells,
        k,
    )
