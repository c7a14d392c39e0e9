"""The environment's and the baselines' open points, declared once: :class:`DynamicsConfig`
(each field an :func:`~coordlearn.open_points.open_point`, the literal reading's value as its
default), and :class:`Kernel`, the scalars the compiled loops receive, built from a config and
Table I's :class:`~coordlearn.params.Parameters` by :func:`kernel_args`.

The step that these rules govern is :mod:`coordlearn.env.dynamics`; the book's reproduction
notes (``book/notes.md``, section 1) give the evidence behind each default.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from typing import Any, NamedTuple

import numpy as np

from coordlearn.open_points import check_closed, code, open_point

COLLISION_UPDATES = ("terminal", "bootstrap_start", "bootstrap_next", "none")


TIE_BREAKS = ("random", "first")


JSAL_EXPLORATIONS = ("per_robot", "joint")


JSAL_ARRIVED = ("free", "fixed")


STEP_METRICS = ("max", "mean")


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
            (:mod:`coordlearn.learners.traces`) instead of one-step Q-learning.
        action_noise: the probability that a move fails and the robot stays where it was,
            with reward 0 (an invented rule: the paper's moves are deterministic; drawn from
            the run's stream only when it is above 0).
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
        closed=True,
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
        closed=True,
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
        closed=True,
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
        closed=True,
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
        closed=True,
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
        check_closed(self)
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
        alpha=float(params.alpha),
        gamma=float(params.gamma),
        epsilon=float(params.epsilon),
        goal_reward=float(params.goal_reward),
        wall_reward=float(params.wall_reward),
        collision_reward=float(params.collision_reward),
        move_cost=float(dynamics.move_cost),
        initial_q=float(dynamics.initial_q),
        step_cap=int(dynamics.step_cap),
        swap_is_collision=bool(dynamics.swap_is_collision),
        arrived_leaves=bool(dynamics.arrived_leaves),
        collision_ends=bool(dynamics.collision_ends_episode),
        collision_update=code(dynamics, "collision_update"),
        tie_random=dynamics.tie_break == "random",
        jsal_joint_exploration=dynamics.jsal_exploration == "joint",
        jsal_fixed_arrived=dynamics.jsal_arrived == "fixed",
        use_trace=bool(dynamics.baseline_trace),
        trace_decay=float(params.gamma * params.trace_decay),
        action_noise=float(dynamics.action_noise),
    )


def ordered_moves(moves: np.ndarray, action_order: str) -> np.ndarray:
    """The move table with its columns in ``action_order`` (a permutation of ``NESW``)."""
    return np.ascontiguousarray(moves[:, ["NESW".index(a) for a in action_order]])
