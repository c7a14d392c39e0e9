"""Readings with n robots (beyond the paper): the protocol of Section V-A for teams.

A :class:`TeamReading` is a :class:`~coordlearn.experiment.readings.Reading` with a robot
count: its domains place that many robots (:func:`coordlearn.env.nrobots.team_domain`, the
standard placements, an invented rule) and its approaches are the team approaches
(:func:`coordlearn.learners.team.team_spec`: ``IL`` runs ``IL-N``).  Everything else, the
protocol, the seeds, the worker processes, the measures and the run keys, is the two-robot
machinery unchanged: a team's runs go through
:func:`~coordlearn.experiment.executors.run_tasks` like any other.  Reward is then the mean of
the n robots' returns, Collision the fraction of episodes with any collision, and Step is
taken over the episodes in which every robot arrived without a collision.

:func:`team_memory_needed` is the command line's check before any work: a map or count
without a placement, an approach without a team version, or a table that does not fit in
the memory available (by the registry's ``team_memory`` hint) is refused with one line.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from coordlearn.env.domains import Domain, load_domain
from coordlearn.env.nrobots import PlacementError, render_team, team_domain
from coordlearn.experiment.protocol import available_memory
from coordlearn.experiment.readings import Reading
from coordlearn.learners import Approach
from coordlearn.learners.team import team_spec
from coordlearn.params import Parameters


@dataclass(frozen=True)
class TeamReading(Reading):
    """A reading whose domains place ``robots`` robots and whose approaches learn for them.

    Attributes:
        robots: n >= 2; at n = 2 the domains are the reading's own and the team learners
            give the two-robot learners' numbers.
    """

    robots: int = 2

    def domain(self, name: str) -> Domain:
        return team_domain(super().domain(name), self.robots)

    def approach(self, name: str) -> Approach:
        spec = team_spec(name)
        return spec.make(self.options(spec.options) if spec.options else None)

    def replace(self, name: str | None = None, **values: Any) -> TeamReading:
        return team_reading(super().replace(name, **values), self.robots)

    def fields(self) -> dict[str, Any]:
        out = super().fields()
        if self.robots != 2:
            out["robots"] = self.robots
        return out


def team_reading(reading: Reading, robots: int) -> TeamReading:
    """``reading`` with ``robots`` robots."""
    if robots < 2:
        raise PlacementError(f"a team needs at least 2 robots, got {robots}")
    return TeamReading(
        reading.name,
        reading.dynamics,
        dict(reading.robot_cells),
        dict(reading.learner_options),
        dict(reading.blocked_cells),
        int(robots),
    )


def describe_team(reading: TeamReading, name: str) -> str:
    """``coordlearn show NAME --robots N``: the placement, each robot's trip, the map."""
    dom = reading.domain(name)
    n = len(dom.starts)
    head = f"{dom.name}: {n} robots"
    if n > 2:
        head += " (a standard placement: an invented rule, beyond the paper's two robots)"
    lines = [head]
    for k, (s, g) in enumerate(zip(dom.starts, dom.goals)):
        (r0, c0), (r1, c1) = dom.coords[s], dom.coords[g]
        steps = int(dom.distances_from(s)[g])
        lines.append(f"robot {k + 1}: start ({r0}, {c0}) goal ({r1}, {c1}), shortest path {steps}")
    return "\n".join([*lines, "", render_team(dom)])


def gib(n: float) -> str:
    value = n / 2**30
    return f"{value:,.1f} GiB" if value < 1e6 else f"{value:.1e} GiB"


def team_memory_needed(
    cells: Sequence[tuple[str, str]],
    reading: TeamReading,
    params: Parameters,
    workers: int = 1,
    samples: int = 50,
    curve_bin: int = 10,
    limit: float | None = None,
) -> tuple[float, float]:
    """Like :func:`~coordlearn.experiment.protocol.memory_needed` for a team: the bytes of
    the largest run and the bytes kept per run of every cell, after checking every cell.

    Raises:
        PlacementError: a domain without a placement of ``reading.robots`` robots.
        KeyError: an approach without a team version (the message names the choices).
        ValueError: a cell whose run would not fit in ``limit`` bytes (by default the
            memory available now) with ``workers`` runs at once, naming its table's size.
    """
    n = reading.robots
    limit = available_memory() if limit is None else limit
    step_cap = reading.dynamics.step_cap
    trajectories = float(min(samples, params.averaged_episodes)) * (step_cap + 1) * n * 8
    peak, kept = 0.0, 0.0
    for domain, approach in cells:
        dom = reading.domain(domain)
        spec = team_spec(approach)
        assert spec.team_memory is not None  # team_spec returns team approaches only
        table = spec.team_memory(dom.n_cells, n)
        log = params.episodes * (25.0 + 24.0 * n) + trajectories
        if (table + log) * workers > limit:
            raise ValueError(
                f"{spec.team_of or spec.name} for {n} robots on {dom.name} needs about "
                f"{gib(table + log)} per run ({dom.n_cells} cells; the registry's memory "
                f"hint), x {workers} run(s) at once, more than the {gib(limit)} available: "
                "its table does not fit"
            )
        peak = max(peak, table + log)
        kept += 2 * 8.0 * params.episodes / curve_bin + trajectories + 16.0 * n * dom.n_cells
    return peak, kept


def fits(domain: str, approach: str, robots: int, budget: float) -> bool:
    """Whether one run of ``approach`` for ``robots`` robots on ``domain`` takes at most
    ``budget`` bytes by the registry's memory hint."""
    spec = team_spec(approach)
    assert spec.team_memory is not None
    return spec.team_memory(load_domain(domain).n_cells, robots) <= budget


__all__ = [
    "PlacementError",
    "TeamReading",
    "describe_team",
    "fits",
    "gib",
    "team_memory_needed",
    "team_reading",
]
