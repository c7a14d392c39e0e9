"""The maps with n >= 2 robots as PettingZoo environments (beyond the paper's two robots).

:class:`TeamGridEnv` is a :class:`pettingzoo.ParallelEnv` like
:class:`~coordlearn.envs.pettingzoo.TwoRobotGridEnv`, for the standard placements of
:mod:`coordlearn.env.nrobots` (an invented rule: the paper has two robots): agents
``robot_1`` ... ``robot_n``, each with ``Discrete(4)`` actions in the reading's action order
and its cell as observation (``Discrete(N)``); with ``observe_other=True`` the observation
is ``MultiDiscrete([N, N + 1, ..., N + 1])``: its own cell, then every other robot's cell in
robot order when that robot is within the perception distance R and on the grid (N: not
seen).  The rules are the n-robot step of :mod:`coordlearn.env.nrobots`, the step the team
learners run (one implementation of the rules): a robot that reaches its goal is
terminated; a collision that ends the episode terminates every robot; after ``step_cap``
steps the robots still acting are truncated.  ``infos[agent]`` holds ``collision`` (this
robot collided in this step), ``any_collision`` and ``arrived``.  At n = 2 the environment
steps exactly as the two-robot one (``tests/test_envs_teams.py``).

Seeding and rendering follow :class:`~coordlearn.envs.pettingzoo.TwoRobotGridEnv`.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np
from gymnasium.utils import seeding
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils.conversions import parallel_to_aec

from coordlearn.compiled import helper
from coordlearn.env import rng
from coordlearn.env.config import DynamicsConfig, kernel_args, ordered_moves
from coordlearn.env.domains import Domain
from coordlearn.env.nrobots import TeamArrays, render_team, team_advance, team_step
from coordlearn.envs.pettingzoo import RENDER_MODES, EnvArgumentError, check_arguments
from coordlearn.experiment.readings import Reading, get_reading
from coordlearn.experiment.teams import team_reading
from coordlearn.params import Parameters

CELL_PIXELS = 12
_FREE = (255, 255, 255)
_BLOCKED = (74, 74, 74)
_GRID = (200, 200, 200)
#: Robot colours of the rgb_array image (matplotlib's tab10), repeated past ten robots.
_ROBOTS = (
    (31, 119, 180),
    (214, 39, 40),
    (44, 160, 44),
    (255, 127, 14),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
)


@helper
def _team_kernel_step(moves, goals, starts, s, k, stream):
    """One step of the team learners' loop: ``team_step`` then ``team_advance`` (one call
    from Python per environment step)."""
    collided = team_step(moves, goals, s, k, stream)
    done = team_advance(s, collided, starts, k)
    return collided, done


def agent_names(robots: int) -> list[str]:
    return [f"robot_{i + 1}" for i in range(robots)]


class TeamGridEnv(ParallelEnv):
    """One of the maps with ``robots`` robots as a PettingZoo ``ParallelEnv`` (the module
    docstring).

    Args:
        domain: HG, TTG, TR, ISR, CIT or CMU for 3 or 4 robots (the standard placements);
            any of the nine maps for 2.
        robots: n >= 2.
        reading: ``literal`` or ``identified``, or a
            :class:`~coordlearn.experiment.readings.Reading`.
        observe_other, render_mode, params, dynamics, perception_distance: as
            :class:`~coordlearn.envs.pettingzoo.TwoRobotGridEnv`.
    """

    metadata: dict[str, Any] = {
        "name": "coordlearn_team_v0",
        "render_modes": list(RENDER_MODES),
        "render_fps": 4,
        "is_parallelizable": True,
    }

    def __init__(
        self,
        domain: str = "HG",
        robots: int = 3,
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
        # the two-robot environment's checks: one line naming the wrong argument
        check_arguments(domain, reading, observe_other, params, dynamics, perception_distance)
        if isinstance(robots, bool | np.bool_) or not isinstance(robots, int | np.integer):
            raise TypeError(f"robots must be a whole number, got {robots!r}")
        try:
            base = get_reading(reading) if isinstance(reading, str) else reading
        except KeyError as exc:
            raise EnvArgumentError(f"reading: {exc.args[0]}") from None
        self.reading = team_reading(base, int(robots))
        try:
            team: Domain = self.reading.domain(domain)
        except KeyError as exc:
            raise EnvArgumentError(f"domain: {exc.args[0]}") from None
        self.domain: Domain = team
        self.robots = len(self.domain.starts)
        self.params: Parameters = params or Parameters()
        self.dynamics: DynamicsConfig = dynamics or self.reading.dynamics
        self.observe_other = bool(observe_other)
        self.render_mode = render_mode
        self.perception_distance = float(
            self.params.perception_distance if perception_distance is None else perception_distance
        )
        if not math.isfinite(self.perception_distance) or self.perception_distance < 0:
            raise ValueError(
                "perception_distance must be a finite number >= 0, got "
                f"{self.perception_distance!r}"
            )
        self.metadata = {
            **type(self).metadata,
            "name": f"coordlearn_{self.domain.name.lower()}_{self.robots}robots_v0",
        }
        n = self.n_cells = self.domain.n_cells
        self.step_cap = int(self.dynamics.step_cap)
        self.action_names: tuple[str, ...] = tuple(self.dynamics.action_order)
        self._kernel = kernel_args(self.params, self.dynamics)
        self._moves = ordered_moves(self.domain.moves, self.dynamics.action_order)
        self._starts = np.array(self.domain.starts, dtype=np.int64)
        self._goals = np.array(self.domain.goals, dtype=np.int64)
        diff = (self.domain.coords[:, None, :] - self.domain.coords[None, :, :]).astype(float)
        self._within = np.sqrt((diff**2).sum(axis=2)) <= self.perception_distance

        names = agent_names(self.robots)
        self.possible_agents: list[str] = list(names)
        self.agents: list[str] = []
        if self.observe_other:
            space: gymnasium.spaces.Space = gymnasium.spaces.MultiDiscrete(
                [n] + [n + 1] * (self.robots - 1)
            )
        else:
            space = gymnasium.spaces.Discrete(n)
        self.observation_spaces = {a: space for a in names}
        self.action_spaces: dict[str, gymnasium.spaces.Space] = {
            a: gymnasium.spaces.Discrete(4) for a in names
        }
        self.state_space = gymnasium.spaces.MultiDiscrete([n + 1] * self.robots)
        self._stream = rng.stream(0)
        self._np_random: np.random.Generator | None = None
        self._np_random_seed: int | None = None
        self._s = TeamArrays.allocate(self.robots)
        self._s.pos[:] = self._starts
        self._arrived = np.zeros(self.robots, dtype=bool)
        self._t = 0

    def observation_space(self, agent: str) -> gymnasium.spaces.Space:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Space:
        return self.action_spaces[agent]

    @property
    def np_random(self) -> np.random.Generator:
        if self._np_random is None:
            self._np_random, self._np_random_seed = seeding.np_random()
        return self._np_random

    @np_random.setter
    def np_random(self, value: np.random.Generator) -> None:
        self._np_random = value
        self._np_random_seed = -1

    @property
    def np_random_seed(self) -> int:
        if self._np_random_seed is None:
            self._np_random, self._np_random_seed = seeding.np_random()
        return self._np_random_seed

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, dict]]:
        """Every robot on its start cell; ``options`` is unused."""
        if seed is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seed)
        self._s.pos[:] = self._starts
        self._s.active[:] = True
        self._arrived[:] = False
        self._t = 0
        if self._kernel.action_noise > 0.0:
            self._stream = rng.stream(int(self.np_random.integers(2**31 - 1)))
        self.agents = list(self.possible_agents)
        return {a: self._observe(i) for i, a in enumerate(self.agents)}, {
            a: {} for a in self.agents
        }

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[dict[str, Any], dict[str, float], dict[str, bool], dict[str, bool], dict[str, dict]]:
        """Move the robots in ``agents`` at once; actions of others are ignored."""
        live = [i for i in range(self.robots) if self._s.active[i]]
        if not live:
            raise RuntimeError("the episode is over (no agents left): call reset()")
        for i in live:
            name = self.possible_agents[i]
            try:
                a = actions[name]
            except KeyError:
                raise ValueError(
                    f"step() needs an action for every agent in env.agents, missing {name!r}"
                ) from None
            if a.__class__ is not int and isinstance(a, np.integer):
                a = int(a)
            if a.__class__ is not int or not 0 <= a < 4:
                raise ValueError(f"{name}: an action is 0, 1, 2 or 3, got {a!r}")
            self._s.act[i] = a
        collided, done = _team_kernel_step(
            self._moves, self._goals, self._starts, self._s, self._kernel, self._stream
        )
        self._t += 1
        reached = self._s.reached.copy()
        self._arrived |= reached & np.isin(np.arange(self.robots), live)
        cut = not done and self._t >= self.step_cap
        if done or cut:
            self._s.active[:] = False
        obs, rew, term, trunc, info = {}, {}, {}, {}, {}
        for i in live:
            agent = self.possible_agents[i]
            obs[agent] = self._observe(i)
            rew[agent] = float(self._s.rew[i])
            term[agent] = bool(done or reached[i])
            trunc[agent] = bool(cut and not reached[i])
            info[agent] = {
                "collision": bool(self._s.hit[i]),
                "any_collision": bool(collided),
                "arrived": bool(reached[i]),
            }
        self.agents = [self.possible_agents[i] for i in range(self.robots) if self._s.active[i]]
        return obs, rew, term, trunc, info

    def state(self) -> np.ndarray:
        """Every robot's cell, N for a robot that arrived and left the grid."""
        return np.array([self._cell_or_gone(i) for i in range(self.robots)], dtype=np.int64)

    def render(self) -> str | np.ndarray | None:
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
        """Nothing to release."""

    def _cell_or_gone(self, i: int) -> int:
        gone = self._arrived[i] and self.dynamics.arrived_leaves
        return self.n_cells if gone else int(self._s.pos[i])

    def _observe(self, i: int) -> Any:
        own = int(self._s.pos[i])
        if not self.observe_other:
            return np.int64(own)
        seen = [own]
        for j in range(self.robots):
            if j == i:
                continue
            other = self._cell_or_gone(j)
            seen.append(
                other if other < self.n_cells and self._within[own, other] else self.n_cells
            )
        return np.array(seen, dtype=np.int64)

    def _render_text(self) -> str:
        lines = render_team(self.domain).split("\n")
        grid = [line.split(" ") for line in lines]
        for row in grid:  # the robots now, not their starts
            for c, ch in enumerate(row):
                if ch.isdigit() or ch == "+":
                    row[c] = "."
        status = []
        for i in range(self.robots):
            cell = self._cell_or_gone(i)
            if cell < self.n_cells:
                r, c = (int(x) for x in self.domain.coords[cell])
                grid[r][c] = str(i + 1) if i < 9 else "+"
                status.append(f"robot_{i + 1} ({r}, {c})")
            else:
                status.append(f"robot_{i + 1} arrived")
        head = f"{self.domain.name} t={self._t}: " + ", ".join(status)
        return head + "\n" + "\n".join(" ".join(row) for row in grid)

    def _render_rgb(self) -> np.ndarray:
        d, k = self.domain, CELL_PIXELS
        img = np.empty((d.height * k, d.width * k, 3), dtype=np.uint8)
        img[:] = _BLOCKED
        for r, c in d.coords:
            img[r * k : (r + 1) * k, c * k : (c + 1) * k] = _GRID
            img[r * k + 1 : (r + 1) * k, c * k + 1 : (c + 1) * k] = _FREE
        for i in range(self.robots):
            cell = self._cell_or_gone(i)
            if cell < self.n_cells:
                r, c = d.coords[cell]
                colour = _ROBOTS[i % len(_ROBOTS)]
                img[r * k + 3 : (r + 1) * k - 2, c * k + 3 : (c + 1) * k - 2] = colour
        return img


def team_parallel_env(
    domain: str = "HG", robots: int = 3, reading: str | Reading = "identified", **kwargs: Any
) -> TeamGridEnv:
    """The ``ParallelEnv`` of a map with ``robots`` robots (keywords as
    :class:`TeamGridEnv`)."""
    return TeamGridEnv(domain, robots, reading, **kwargs)


def team_env(
    domain: str = "HG", robots: int = 3, reading: str | Reading = "identified", **kwargs: Any
) -> AECEnv:
    """The AEC version of :func:`team_parallel_env` (PettingZoo's ``parallel_to_aec``)."""
    return parallel_to_aec(team_parallel_env(domain, robots, reading, **kwargs))


__all__ = ["TeamGridEnv", "agent_names", "team_env", "team_parallel_env"]
