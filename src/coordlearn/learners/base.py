"""The one small interface that every approach implements.

An approach learns for one run (``episodes`` episodes from one seed) and returns the
per-episode log plus what the tables count.  A new approach is one new module with a
subclass of :class:`Approach` that registers itself (:func:`coordlearn.learners.registry.register`).
"""

from __future__ import annotations

import abc
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from coordlearn.env import rng
from coordlearn.env.config import DynamicsConfig, Kernel, kernel_args, ordered_moves
from coordlearn.env.domains import Domain
from coordlearn.env.dynamics import EpisodeLog, World
from coordlearn.params import Parameters


@dataclass
class RunResult:
    """One run's output.

    Attributes:
        log: the per-episode records (:class:`~coordlearn.env.dynamics.EpisodeLog`).
        states, actions, q_values: the table sizes as Tables II and III count them
            (the reproduction notes, ``book/notes.md``, section 3), per robot.
        independent_degree: ``(2, N)``, each robot's final independent degree xi per cell
            (IDL), or 1 - [cell is coordinated] (CL); None for IL and JSAL.
        extras: other per-run figures (for example CL's coordinated-region size).
        tables: what the run learnt: :class:`QTables` for IL and JSAL, the approach's own
            dataclass for the others (:class:`~coordlearn.learners.idl.IDLTables`,
            :class:`~coordlearn.learners.cl.CLTables`).
    """

    log: EpisodeLog
    states: float
    actions: float
    q_values: float
    independent_degree: np.ndarray | None = None
    extras: dict[str, float] = field(default_factory=dict)
    tables: Any = field(default=None, repr=False)


@dataclass
class QTables:
    """A learner's Q values: IL's ``(2, N, 4)`` pair of tables Q_i(s_i, a_i), JSAL's
    ``(N * N, 16)`` joint table Q(s_1 * N + s_2, a_1 * 4 + a_2)."""

    q: np.ndarray


@dataclass(frozen=True)
class Context:
    """What every compiled loop needs, prepared once per run."""

    domain: Domain
    params: Parameters
    dynamics: DynamicsConfig
    kernel: Kernel
    world: World  # the move table in the reading's action order, the start and goal cells
    seed: int
    log: EpisodeLog
    stream: np.ndarray  # the run's random stream (:mod:`coordlearn.env.rng`), seeded with seed

    @property
    def moves(self) -> np.ndarray:
        return self.world.moves

    @property
    def starts(self) -> np.ndarray:
        return self.world.starts

    @property
    def goals(self) -> np.ndarray:
        return self.world.goals

    @classmethod
    def make(
        cls,
        domain: Domain,
        params: Parameters,
        dynamics: DynamicsConfig,
        seed: int,
        sampled: np.ndarray,
    ) -> Context:
        world = World(
            ordered_moves(domain.moves, dynamics.action_order),
            np.array(domain.starts, dtype=np.int64),
            np.array(domain.goals, dtype=np.int64),
        )
        return cls(
            domain,
            params,
            dynamics,
            kernel_args(params, dynamics),
            world,
            int(seed),
            EpisodeLog.allocate(params.episodes, dynamics.step_cap, sampled),
            rng.stream(int(seed)),
        )


class Approach(abc.ABC):
    """A learning approach of Section V-A (IL, JSAL, CL, IDL)."""

    name: ClassVar[str]
    #: Whether the approach learns for any number of robots (:mod:`coordlearn.learners.team`);
    #: the paper's approaches learn for two.
    team: ClassVar[bool] = False

    def run(
        self,
        domain: Domain,
        params: Parameters,
        dynamics: DynamicsConfig,
        seed: int,
        sampled: np.ndarray | None = None,
    ) -> RunResult:
        """Learn for ``params.episodes`` episodes from ``seed`` (a 32-bit integer).

        ``sampled`` lists the episodes whose trajectories are recorded (for Fig. 6).
        """
        if len(domain.starts) != 2 and not self.team:
            raise ValueError(
                f"{self.name} learns for two robots; {domain.name} places {len(domain.starts)}"
            )
        if sampled is None:
            sampled = np.zeros(0, dtype=np.int64)
        ctx = Context.make(domain, params, dynamics, seed, np.asarray(sampled, dtype=np.int64))
        return self._run(ctx)

    @abc.abstractmethod
    def _run(self, ctx: Context) -> RunResult:
        """Run the compiled loop on a prepared :class:`Context`."""
