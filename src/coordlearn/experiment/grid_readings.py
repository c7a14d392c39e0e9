"""The readings of a grid: what a sweep varies (:class:`Factor`), the sweep a grid file
describes (:class:`Grid`) and how each combination of values becomes a
:class:`~coordlearn.experiment.readings.Reading`; and back, the ``mode = "list"`` grid file
that runs exactly the readings given (:func:`list_grid_text`).  Grid files are read and
checked by :mod:`coordlearn.experiment.grid_file`.
"""

from __future__ import annotations

import functools
import itertools
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from coordlearn.env.domains import DOMAIN_NAMES, load_domain
from coordlearn.experiment.design import latin_hypercube
from coordlearn.experiment.errors import SweepError
from coordlearn.experiment.readings import MAP_FIELDS, Reading, get_reading
from coordlearn.experiment.run_keys import reading_id
from coordlearn.params import Parameters


@dataclass(frozen=True)
class Factor:
    """One factor of a grid: an open point (``name`` = ``group.field``), the robot cells of
    one domain (``name`` = ``robot_cells.DOMAIN``) or the cells it blocks (``name`` =
    ``blocked_cells.DOMAIN``), with its values (checked and coerced to the field's type; for
    robot cells ``((row, col), (row, col))`` pairs, for blocked cells sorted tuples of
    ``(row, col)``)."""

    key: str
    name: str
    values: tuple[Any, ...]

    @property
    def map_field(self) -> str | None:
        """``robot_cells`` or ``blocked_cells`` for a factor of a map, None for an open point."""
        group = self.name.partition(".")[0]
        return group if group in MAP_FIELDS else None

    @property
    def cells_of(self) -> str | None:
        """The domain whose map this factor changes, or None for an open point."""
        return self.name.partition(".")[2] if self.map_field else None

    def label(self, value: Any) -> str:
        if self.cells_of is not None:
            return f"{self.key}={json.dumps([list(p) for p in value])}"
        return f"{self.key}={value}"


@dataclass(frozen=True)
class Grid:
    """A sweep as a grid file describes it (:func:`coordlearn.experiment.grid_file.load_grid`).

    Attributes:
        path: the grid file (named in error messages).
        domains, approaches: the cells of every reading, in this order.
        runs, episodes, window: the protocol (window = the last episodes averaged).
        seed: the master seed of every cell's runs.
        base: the reading the factors change (``literal`` or ``identified``).
        mode: ``grid`` (every combination), ``oat`` (one factor at a time from the base),
            ``sample`` (a Latin hypercube) or ``list`` (the readings listed).
        size, sample_seed: the sample's size and seed (``sample`` mode only).
        factors: what varies, in the file's order (in ``list`` mode, every value that a
            listed reading sets).
        listed: ``list`` mode's readings, each as (factor index, value index) pairs.
        reuse: other sweeps' output folders whose stored runs this sweep may take instead
            of running them (the same run key: the same code, cell, protocol and seed).
        fixed: departures from the named base that every reading of the grid takes (the
            ``[fixed]`` table: one value per key), so that any reading can be a base.
    """

    path: Path
    domains: tuple[str, ...]
    approaches: tuple[str, ...]
    runs: int
    episodes: int
    window: int
    seed: int = 0
    base: str = "identified"
    mode: str = "grid"
    size: int | None = None
    sample_seed: int | None = None
    factors: tuple[Factor, ...] = ()
    listed: tuple[tuple[tuple[int, int], ...], ...] = ()
    reuse: tuple[Path, ...] = ()
    fixed: tuple[tuple[Factor, Any], ...] = ()

    @functools.cached_property
    def base_reading(self) -> Reading:
        """The reading the factors change: the named base with the ``[fixed]`` values."""
        named = get_reading(self.base)
        if not self.fixed:
            return named
        labels = ",".join(f.label(v) for f, v in self.fixed)
        return with_values(named, list(self.fixed), f"{named.name}+{labels}")

    @property
    def params(self) -> Parameters:
        """Table I's parameters with this grid's protocol."""
        return Parameters().replace(
            runs=self.runs, episodes=self.episodes, averaged_episodes=self.window
        )

    @property
    def combinations(self) -> int:
        """The number of readings that crossing every factor would make."""
        if self.mode == "list":
            return len(self.listed)
        return math.prod(len(f.values) for f in self.factors)

    @property
    def reading_count(self) -> int:
        """How many readings the grid makes (at most, for ``oat``: the base's own values
        add none), from the factors alone, before any reading is built."""
        if self.mode == "sample":
            return self.size or 0
        if self.mode == "oat":
            return 1 + sum(len(f.values) for f in self.factors)
        return self.combinations

    def readings(self) -> list[Reading]:
        """The readings of the sweep: every combination of the factors (``grid``, the last
        factor varying fastest) or the Latin hypercube sample (``sample``)."""
        return list(self._readings)

    @functools.cached_property
    def _readings(self) -> tuple[Reading, ...]:
        # computed once: main() and run_sweep() both ask, and a sample takes a moment to draw
        levels = [len(f.values) for f in self.factors]
        if self.mode == "oat":
            return self._one_at_a_time()
        if self.mode == "list":
            return self._listed()
        if self.mode == "sample":
            assert self.size is not None and self.sample_seed is not None
            design = latin_hypercube(levels, self.size, self.sample_seed)
            combos: list[tuple[int, ...]] = [tuple(int(i) for i in row) for row in design]
        else:
            combos = list(itertools.product(*(range(n) for n in levels)))
        base = self.base_reading
        try:
            out = tuple(self._apply(base, combo) for combo in combos)
        except ValueError as exc:  # a combination that the fields reject together
            raise SweepError(f"{self.path}: factors: {exc}") from None
        return out

    def _one_at_a_time(self) -> tuple[Reading, ...]:
        base = self.base_reading
        out, seen = [base], {reading_id(base)}
        for factor in self.factors:
            for value in factor.values:
                try:
                    reading = with_values(base, [(factor, value)])
                except ValueError as exc:
                    raise SweepError(f"{self.path}: factors.{factor.key}: {exc}") from None
                if reading_id(reading) not in seen:  # the base's own value adds nothing
                    seen.add(reading_id(reading))
                    out.append(reading)
        return tuple(out)

    def _listed(self) -> tuple[Reading, ...]:
        base = self.base_reading
        out: list[Reading] = []
        seen: dict[str, int] = {}
        for k, entry in enumerate(self.listed, start=1):
            pairs = [(self.factors[f], self.factors[f].values[v]) for f, v in entry]
            try:
                reading = with_values(base, pairs)
            except ValueError as exc:
                raise SweepError(f"{self.path}: readings[{k}]: {exc}") from None
            twin = seen.setdefault(reading_id(reading), k)
            if twin != k:
                raise SweepError(
                    f"{self.path}: readings[{k}]: the same reading as readings[{twin}]"
                )
            out.append(reading)
        return tuple(out)

    def _apply(self, base: Reading, combo: tuple[int, ...]) -> Reading:
        return with_values(base, [(f, f.values[i]) for f, i in zip(self.factors, combo)])


def with_values(base: Reading, pairs: list[tuple[Factor, Any]], name: str | None = None) -> Reading:
    """``base`` with the factors' values of ``pairs`` (named by them, or ``name``)."""
    values: dict[str, Any] = {}
    cells = dict(base.robot_cells)
    blocked = dict(base.blocked_cells)
    for factor, value in pairs:
        if factor.map_field == "robot_cells":
            dom = load_domain(factor.cells_of or "")
            if value == tuple(tuple(int(x) for x in dom.coords[s]) for s in dom.starts):
                cells.pop(dom.name, None)  # the map file's own cells: no departure
            else:
                cells[dom.name] = value
        elif factor.map_field == "blocked_cells":
            blocked[factor.cells_of or ""] = value  # () blocks none: the map's own
        else:
            values[factor.name] = value
    if name is None:
        name = ",".join(f.label(v) for f, v in pairs) or base.name
    return base.replace(name=name, robot_cells=cells, blocked_cells=blocked, **values)


def list_grid_text(
    readings: Sequence[Reading],
    *,
    base: str,
    domains: Sequence[str],
    approaches: Sequence[str],
    runs: int,
    episodes: int,
    window: int,
    seed: int,
    comment: str = "",
    reuse: Sequence[str] = (),
) -> str:
    """A ``mode = "list"`` grid file that runs exactly these ``readings``: each one's
    departures from the ``base`` reading as a ``[[readings]]`` table (open points as
    ``group.name``, map changes as ``robot_cells.<DOMAIN>`` and ``blocked_cells.<DOMAIN>``).
    :func:`~coordlearn.experiment.grid_file.load_grid` reads it back to the same readings
    (the same :func:`~coordlearn.experiment.run_keys.reading_id`); ``comment`` opens the file
    and ``reuse`` names other sweeps' folders (relative to the file's) to take stored cells
    from."""
    start = get_reading(base)
    start_fields = start.fields()
    lines = [f"# {line}".rstrip() for line in comment.splitlines()]
    lines += [
        f"domains = {toml_value(list(domains))}",
        f"approaches = {toml_value(list(approaches))}",
        f"runs = {runs}",
        f"episodes = {episodes}",
        f"window = {window}",
        f"seed = {seed}",
        f'base = "{start.name}"',
        'mode = "list"',
    ]
    if reuse:
        lines.append(f"reuse = {toml_value(list(reuse))}")
    for reading in readings:
        lines += ["", "[[readings]]"]
        for key, value in reading.fields().items():
            if key not in MAP_FIELDS and value != start_fields[key]:
                lines.append(f'"{key}" = {toml_value(value)}')
        for name in DOMAIN_NAMES:
            own, theirs = reading.domain(name), start.domain(name)
            pair = [[int(x) for x in own.coords[s]] for s in own.starts]
            if pair != [[int(x) for x in theirs.coords[s]] for s in theirs.starts]:
                lines.append(f'"robot_cells.{name}" = {toml_value(pair)}')
            own_blocked = reading.blocked_cells.get(name, ())
            if own_blocked != start.blocked_cells.get(name, ()):
                lines.append(
                    f'"blocked_cells.{name}" = {toml_value([list(c) for c in own_blocked])}'
                )
    return "\n".join(lines) + "\n"


def toml_value(value: Any) -> str:
    """A value of a reading as TOML: booleans, numbers, strings and lists of them."""
    # the few TOML values a reading holds: booleans, numbers, strings and lists of them
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string: JSON's escapes are TOML's
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")


__all__ = ["Factor", "Grid", "list_grid_text", "toml_value", "with_values"]
