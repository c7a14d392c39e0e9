"""The registry of approaches: one name, one factory, and what the rest of the package needs
to know about it.

Every consumer reads this registry and no other list of approach names: the command line
(which names it accepts), the protocol (how to build a learner for a run, and its cost hint for
scheduling), the figures (colour and order) and the tests.  A new approach is one file in
``coordlearn/learners/`` that subclasses :class:`~coordlearn.learners.base.Approach` and calls
:func:`register`; code outside the package can call :func:`register` the same way.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from coordlearn.learners.base import Approach


def _linear(n_cells: int) -> float:
    return float(n_cells)


def _local_tables(n_cells: int) -> float:
    return 2 * 4 * 8.0 * n_cells * 2  # two robots' Q_i (and as much again for traces)


@dataclass(frozen=True)
class ApproachSpec:
    """What the package knows of one registered approach.

    Attributes:
        name: the name in the tables and on the command line (upper case, e.g. ``IDL``).
        build: the factory; it gets the reading's options of group ``options`` (or None when
            the approach has no open options) and returns a fresh :class:`Approach`.
        options: the name of the reading's option group the approach reads (``idl``,
            ``cl``), or None.
        default_options: the options an approach gets when a reading does not set them;
            their fields (with their metadata) are the approach's open points.
        order: where the approach stands in tables and figures (Tables II and III order
            IL, CL1, CL2, IDL, JSAL).
        color: its colour in every figure.
        cost: a relative cost of one run from the map's number of free cells, for
            scheduling the longest runs first.
        memory: the bytes of one run's tables from the map's number of free cells, for
            refusing a run that cannot fit before anything is allocated.
        in_paper: one of the paper's five rows per domain.
        description: one line for help texts.
        extra: beyond the paper (an extension or a reference approach): left out of the
            default set of :func:`approach_names`, so that ``coordlearn reproduce``, the
            identification and the grid writers run it only when it is named.
        team_of: for an approach that learns for n >= 2 robots, the two-robot approach whose
            rules it extends (``IL-N`` extends ``IL``), so that ``--robots 3 --approach IL``
            finds it; None otherwise.
        team_memory: for an approach that learns for n >= 2 robots, the bytes of one run's
            tables from the map's number of free cells and the number of robots; None for a
            two-robot approach.
    """

    name: str
    build: Callable[[Any], Approach]
    options: str | None = None
    default_options: Any = None
    order: float = 100.0
    color: str = "#17becf"
    cost: Callable[[int], float] = _linear
    memory: Callable[[int], float] = _local_tables
    in_paper: bool = False
    description: str = ""
    extra: bool = False
    team_of: str | None = None
    team_memory: Callable[[int, int], float] | None = None

    @property
    def team(self) -> bool:
        """Whether the approach learns for any number n >= 2 of robots."""
        return self.team_memory is not None

    def make(self, options: Any = None) -> Approach:
        """A fresh learner, with ``options`` or else the defaults."""
        approach = self.build(self.default_options if options is None else options)
        if approach.name != self.name:
            raise ValueError(f"approach {self.name!r} built a learner named {approach.name!r}")
        return approach


_REGISTRY: dict[str, ApproachSpec] = {}


def register(name: str, build: Callable[[Any], Approach], **details: Any) -> ApproachSpec:
    """Register an approach under ``name`` (case-insensitive); the keyword arguments are the
    other fields of :class:`ApproachSpec`.  Registering a name again replaces it."""
    key = name.strip().upper()
    if not key or any(c in key for c in ", "):
        raise ValueError(f"an approach name must be one word without commas, got {name!r}")
    spec = ApproachSpec(key, build, **details)
    _REGISTRY[key] = spec
    return spec


def unregister(name: str) -> None:
    """Remove a registered approach (for tests that register one of their own)."""
    _REGISTRY.pop(name.strip().upper(), None)


def specs() -> tuple[ApproachSpec, ...]:
    """Every registered approach, in table order."""
    return tuple(sorted(_REGISTRY.values(), key=lambda s: (s.order, s.name)))


def approach_names(paper_only: bool = False, extra: bool = False) -> tuple[str, ...]:
    """The registered names in table order (``paper_only``: the paper's five; ``extra``:
    with the approaches beyond the paper, :attr:`ApproachSpec.extra`)."""
    return tuple(
        s.name for s in specs() if (s.in_paper or not paper_only) and (extra or not s.extra)
    )


def get_spec(name: str) -> ApproachSpec:
    """The registered approach called ``name`` (case-insensitive); KeyError names the choices."""
    try:
        return _REGISTRY[name.strip().upper()]
    except KeyError:
        raise KeyError(
            f"unknown approach {name!r}; choose from {', '.join(approach_names(extra=True))}"
        ) from None


def get_approach(name: str, options: Any = None) -> Approach:
    """A fresh learner of the approach ``name``, with ``options`` or its defaults."""
    return get_spec(name).make(options)
