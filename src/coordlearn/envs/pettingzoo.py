"""The nine domains as PettingZoo environments (the Dec-MDP of Section III-A, the rules of V-A).

:class:`TwoRobotGridEnv` is a :class:`pettingzoo.ParallelEnv`: both robots act at once, as in
the paper's simultaneous-move Dec-MDP.  :func:`env` is the same environment in PettingZoo's
AEC form, made by PettingZoo's own conversion (``parallel_to_aec``).

Agents and spaces
    Two agents, ``robot_1`` and ``robot_2``.  Each has ``Discrete(4)`` actions: action ``a``
    is the a-th letter of the reading's ``DynamicsConfig.action_order`` (``NESW`` in both
    readings: 0 north, 1 east, 2 south, 3 west; :attr:`TwoRobotGridEnv.action_names`), the
    column order of the learners' Q rows, so a Q table learnt here indexes like theirs.
    Observations follow the Dec-MDP (Section III-A): each robot sees only its own local state,
    its cell, ``Discrete(N)`` with N the domain's free cells (``Domain.coords[s]`` is cell
    s's (row, col)).  With ``observe_other=True`` a robot also perceives the other robot when
    it is within the perception distance R (Table I: R = 2; the Euclidean distance of the
    cells' (row, col), IDL's default ``vision_metric``, Algorithm 2, line 6) and on the grid:
    the observation is ``MultiDiscrete([N, N + 1])``, ``[own cell, other's cell]``, where the
    value N means "not seen" (too far, or arrived and gone).

Rewards and episode ends (the chosen reading's :class:`~coordlearn.env.config.DynamicsConfig`)
    The rewards are the environment's (Section V-A, Table I): +20 for entering the own goal,
    -1 for a wall bump, -10 to both robots at a collision, 0 otherwise; the learning-only
    ``move_cost`` is never included.  A robot that reaches its goal is *terminated* and
    leaves ``agents``.  A collision that ends the episode (``collision_ends_episode``, both
    readings) terminates both robots; they stay on the cells they moved from, as in the
    compiled kernel.  Otherwise the colliding robots are sent back to their start cells and
    the episode goes on.  After ``step_cap`` steps (T = 1000) the robots still acting are
    *truncated*.  ``infos[agent]`` holds ``collision`` (the robots collided in this step)
    and ``arrived`` (the robot entered its goal in this step).

One implementation of the rules
    :meth:`TwoRobotGridEnv.step` calls the compiled ``step_pair`` and ``advance_pair`` of
    :mod:`coordlearn.env.dynamics`, the functions every learning loop runs, so the
    environment cannot drift from the learners' rules (``tests/test_envs.py`` checks them
    step by step on random action sequences).

Seeding and rendering follow Gymnasium: ``reset(seed=...)`` (re)creates ``self.np_random``
(a :class:`numpy.random.Generator` from ``gymnasium.utils.seeding.np_random``). Under the
paper's deterministic moves the dynamics draw nothing from it; with ``action_noise`` above 0
(failing moves, an invented rule) each reset draws one seed from it for the kernel's own
stream, so ``reset(seed=...)`` fixes the failures too; ``render_mode`` is
``"ansi"`` (the map as text, :meth:`~coordlearn.env.domains.Domain.render`) or
``"rgb_array"`` (a small ``uint8`` image).
"""

from __future__ import annotations

import math
from numbers import Real
from typing import Any

import gymnasium
import numpy as np
from gymnasium.utils import seeding
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec_wrapper
from pettingzoo.utils.wrappers import OrderEnforcingWrapper

from coordlearn.compiled import helper
from coordlearn.env import rng
from coordlearn.env.config import DynamicsConfig, kernel_args, ordered_moves
from coordlearn.env.domains import DOMAIN_NAMES, Domain
from coordlearn.env.dynamics import advance_pair, step_pair
from coordlearn.experiment.readings import Reading, get_reading
from coordlearn.params import Parameters

AGENTS: tuple[str, str] = ("robot_1", "robot_2")
RENDER_MODES: tuple[str, ...] = ("ansi", "rgb_array")
#: Pixels per cell side of the ``rgb_array`` image.
CELL_PIXELS = 12

# Colours of the rgb_array image; the robots' are those of the book's figures
# (coordlearn.paper.plotting.ROBOT_COLORS), repeated here so that no matplotlib is needed.
_FREE = (255, 255, 255)
_BLOCKED = (74, 74, 74)
_GRID = (200, 200, 200)
_WALL = (0, 0, 0)
_ROBOT = ((31, 119, 180), (214, 39, 40))
_GOAL = ((198, 219, 239), (252, 187, 161))
_SHARED_GOAL = (220, 200, 230)


class EnvArgumentError(ValueError, KeyError):
    """An unknown domain or reading name given to an environment: a ValueError naming the
    argument (and a KeyError, as an unknown name was before)."""

    __str__ = ValueError.__str__  # the message as written, not quoted as KeyError's


def check_action(agent: str, action: Any) -> int:
    """``action`` as the index it names (0 to 3), or ValueError naming ``agent``; checked where
    the action is given (``step``), before the compiled dynamics see it."""
    # a plain int is the fast path; numpy integers are fine too, bools and floats not
    if action.__class__ is not int and isinstance(action, np.integer):
        action = int(action)
    if action.__class__ is not int or not 0 <= action < 4:
        raise ValueError(f"{agent}: an action is 0, 1, 2 or 3, got {action!r}")
    return action


def check_arguments(
    domain: Any,
    reading: Any,
    observe_other: Any,
    params: Any,
    dynamics: Any,
    perception_distance: Any,
) -> None:
    """TypeError or ValueError naming the constructor argument that is wrong, at once (never
    an AttributeError from deep inside)."""
    if not isinstance(domain, str):
        raise TypeError(f"domain must be a domain name (str), got {domain!r}")
    if not isinstance(reading, str | Reading):
        raise TypeError(f"reading must be a reading name (str) or a Reading, got {reading!r}")
    if not isinstance(observe_other, bool | np.bool_):
        raise TypeError(f"observe_other must be True or False, got {observe_other!r}")
    if params is not None and not isinstance(params, Parameters):
        raise TypeError(f"params must be a Parameters or None, got {params!r}")
    if dynamics is not None and not isinstance(dynamics, DynamicsConfig):
        raise TypeError(f"dynamics must be a DynamicsConfig or None, got {dynamics!r}")
    if perception_distance is not None:
        if isinstance(perception_distance, bool | np.bool_) or not isinstance(
            perception_distance, Real
        ):
            raise TypeError(f"perception_distance must be a number, got {perception_distance!r}")


@helper
def _kernel_step(moves, goals, starts, p0, p1, on0, on1, a0, a1, k, stream):
    """One step of the learners' compiled loop: :func:`step_pair` then :func:`advance_pair`,
    in one call (one Python-to-Numba dispatch per environment step instead of two).  Called
    from Python, so Numba compiles it on its own; the helpers inline into it."""
    n0, n1, r0, r1, g0, g1, collided = step_pair(moves, goals, p0, p1, a0, a1, on0, on1, k, stream)
    q0, q1, o0, o1, done = advance_pair(p0, p1, on0, on1, n0, n1, g0, g1, collided, starts, k)
    return q0, q1, o0, o1, r0, r1, g0, g1, collided, done


class TwoRobotGridEnv(ParallelEnv):
    """One of the paper's nine domains as a PettingZoo ``ParallelEnv`` (module docstring).

    Args:
        domain: the paper's short name (``HG``, ``TTG``, ``TR``, ``ISR``, ``MIT``, ``PTG``,
            ``CIT``, ``SUNY``, ``CMU``), case-insensitive.
        reading: ``literal`` or ``identified`` (:mod:`coordlearn.experiment.readings`), or a
            :class:`~coordlearn.experiment.readings.Reading`: the robot cells and the rules.
        observe_other: also observe the other robot's cell when it is within
            ``perception_distance`` (``MultiDiscrete([N, N + 1])`` observations).
        render_mode: ``None``, ``"ansi"`` or ``"rgb_array"``.
        params: the rewards and R (Table I, :class:`~coordlearn.params.Parameters`).
        dynamics: rules other than the reading's (for experiments with the open points).
        perception_distance: R, by default ``params.perception_distance`` (2).
    """

    metadata: dict[str, Any] = {
        "name": "coordlearn_v0",
        "render_modes": list(RENDER_MODES),
        "render_fps": 4,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        domain: str = "HG",
        reading: str | Reading = "identified",
        *,
        observe_other: bool = False,
        render_mode: str | None = None,
        params: Parameters | None = None,
        dynamics: DynamicsConfig | None = None,
        perception_distance: float | None = None,
    ) -> None:
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(
                f"render_mode must be None or one of {', '.join(RENDER_MODES)}, got {render_mode!r}"
            )
        check_arguments(domain, reading, observe_other, params, dynamics, perception_distance)
        try:
            self.reading: Reading = get_reading(reading) if isinstance(reading, str) else reading
        except KeyError as exc:
            raise EnvArgumentError(f"reading: {exc.args[0]}") from None
        try:
            self.domain: Domain = self.reading.domain(domain)
        except KeyError as exc:
            raise EnvArgumentError(f"domain: {exc.args[0]}") from None
        self.params: Parameters = params or Parameters()
        self.dynamics: DynamicsConfig = dynamics or self.reading.dynamics
        self.observe_other = bool(observe_other)
        self.render_mode = render_mode
        self.perception_distance = float(
            self.params.perception_distance if perception_distance is None else perception_distance
        )
        # R from the argument or from params (whose own check lets an infinite R through)
        if not math.isfinite(self.perception_distance) or self.perception_distance < 0:
            raise ValueError(
                "perception_distance must be a finite number >= 0, got "
                f"{self.perception_distance!r}"
            )
        self.metadata = {**type(self).metadata, "name": f"coordlearn_{self.domain.name.lower()}_v0"}

        n = self.domain.n_cells
        self.n_cells = n
        self.step_cap = int(self.dynamics.step_cap)
        #: The compass letter of each action index (the reading's ``action_order``).
        self.action_names: tuple[str, ...] = tuple(self.dynamics.action_order)
        self._kernel = kernel_args(self.params, self.dynamics)
        self._moves = ordered_moves(self.domain.moves, self.dynamics.action_order)
        self._starts = np.array(self.domain.starts, dtype=np.int64)
        self._goals = np.array(self.domain.goals, dtype=np.int64)
        diff = (self.domain.coords[:, None, :] - self.domain.coords[None, :, :]).astype(float)
        # within[s, t]: a robot in cell s perceives a robot in cell t (Euclidean, as IDL)
        self._within = np.sqrt((diff**2).sum(axis=2)) <= self.perception_distance

        self.possible_agents: list[str] = list(AGENTS)
        self.agents: list[str] = []
        spaces: dict[str, gymnasium.spaces.Space] = {}
        for a in AGENTS:
            if self.observe_other:
                spaces[a] = gymnasium.spaces.MultiDiscrete([n, n + 1])
            else:
                spaces[a] = gymnasium.spaces.Discrete(n)
        self.observation_spaces = spaces
        self.action_spaces: dict[str, gymnasium.spaces.Space] = {
            a: gymnasium.spaces.Discrete(4) for a in AGENTS
        }
        #: The global state (both cells, N for a robot that arrived and left), for
        #: centralised training; ``state()`` returns it.
        self.state_space = gymnasium.spaces.MultiDiscrete([n + 1, n + 1])

        self._stream = rng.stream(0)  # drawn from only with action_noise (reset seeds it)
        self._np_random: np.random.Generator | None = None
        self._np_random_seed: int | None = None
        self._cells = [int(self.domain.starts[0]), int(self.domain.starts[1])]
        self._active = [False, False]
        self._arrived = [False, False]
        self._t = 0
        self._background: np.ndarray | None = None

    # ------------------------------------------------------------------ the PettingZoo API

    def observation_space(self, agent: str) -> gymnasium.spaces.Space:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Space:
        return self.action_spaces[agent]

    @property
    def np_random(self) -> np.random.Generator:
        """The environment's generator (created unseeded on first use, as in Gymnasium)."""
        if self._np_random is None:
            self._np_random, self._np_random_seed = seeding.np_random()
        return self._np_random

    @np_random.setter
    def np_random(self, value: np.random.Generator) -> None:
        self._np_random = value
        self._np_random_seed = -1

    @property
    def np_random_seed(self) -> int:
        """The seed of :attr:`np_random` (-1 if it was set directly, as in Gymnasium)."""
        if self._np_random_seed is None:
            self._np_random, self._np_random_seed = seeding.np_random()
        return self._np_random_seed

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, dict]]:
        """Both robots on their start cells (Algorithm 2, line 2); ``options`` is unused."""
        if seed is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seed)
        self._cells = [int(self.domain.starts[0]), int(self.domain.starts[1])]
        self._active = [True, True]
        self._arrived = [False, False]
        self._t = 0
        if self._kernel.action_noise > 0.0:
            # the invented failing moves draw from the kernel's own stream, seeded from
            # np_random so that reset(seed=...) fixes them too
            self._stream = rng.stream(int(self.np_random.integers(2**31 - 1)))
        self.agents = list(AGENTS)
        return {a: self._observe(i) for i, a in enumerate(AGENTS)}, {a: {} for a in AGENTS}

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[dict[str, Any], dict[str, float], dict[str, bool], dict[str, bool], dict[str, dict]]:
        """Move the robots in ``agents`` at once (Section V-A); actions of others are ignored."""
        live = [i for i in (0, 1) if self._active[i]]
        if not live:
            raise RuntimeError("the episode is over (no agents left): call reset()")
        acts = [0, 0]
        for i in live:
            try:
                a = actions[AGENTS[i]]
            except KeyError:
                raise ValueError(
                    f"step() needs an action for every agent in env.agents, missing {AGENTS[i]!r}"
                ) from None
            acts[i] = check_action(AGENTS[i], a)
        p0, p1, on0, on1, r0, r1, g0, g1, collided, done = _kernel_step(
            self._moves,
            self._goals,
            self._starts,
            self._cells[0],
            self._cells[1],
            self._active[0],
            self._active[1],
            acts[0],
            acts[1],
            self._kernel,
            self._stream,
        )
        self._cells = [p0, p1]
        self._t += 1
        rewards, reached = (r0, r1), (g0, g1)
        self._arrived = [self._arrived[0] or g0, self._arrived[1] or g1]
        cut = not done and self._t >= self.step_cap
        # An ending collision leaves the kernel's active flags as they were: both are done.
        self._active = [False, False] if done or cut else [on0, on1]
        obs, rew, term, trunc, info = {}, {}, {}, {}, {}
        for i in live:
            agent = AGENTS[i]
            obs[agent] = self._observe(i)
            rew[agent] = rewards[i]
            term[agent] = done or reached[i]
            trunc[agent] = cut and not reached[i]
            info[agent] = {"collision": collided, "arrived": reached[i]}
        self.agents = [AGENTS[i] for i in (0, 1) if self._active[i]]
        return obs, rew, term, trunc, info

    def state(self) -> np.ndarray:
        """Both robots' cells, N for a robot that arrived and left the grid."""
        return np.array([self._cell_or_gone(0), self._cell_or_gone(1)], dtype=np.int64)

    def render(self) -> str | np.ndarray | None:
        """The current map in the ``render_mode`` (``None`` without one, with a warning)."""
        if self.render_mode is None:
            gymnasium.logger.warn(
                "render() was called without a render_mode: pass "
                "render_mode='ansi' or 'rgb_array' to the constructor"
            )
            return None
        if self.render_mode == "ansi":
            return self._render_text()
        return self._render_rgb()

    def close(self) -> None:
        """Nothing to release (no window is opened)."""

    # ------------------------------------------------------------------ helpers

    def _cell_or_gone(self, i: int) -> int:
        # an arrived robot leaves the grid unless the rules keep it on its goal as an obstacle
        gone = self._arrived[i] and self.dynamics.arrived_leaves
        return self.n_cells if gone else self._cells[i]

    def _observe(self, i: int) -> Any:
        own = self._cells[i]
        if not self.observe_other:
            return np.int64(own)  # the dtype of Discrete (PettingZoo's api_test checks it)
        other = self._cell_or_gone(1 - i)
        seen = other < self.n_cells and self._within[own, other]
        return np.array([own, other if seen else self.n_cells], dtype=np.int64)

    def _render_text(self) -> str:
        # the robots' cells as 1 and 2 (the empty start cells as plain free cells)
        marks = {int(s): "." for s in self.domain.starts}
        status = []
        for i, agent in enumerate(AGENTS):
            cell = self._cell_or_gone(i)
            if cell < self.n_cells:
                marks[cell] = str(i + 1)
                r, c = self.domain.coords[cell]
                where = f"({r}, {c})"
            else:
                where = "arrived"
            status.append(f"{agent} {where}")
        head = f"{self.domain.name} t={self._t}: " + ", ".join(status)
        return head + "\n" + self.domain.render(marks)

    def _render_rgb(self) -> np.ndarray:
        if self._background is None:
            self._background = self._draw_map()
        img = self._background.copy()
        k = CELL_PIXELS
        for i in (0, 1):
            cell = self._cell_or_gone(i)
            if cell < self.n_cells:
                r, c = self.domain.coords[cell]
                img[r * k + 3 : (r + 1) * k - 2, c * k + 3 : (c + 1) * k - 2] = _ROBOT[i]
        return img

    def _draw_map(self) -> np.ndarray:
        d, k = self.domain, CELL_PIXELS
        img = np.empty((d.height * k, d.width * k, 3), dtype=np.uint8)
        img[:] = _BLOCKED
        for s, (r, c) in enumerate(d.coords):
            colour = _FREE
            if s == d.goals[0] == d.goals[1]:
                colour = _SHARED_GOAL
            elif s in d.goals:
                colour = _GOAL[d.goals.index(s)]
            img[r * k : (r + 1) * k, c * k : (c + 1) * k] = _GRID
            img[r * k + 1 : (r + 1) * k, c * k + 1 : (c + 1) * k] = colour
        # thin walls: a move into a free neighbour that returns the same cell
        for s, (r, c) in enumerate(d.coords):
            for a, (dr, dc) in enumerate(((-1, 0), (0, 1), (1, 0), (0, -1))):
                rr, cc = r + dr, c + dc
                inside = 0 <= rr < d.height and 0 <= cc < d.width
                if inside and d.cell_index[rr, cc] >= 0 and d.moves[s, a] == s:
                    if dr == -1:
                        img[r * k : r * k + 2, c * k : (c + 1) * k] = _WALL
                    elif dr == 1:
                        img[(r + 1) * k - 2 : (r + 1) * k, c * k : (c + 1) * k] = _WALL
                    elif dc == -1:
                        img[r * k : (r + 1) * k, c * k : c * k + 2] = _WALL
                    else:
                        img[r * k : (r + 1) * k, (c + 1) * k - 2 : (c + 1) * k] = _WALL
        return img


def parallel_env(
    domain: str = "HG", reading: str | Reading = "identified", **kwargs: Any
) -> TwoRobotGridEnv:
    """The ``ParallelEnv`` of one domain under one reading (keywords as
    :class:`TwoRobotGridEnv`)."""
    return TwoRobotGridEnv(domain, reading, **kwargs)


class _CheckedAEC(parallel_to_aec_wrapper):
    """PettingZoo's AEC conversion, with each action checked as it is given: an out-of-range
    action is refused at once, naming the agent that gave it, and is not stored, so the
    environment stays as it was and the next valid action goes on (the plain conversion
    stores it and the step fails one agent later, blaming the other robot)."""

    def step(self, action: Any) -> None:
        agent = self.agent_selection
        if not (self.terminations[agent] or self.truncations[agent]):
            action = check_action(agent, action)
        super().step(action)


def env(domain: str = "HG", reading: str | Reading = "identified", **kwargs: Any) -> AECEnv:
    """The AEC version of :func:`parallel_env`, by PettingZoo's ``parallel_to_aec``
    conversion (with each action checked as it is given): the robots choose one after the
    other and the step is taken when both have chosen."""
    return OrderEnforcingWrapper(_CheckedAEC(parallel_env(domain, reading, **kwargs)))


__all__ = [
    "AGENTS",
    "DOMAIN_NAMES",
    "RENDER_MODES",
    "EnvArgumentError",
    "check_arguments",
    "TwoRobotGridEnv",
    "check_action",
    "env",
    "parallel_env",
]
