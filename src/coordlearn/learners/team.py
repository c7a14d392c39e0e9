"""What the approaches for n >= 2 robots share (beyond the paper: Section IV's future work).

A team approach learns for as many robots as its domain places
(:func:`coordlearn.env.nrobots.team_domain`); at n = 2 it gives the same numbers as the
paper's two-robot learner it extends.  It registers with ``team_memory`` (and, when it
extends a two-robot approach, ``team_of``); :func:`team_spec` finds the team approach for a
name, so that ``--robots 3 --approach IL`` runs ``IL-N``.
"""

from __future__ import annotations

import dataclasses
from math import comb
from typing import ClassVar

import numpy as np

from coordlearn.compiled import helper
from coordlearn.env.config import DynamicsConfig
from coordlearn.env.domains import Domain
from coordlearn.env.nrobots import MAX_ROBOTS, robot_count, team_log
from coordlearn.learners.base import Approach, Context, RunResult
from coordlearn.learners.registry import ApproachSpec, get_spec, specs
from coordlearn.learners.rules import bootstrap
from coordlearn.params import Parameters


class TeamApproach(Approach):
    """An approach for n >= 2 robots: the robot count is the domain's (its ``starts``); the
    run's log has one column per robot.

    A team of two runs the compiled loop of :attr:`two_robot` (the paper's learner that the
    team approach extends), unless ``general=True``: the two loops give the same numbers
    (``tests/test_nrobots.py`` runs the general loop at n = 2 against it), and the two-robot
    loops keep both robots' state in scalars, which Numba holds in registers, so two robots
    cost what they cost without the extension (``benchmarks/nrobots_benchmark.py`` times both).
    """

    team: ClassVar[bool] = True
    #: The registered two-robot approach whose loop runs a team of two (same options).
    two_robot: ClassVar[str | None] = None

    def run(
        self,
        domain: Domain,
        params: Parameters,
        dynamics: DynamicsConfig,
        seed: int,
        sampled: np.ndarray | None = None,
        *,
        general: bool = False,
    ) -> RunResult:
        """:meth:`Approach.run` for ``len(domain.starts)`` robots; ``general`` runs the
        n-robot loop even for two robots (to check or time it)."""
        robots = robot_count(domain)
        if not 2 <= robots <= MAX_ROBOTS:
            raise ValueError(f"{self.name} learns for 2 to {MAX_ROBOTS} robots, got {robots}")
        if robots == 2 and self.two_robot is not None and not general:
            paper = get_spec(self.two_robot).make(getattr(self, "options", None))
            return paper.run(domain, params, dynamics, seed, sampled)
        picked = np.zeros(0, np.int64) if sampled is None else np.asarray(sampled, np.int64)
        ctx = Context.make(domain, params, dynamics, seed, np.zeros(0, np.int64))
        log = team_log(params.episodes, dynamics.step_cap, picked, robots)
        return self._run(dataclasses.replace(ctx, log=log))


@helper
def team_bootstrap(i, s, starts, k):
    """:func:`~coordlearn.learners.rules.bootstrap` for robot i of the
    :class:`~coordlearn.env.nrobots.TeamArrays` ``s``, on its own collision flag: the cell its
    update bootstraps from, :data:`~coordlearn.learners.rules.TERMINAL` or ``NO_UPDATE``."""
    return bootstrap(s.hit[i], s.reached[i], s.nxt[i], starts[i], k)


def team_spec(name: str) -> ApproachSpec:
    """The approach that learns for n robots under ``name``: the registered approach itself
    if it is a team approach (``IDL-POOLED``), else the one that extends it (``IL`` ->
    ``IL-N``).

    Raises:
        KeyError: an unknown name, or a two-robot approach that no team approach extends
            (the message names the choices).
    """
    spec = get_spec(name)
    if spec.team:
        return spec
    for other in specs():
        if other.team_of == spec.name:
            return other
    raise KeyError(
        f"{spec.name} learns for two robots only; for more choose from {', '.join(team_names())}"
    )


def team_names() -> tuple[str, ...]:
    """The names that ``--robots`` accepts, in table order: the two-robot name of each team
    approach that extends one (``IL``), else its own (``IDL-POOLED``)."""
    return tuple(s.team_of or s.name for s in specs() if s.team)


def team_row_name(name: str) -> str:
    """The name a team cell's rows carry: ``IL`` for ``IL`` or ``IL-N``, ``IDL-POOLED``..."""
    spec = team_spec(name)
    return spec.team_of or spec.name


def masks_up_to(bits: int, ones: int) -> int:
    """How many ``bits``-bit masks have at most ``ones`` bits set."""
    return sum(comb(bits, j) for j in range(min(bits, ones) + 1))


__all__ = [
    "TeamApproach",
    "masks_up_to",
    "team_bootstrap",
    "team_names",
    "team_row_name",
    "team_spec",
]
