"""Sweeps over readings: the engine of ``coordlearn sweep`` (the multiverse).

The paper leaves many rules open (:mod:`coordlearn.open_points`), and the two readings that
travel through the reproduction are two points among many defensible ones.  A *multiverse
analysis* (Steegen, Tuerlinckx, Gelman & Vanpaemel 2016, "Increasing transparency through a
multiverse analysis", *Perspectives on Psychological Science* 11(5)) runs every defensible
combination of such decisions and reports all of them; a *specification curve* (Simonsohn,
Simmons & Nelson 2020, "Specification curve analysis", *Nature Human Behaviour* 4) sorts the
results to show how much the conclusion depends on them.  This module computes the universes:
one table row per (reading, domain, approach) cell, each at the paper's protocol or a smaller
one.

**The grid file** (TOML, :func:`load_grid`) names the domains, the approaches, the protocol
(``runs``, ``episodes``, ``window``, ``seed``), the base reading (``literal`` or
``identified``) and a ``[factors]`` table: open point (plain or grouped name, as
:func:`~coordlearn.experiment.readings.resolve` takes it) -> list of values, or
``robot_cells.<DOMAIN>`` -> list of (row, col) pairs, or ``blocked_cells.<DOMAIN>`` -> list
of lists of (row, col) cells to block (``[]``: none, the map file's own).  ``mode = "grid"``
crosses the factors; ``mode = "oat"`` changes one factor at a time from the base (the base reading
itself first, then each other value of each factor: a one-at-a-time screen); ``mode =
"sample"`` draws ``size`` readings as a Latin hypercube over the factors'
value lists (each factor's levels balanced; among a few such draws the one whose readings
lie farthest apart, the maximin criterion of Morris & Mitchell 1995), seeded with
``sample_seed``; ``mode = "list"`` runs the readings listed under ``[[readings]]``, each a
table of departures from the base with the same keys as ``[factors]`` and one value each (a
re-run of chosen readings: the best ones under a second seed, the plausible set on every
cell).  A factor given as the string ``"values"`` takes the open point's declared
defensible values.  Every mistake in the file is one :class:`SweepError` naming the file,
the key and the problem.

**Runs are stored once and shared.**  Every run goes to ``runs.csv`` under a *run key*, a hash
of exactly what determines its numbers (:func:`run_key`): the code (a hash of the package's
sources, :func:`code_version`), the approach, the domain as the reading uses it (map and
robot cells), the protocol and seed, the dynamics except the Step metric (which only reads
the stored ``steps_max`` / ``steps_mean``), and only the option group that the approach
reads (IDL's options for IDL, none for IL and JSAL).  So readings that differ only in IDL's
options share their IL and JSAL runs, a reading that differs only in ``metric.step_metric``
shares all of them, an interrupted sweep resumes, and an extended grid runs only what is
new.  A grid's ``reuse`` key names other sweeps' folders whose stored cells it takes instead
of running them (the one-at-a-time screens' IL and JSAL cells for their tables on every
cell).
A reading is named by :func:`reading_id`, a hash of its fields.

**Independent degrees.**  The cells of IDL and CL also keep their mean independent degree
per robot and cell in ``degrees.csv`` (by run key; ``summary.csv`` names each cell's run
key), and :func:`cell_degrees` gives them per cell of the grid: Fig. 7's claims are judged
on them across readings.

**Outputs are deterministic.**  Runs are stored cell by cell (atomically, at most every few
seconds and whenever the sweep stops, even by an interruption), ``runs.csv`` is kept in the
grid's order, and ``summary.csv`` is always computed from the stored (rounded) rows; so the
files are byte-identical whether the sweep ran in one go or was resumed, on one process, on
``jobs`` worker processes (joblib) or on a Dask cluster.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import functools
import hashlib
import itertools
import json
import math
import os
import sys
import time
import tomllib
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from tqdm import tqdm

import coordlearn
from coordlearn.env.domains import DOMAIN_NAMES, Domain, load_domain
from coordlearn.env.dynamics import DynamicsConfig
from coordlearn.experiment.metrics import summarise_frame
from coordlearn.experiment.protocol import SUMMARY_COLUMNS, RunSummary, Task, execute, make_tasks
from coordlearn.experiment.readings import (
    LITERAL,
    MAP_FIELDS,
    READINGS,
    Reading,
    get_reading,
    option_groups,
    resolve,
)
from coordlearn.experiment.reporting import check_writable, run_row, write_csv_atomic
from coordlearn.learners import get_spec
from coordlearn.open_points import OpenPoint
from coordlearn.params import Parameters

#: The keys a grid file may have.
GRID_KEYS = (
    "domains",
    "approaches",
    "runs",
    "episodes",
    "seed",
    "base",
    "mode",
    "size",
    "sample_seed",
    "window",
    "factors",
    "readings",
    "reuse",
)
MODES = ("grid", "sample", "oat", "list")

#: The columns of ``runs.csv``: one row per run; ``run_key`` names the runs of one cell (all
#: the runs of a key are stored together), ``reading_id`` the first reading that needed them.
RUN_COLUMNS = (
    "run_key",
    "reading_id",
    "domain",
    "approach",
    "run",
    "seed",
    "reward",
    "collision_fraction",
    "steps_max",
    "steps_mean",
    "arrived_fraction",
    "states",
    "actions",
    "q_values",
)
_TEXT_COLUMNS = ("run_key", "reading_id", "domain", "approach")
_INT_COLUMNS = ("run", "seed")

#: Setting this environment variable pins the code version of :func:`code_version`: for a
#: change known to leave every number as it was (a comment), so that stored runs stay valid,
#: and for tests that must not depend on other files being edited meanwhile.
CODE_VERSION_ENV = "COORDLEARN_SWEEP_CODE_VERSION"

# How often finished cells are written to runs.csv while a sweep goes on: rewriting the whole
# file after every cell would cost more than the runs in a large sweep of short cells.  An
# interruption (an exception, Ctrl-C) still writes every finished cell.
_FLUSH_SECONDS = 5.0
# Latin hypercube draws compared by the maximin criterion (only for samples up to this size:
# the criterion compares every pair of readings).
_LHS_CANDIDATES = 16
_LHS_MAXIMIN_SIZE = 1_000


class SweepError(ValueError):
    """A bad grid file or sweep argument; the message is one line naming the file and key."""


# ----------------------------------------------------------------------------------- grid file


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
    """A sweep as a grid file describes it (:func:`load_grid`).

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
        base = get_reading(self.base)
        try:
            out = tuple(self._apply(base, combo) for combo in combos)
        except ValueError as exc:  # a combination that the fields reject together
            raise SweepError(f"{self.path}: factors: {exc}") from None
        return out

    def _one_at_a_time(self) -> tuple[Reading, ...]:
        base = get_reading(self.base)
        out, seen = [base], {reading_id(base)}
        for factor in self.factors:
            for value in factor.values:
                try:
                    reading = self._set(base, [(factor, value)])
                except ValueError as exc:
                    raise SweepError(f"{self.path}: factors.{factor.key}: {exc}") from None
                if reading_id(reading) not in seen:  # the base's own value adds nothing
                    seen.add(reading_id(reading))
                    out.append(reading)
        return tuple(out)

    def _listed(self) -> tuple[Reading, ...]:
        base = get_reading(self.base)
        out: list[Reading] = []
        seen: dict[str, int] = {}
        for k, entry in enumerate(self.listed, start=1):
            pairs = [(self.factors[f], self.factors[f].values[v]) for f, v in entry]
            try:
                reading = self._set(base, pairs)
            except ValueError as exc:
                raise SweepError(f"{self.path}: readings[{k}]: {exc}") from None
            twin = seen.setdefault(reading_id(reading), k)
            if twin != k:
                raise SweepError(
                    f"{self.path}: readings[{k}]: the same reading as readings[{twin}]"
                )
            out.append(reading)
        return tuple(out)

    def _set(self, base: Reading, pairs: list[tuple[Factor, Any]]) -> Reading:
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
        name = ",".join(f.label(v) for f, v in pairs) or base.name
        return base.replace(name=name, robot_cells=cells, blocked_cells=blocked, **values)

    def _apply(self, base: Reading, combo: tuple[int, ...]) -> Reading:
        return self._set(base, [(f, f.values[i]) for f, i in zip(self.factors, combo)])


def load_grid(path: str | Path) -> Grid:
    """Read and check a grid file (TOML; see the module's docstring for its keys).

    Raises:
        SweepError: one line naming the file, the key and the problem.
    """
    p = Path(path)
    try:
        raw = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SweepError(f"{p}: no such grid file") from None
    except OSError as exc:
        raise SweepError(f"{p}: cannot read the grid file: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise SweepError(f"{p}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"{p}: not valid TOML: {exc}") from None
    return _GridReader(p, raw).grid()


class _GridReader:
    """Checks the keys of one parsed grid file; every problem is one SweepError."""

    def __init__(self, path: Path, raw: dict[str, Any]) -> None:
        self.path, self.raw = path, raw

    def fail(self, key: str, problem: str) -> SweepError:
        return SweepError(f"{self.path}: {key}: {problem}")

    def grid(self) -> Grid:
        unknown = [k for k in self.raw if k not in GRID_KEYS]
        if unknown:
            raise self.fail(unknown[0], f"unknown key; the keys are {', '.join(GRID_KEYS)}")
        for key in ("domains", "approaches", "runs", "episodes"):
            if key not in self.raw:
                raise self.fail(key, "missing; a grid needs domains, approaches, runs, episodes")
        domains = self.names("domains", lambda n: self.domain_name("domains", n))
        approaches = self.names("approaches", self.approach_name)
        runs = self.integer("runs", 2, "at least 2 (for a confidence interval)")
        episodes = self.integer("episodes", 2, "at least 2")
        # The paper averages the last 2,000 of 10,000 episodes: the last fifth, at most 2,000.
        window = self.integer("window", 1, "at least 1", default=min(2_000, episodes // 5))
        if window >= episodes:
            raise self.fail("window", f"must be below episodes ({episodes}), got {window}")
        seed = self.integer("seed", 0, "a whole number >= 0", default=0)
        base = self.choice("base", tuple(READINGS), "identified")
        mode = self.choice("mode", MODES, "grid")
        size = sample_seed = None
        if mode == "sample":
            for key in ("size", "sample_seed"):
                if key not in self.raw:
                    raise self.fail(key, 'missing (mode = "sample" needs size and sample_seed)')
            size = self.integer("size", 1, "at least 1")
            sample_seed = self.integer("sample_seed", 0, "a whole number >= 0")
        else:
            for key in ("size", "sample_seed"):
                if key in self.raw:
                    raise self.fail(key, 'only with mode = "sample"')
        listed: tuple[tuple[tuple[int, int], ...], ...] = ()
        if mode == "list":
            if "factors" in self.raw:
                raise self.fail("factors", 'not with mode = "list" (list the readings instead)')
            factors, listed = self.listed(get_reading(base), domains)
        else:
            if "readings" in self.raw:
                raise self.fail("readings", 'only with mode = "list"')
            factors = self.factors(get_reading(base), domains)
        grid = Grid(
            path=self.path,
            domains=domains,
            approaches=approaches,
            runs=runs,
            episodes=episodes,
            window=window,
            seed=seed,
            base=base,
            mode=mode,
            size=size,
            sample_seed=sample_seed,
            factors=factors,
            listed=listed,
            reuse=self.reuse(),
        )
        if size is not None and size > grid.combinations:
            raise self.fail(
                "size",
                f"{size} is more than the {grid.combinations} readings the factors make; "
                'use mode = "grid"',
            )
        grid.readings()  # combinations that the fields reject together fail here, not later
        return grid

    def names(self, key: str, check: Any) -> tuple[str, ...]:
        value = self.raw[key]
        if not isinstance(value, list) or not value:
            raise self.fail(key, "must be a non-empty list of names")
        out = [check(v) for v in value]
        repeated = sorted({n for n in out if out.count(n) > 1})
        if repeated:
            raise self.fail(key, f"{repeated[0]} is listed twice")
        return tuple(out)

    def domain_name(self, key: str, name: Any) -> str:
        upper = name.strip().upper() if isinstance(name, str) else None
        if upper not in DOMAIN_NAMES:
            raise self.fail(key, f"unknown domain {name!r}; choose from {', '.join(DOMAIN_NAMES)}")
        return upper

    def approach_name(self, name: Any) -> str:
        if not isinstance(name, str):
            raise self.fail("approaches", f"{name!r} is not a name")
        try:
            return get_spec(name).name
        except KeyError as exc:
            raise self.fail("approaches", str(exc.args[0])) from None

    def integer(self, key: str, minimum: int, words: str, default: int | None = None) -> int:
        if key not in self.raw and default is not None:
            return default
        value = self.raw[key]
        if not isinstance(value, int) or isinstance(value, bool) or value < minimum:
            raise self.fail(key, f"must be {words}, got {value!r}")
        return value

    def choice(self, key: str, choices: tuple[str, ...], default: str) -> str:
        value = self.raw.get(key, default)
        if value not in choices:
            raise self.fail(key, f"must be one of {', '.join(choices)}, got {value!r}")
        return str(value)

    def factors(
        self,
        base: Reading,
        domains: tuple[str, ...],
        table: Mapping[str, Any] | None = None,
        where: str = "factors",
    ) -> tuple[Factor, ...]:
        if table is None:
            table = self.raw.get("factors", {})
            if not isinstance(table, dict):
                raise self.fail("factors", "must be a table: [factors] with open point = [values]")
        prefix = where
        out: list[Factor] = []
        for key, values in _flatten(table):
            where = f"{prefix}.{key}"
            group, _, rest = key.partition(".")
            if key in MAP_FIELDS:
                raise self.fail(
                    where, f"name the domain: {key}.<DOMAIN>, e.g. {key}.{_MAP_EXAMPLE[key]}"
                )
            if group == "robot_cells":
                factor = self.cells_factor(where, key, rest, values, domains)
            elif group == "blocked_cells":
                factor = self.blocked_factor(where, key, rest, values, domains, base)
            else:
                factor = self.point_factor(where, key, values, base)
            twin = next((f for f in out if f.name == factor.name), None)
            if twin is not None:
                raise self.fail(where, f"the same open point as {prefix}.{twin.key}")
            out.append(factor)
        return tuple(out)

    def reuse(self) -> tuple[Path, ...]:
        """``reuse``: folders (relative to the grid file's) of other sweeps to take runs from.
        Reuse only saves time, so a folder that does not exist (yet) is passed over and its
        cells run here; a path that is not a folder is an error."""
        value = self.raw.get("reuse", [])
        if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
            raise self.fail("reuse", "must be a list of folder names (other sweeps' --out)")
        out = []
        for v in value:
            folder = (self.path.parent / v).resolve()
            if folder.exists() and not folder.is_dir():
                raise self.fail("reuse", f"{v}: not a folder (relative to {self.path.parent})")
            out.append(folder)
        return tuple(out)

    def listed(
        self, base: Reading, domains: tuple[str, ...]
    ) -> tuple[tuple[Factor, ...], tuple[tuple[tuple[int, int], ...], ...]]:
        """``list`` mode: the factors are every value that some listed reading sets (checked
        like ``[factors]``), and each reading is the (factor, value) index pairs it sets."""
        entries = self.raw.get("readings")
        if not isinstance(entries, list) or not entries:
            raise self.fail("readings", 'missing or empty; mode = "list" needs [[readings]] tables')
        # Each key's values in the order of first use; compared as JSON, so that TOML's
        # true and 1 (equal in Python) stay apart and the field's type check sees both.
        keys: dict[str, list[Any]] = {}
        spelled: dict[str, list[str]] = {}
        flat: list[list[tuple[str, str]]] = []
        for k, entry in enumerate(entries, start=1):
            if not isinstance(entry, dict):
                raise self.fail(f"readings[{k}]", "must be a table of open point = value")
            pairs: list[tuple[str, str]] = []
            for raw_key, value in _flatten(entry):
                key = _canonical(raw_key)
                if any(key == seen for seen, _ in pairs):
                    raise self.fail(f"readings[{k}]", f"{raw_key} is set twice")
                text = json.dumps(value)
                if text not in spelled.setdefault(key, []):
                    spelled[key].append(text)
                    keys.setdefault(key, []).append(value)
                pairs.append((key, text))
            flat.append(pairs)
        factors = self.factors(base, domains, table=keys, where="readings")
        index = {f.key: i for i, f in enumerate(factors)}
        listed = tuple(
            tuple((index[key], spelled[key].index(text)) for key, text in pairs) for pairs in flat
        )
        return factors, listed

    def point_factor(self, where: str, key: str, values: Any, base: Reading) -> Factor:
        try:
            op = resolve(key)
        except KeyError as exc:
            raise self.fail(where, str(exc.args[0])) from None
        if values == "values":  # the declared defensible values
            values = list(op.values)
        if not isinstance(values, list) or not values:
            raise self.fail(where, 'must be a non-empty list of values (or "values")')
        kind = _field_kind(op)
        name = f"{op.group}.{op.name}"
        out = []
        for v in values:
            if not _is_kind(v, kind):
                raise self.fail(where, f"{v!r} is not a {_KIND_WORDS[kind]}")
            try:
                reading = base.replace(**{name: v})  # the field's own checks
            except ValueError as exc:
                raise self.fail(where, f"{v!r} is rejected: {exc}") from None
            out.append(_value(reading, op))
        self.distinct(where, out)
        return Factor(key, name, tuple(out))

    def cells_factor(
        self, where: str, key: str, domain: str, values: Any, domains: tuple[str, ...]
    ) -> Factor:
        name = self.domain_name(where, domain)
        if name not in domains:
            raise self.fail(where, f"{name} is not among the grid's domains")
        if not isinstance(values, list) or not values:
            raise self.fail(where, "must be a non-empty list of [[row, col], [row, col]] pairs")
        dom = load_domain(name)
        out = []
        for v in values:
            pair = _cell_pair(v)
            if pair is None:
                raise self.fail(where, f"{v!r} is not a pair [[row, col], [row, col]]")
            for cell in pair:
                try:
                    dom.cell(*cell)
                except ValueError as exc:
                    raise self.fail(where, str(exc)) from None
            if pair[0] == pair[1]:
                raise self.fail(where, f"{v!r} puts both robots on the same cell")
            out.append(pair)
        self.distinct(where, out)
        return Factor(key, f"robot_cells.{name}", tuple(out))

    def blocked_factor(
        self,
        where: str,
        key: str,
        domain: str,
        values: Any,
        domains: tuple[str, ...],
        base: Reading,
    ) -> Factor:
        name = self.domain_name(where, domain)
        if name not in domains:
            raise self.fail(where, f"{name} is not among the grid's domains")
        if not isinstance(values, list) or not values:
            raise self.fail(
                where, "must be a non-empty list of cell lists, e.g. [[], [[2, 0]]] ([] = none)"
            )
        out = []
        for v in values:
            cells = [_cell(c) for c in v] if isinstance(v, list) else [None]
            if any(c is None for c in cells):
                raise self.fail(where, f"{v!r} is not a list of [row, col] cells")
            try:
                reading = base.replace(blocked_cells={name: cells})  # the map's own checks
            except ValueError as exc:
                raise self.fail(where, f"{v!r} is rejected: {exc}") from None
            out.append(reading.blocked_cells.get(name, ()))
        self.distinct(where, out)
        return Factor(key, f"blocked_cells.{name}", tuple(out))

    def distinct(self, where: str, values: list[Any]) -> None:
        for i, v in enumerate(values):
            if v in values[:i]:
                raise self.fail(where, f"{v!r} is listed twice")


def _flatten(table: Mapping[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    # An unquoted dotted key (idl.decay = [...]) makes a nested table in TOML; read it as the
    # quoted key ("idl.decay" = [...]) that it was meant to be.
    for key, value in table.items():
        if isinstance(value, dict):
            yield from _flatten(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


_KIND_WORDS = {
    "bool": "boolean (true or false)",
    "int": "whole number",
    "float": "number",
    "str": "string",
}


def _canonical(key: str) -> str:
    # one spelling per factor in list mode: group.name, robot_cells.<DOMAIN in capitals>
    group, _, rest = key.partition(".")
    if group in MAP_FIELDS:
        return f"{group}.{rest.strip().upper()}" if rest else key
    try:
        op = resolve(key)
    except KeyError:
        return key  # reported by the factor's own checks
    return f"{op.group}.{op.name}"


def _field_kind(op: OpenPoint) -> str:
    owner = type(LITERAL.options(op.group)) if op.group in option_groups() else DynamicsConfig
    kind = {f.name: f.type for f in dataclasses.fields(owner)}[op.name]
    kind = kind if isinstance(kind, str) else getattr(kind, "__name__", str(kind))
    return kind if kind in _KIND_WORDS else "str"


def _is_kind(value: Any, kind: str) -> bool:
    # TOML has its own types: only a TOML boolean is a boolean, only an integer a whole number
    if kind == "bool":
        return isinstance(value, bool)
    if isinstance(value, bool):
        return False
    if kind == "int":
        return isinstance(value, int)
    if kind == "float":
        return isinstance(value, (int, float)) and math.isfinite(value)
    return isinstance(value, str)


def _value(reading: Reading, op: OpenPoint) -> Any:
    # the value as the reading holds it (coerced to the field's type)
    for point, value in reading.settings():
        if (point.group, point.name) == (op.group, op.name):
            return value
    raise KeyError(op.name)  # pragma: no cover - resolve() found it among the settings


#: The example domain named when a map factor lacks one.
_MAP_EXAMPLE = {"robot_cells": "SUNY", "blocked_cells": "MIT"}


def _cell(v: Any) -> tuple[int, int] | None:
    # one [row, col] cell of a grid file: two TOML integers
    ok = isinstance(v, list) and len(v) == 2
    ok = ok and all(isinstance(x, int) and not isinstance(x, bool) for x in v)
    return (int(v[0]), int(v[1])) if ok else None


def _cell_pair(value: Any) -> tuple[tuple[int, int], tuple[int, int]] | None:
    if not isinstance(value, list) or len(value) != 2:
        return None
    a, b = _cell(value[0]), _cell(value[1])
    return (a, b) if a is not None and b is not None else None


# -------------------------------------------------------------------------- the sample design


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
    :func:`load_grid` reads it back to the same readings (the same :func:`reading_id`);
    ``comment`` opens the file and ``reuse`` names other sweeps' folders (relative to the
    file's) to take stored cells from."""
    start = get_reading(base)
    start_fields = start.fields()
    lines = [f"# {line}".rstrip() for line in comment.splitlines()]
    lines += [
        f"domains = {_toml(list(domains))}",
        f"approaches = {_toml(list(approaches))}",
        f"runs = {runs}",
        f"episodes = {episodes}",
        f"window = {window}",
        f"seed = {seed}",
        f'base = "{start.name}"',
        'mode = "list"',
    ]
    if reuse:
        lines.append(f"reuse = {_toml(list(reuse))}")
    for reading in readings:
        lines += ["", "[[readings]]"]
        for key, value in reading.fields().items():
            if key not in MAP_FIELDS and value != start_fields[key]:
                lines.append(f'"{key}" = {_toml(value)}')
        for name in DOMAIN_NAMES:
            own, theirs = reading.domain(name), start.domain(name)
            pair = [[int(x) for x in own.coords[s]] for s in own.starts]
            if pair != [[int(x) for x in theirs.coords[s]] for s in theirs.starts]:
                lines.append(f'"robot_cells.{name}" = {_toml(pair)}')
            own_blocked = reading.blocked_cells.get(name, ())
            if own_blocked != start.blocked_cells.get(name, ()):
                lines.append(f'"blocked_cells.{name}" = {_toml([list(c) for c in own_blocked])}')
    return "\n".join(lines) + "\n"


def _toml(value: Any) -> str:
    # the few TOML values a reading holds: booleans, numbers, strings and lists of them
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string: JSON's escapes are TOML's
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")


def latin_hypercube(levels: Sequence[int], size: int, seed: int) -> np.ndarray:
    """A ``(size, len(levels))`` array of level indices: a Latin hypercube over factors with
    ``levels[j]`` values each, with distinct rows.

    Each column holds every level ``size // levels[j]`` or one more times (which levels get
    the extra one is drawn), in a random order.  Among :data:`_LHS_CANDIDATES` such draws
    (for up to 1,000 rows) the one whose closest two rows differ in the most factors is
    kept (maximin, Morris & Mitchell 1995), then repeated rows are made distinct by swapping
    levels between rows within a column, which keeps every column's balance.  Everything is
    drawn from ``numpy.random.default_rng(seed)``.
    """
    if size < 1:
        raise ValueError(f"a sample has at least one reading, got size {size}")
    if size > math.prod(levels):
        raise ValueError(f"{size} distinct rows cannot be drawn from {math.prod(levels)}")
    rng = np.random.default_rng(seed)
    best: np.ndarray | None = None
    best_score: tuple[float, int] | None = None
    for _ in range(_LHS_CANDIDATES if size <= _LHS_MAXIMIN_SIZE else 1):
        design = np.empty((size, len(levels)), dtype=np.int64)
        for j, n in enumerate(levels):
            column = np.tile(rng.permutation(n), -(-size // n))[:size]
            design[:, j] = rng.permutation(column)
        score = _maximin(design)
        if best_score is None or score > best_score:
            best, best_score = design, score
    assert best is not None
    return _distinct_rows(best, rng)


def _maximin(design: np.ndarray) -> tuple[float, int]:
    # (the smallest Hamming distance between two rows, minus how many pairs are that close)
    n = design.shape[0]
    if n < 2:
        return (math.inf, 0)
    dist = np.zeros((n, n), dtype=np.int64)
    for j in range(design.shape[1]):
        dist += design[:, j, None] != design[None, :, j]
    upper = dist[np.triu_indices(n, k=1)]
    low = int(upper.min())
    return (float(low), -int((upper == low).sum()))


def _distinct_rows(design: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    rows = design.copy()
    n, k = rows.shape

    def distinct(a: np.ndarray) -> int:
        return len({tuple(r) for r in a.tolist()})

    have = distinct(rows)
    for _ in range(200 * n * max(k, 1)):
        if have == n:
            return rows
        i, j, c = int(rng.integers(n)), int(rng.integers(n)), int(rng.integers(k))
        trial = rows.copy()
        trial[i, c], trial[j, c] = rows[j, c], rows[i, c]
        got = distinct(trial)
        if got > have:
            rows, have = trial, got
    if have == n:
        return rows
    raise ValueError(f"could not draw {n} distinct readings; choose a smaller size")


# ------------------------------------------------------------------------------ ids and keys


def reading_id(reading: Reading) -> str:
    """A short stable name of a reading: 12 hex digits of the SHA-256 of the fields where it
    departs from the literal reading (sorted JSON; the reading's name is not part of it).

    Only the departures count, so that a new open point, declared later with the literal
    reading's value as its default, leaves every earlier reading's id (and run) as it was.
    """
    blob = json.dumps(_departures(reading.fields(), LITERAL.fields()), sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:12]


def _departures(values: dict[str, Any], literal: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in values.items() if k not in literal or v != literal[k]}


#: The modules whose code determines a run's numbers (the rest only moves or shows them).
NUMBER_MODULES = (
    "env",
    "learners",
    "experiment/protocol.py",
    "experiment/metrics.py",
    "experiment/readings.py",
    "params.py",
    "compiled.py",
)


def code_version() -> str:
    """A hash (16 hex digits) of the code that determines a run's numbers, computed once per
    process; or the value of ``$COORDLEARN_SWEEP_CODE_VERSION`` (:data:`CODE_VERSION_ENV`).

    It hashes the syntax trees of :data:`NUMBER_MODULES` without their docstrings, so that a
    comment, a docstring or a reformatting keeps the stored runs, while any change to the
    code itself makes them stale.
    """
    return os.environ.get(CODE_VERSION_ENV) or _source_digest()


@functools.cache
def _source_digest() -> str:
    root = Path(coordlearn.__file__).resolve().parent
    files: list[Path] = []
    for name in NUMBER_MODULES:
        path = root / name
        files += sorted(path.rglob("*.py")) if path.is_dir() else [path]
    digest = hashlib.sha256()
    for path in files:
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            body = getattr(node, "body", None)
            if (
                isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef))
                and body
                and isinstance(body[0], ast.Expr)
                and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)
            ):
                node.body = body[1:] or [ast.Pass()]
        digest.update(path.relative_to(root).as_posix().encode() + b"\0")
        digest.update(ast.dump(tree, include_attributes=False).encode() + b"\0")
    return digest.hexdigest()[:16]


#: The file of a complete sweep's folder that names the code version of its runs (the one
#: from which :mod:`coordlearn.experiment.carry` carries them after a code change).
CODE_VERSION_FILE = "code_version.csv"


def write_code_version(folder: Path, version: str | None = None) -> None:
    """Write ``code_version.csv`` (one column, one row: the current code version)."""
    frame = pd.DataFrame({"code_version": [code_version() if version is None else version]})
    write_csv_atomic(frame, folder / CODE_VERSION_FILE)


def stored_code_version(folder: Path) -> str | None:
    """The code version named by ``folder/code_version.csv``, or None if there is none."""
    path = folder / CODE_VERSION_FILE
    if not path.is_file():
        return None
    try:
        frame = pd.read_csv(path, dtype=str, keep_default_na=False)
        return str(frame["code_version"].iloc[0])
    except (KeyError, IndexError, ValueError, pd.errors.EmptyDataError):
        raise SweepError(f"{path}: not a sweep's code version file") from None


def _domain_digest(domain: Domain) -> str:
    # the map as the run sees it (cells, moves, robot cells, goals): a map file edited since
    # the runs were stored gives other keys, and equal robot cells give equal keys however
    # the reading spells them
    digest = hashlib.sha256(domain.name.encode())
    for part in (domain.coords, domain.moves, np.array(domain.starts), np.array(domain.goals)):
        arr = np.ascontiguousarray(part, dtype=np.int64)
        digest.update(repr(arr.shape).encode())
        digest.update(arr.tobytes())
    return digest.hexdigest()[:16]


def run_key(
    reading: Reading,
    domain: str,
    approach: str,
    params: Parameters,
    seed: int,
    code: str | None = None,
) -> str:
    """The key of the runs of one cell: a hash of what determines their numbers.

    That is the code (:func:`code_version`, or ``code``: another version's keys, for
    :mod:`coordlearn.experiment.carry`), the approach, the domain as ``reading`` uses it
    (its map and robot cells), the master seed, the protocol (``params``: runs, episodes,
    window, ...), every dynamics field except ``step_metric`` (both Step metrics are stored),
    and the options of the one option group the approach reads (none for IL and JSAL).
    """
    spec = get_spec(approach)
    # only what departs from the defaults, so that a new open point (defaulting to the old
    # behaviour) keeps every stored run
    dynamics = _departures(asdict(reading.dynamics), asdict(DynamicsConfig()))
    dynamics.pop("step_metric", None)
    dom = reading.domain(domain)
    blob = {
        "code": code_version() if code is None else code,
        "approach": spec.name,
        "domain": dom.name,
        "map": _domain_digest(dom),
        "seed": int(seed),
        "runs": params.runs,
        "episodes": params.episodes,
        "window": params.averaged_episodes,
        "parameters": asdict(params),
        "dynamics": dynamics,
        "options": None
        if spec.options is None
        else [
            spec.options,
            _departures(asdict(reading.options(spec.options)), asdict(spec.default_options)),
        ],
    }
    text = json.dumps(blob, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


# ------------------------------------------------------------------------------- the runs store


class _RunStore:
    """``runs.csv``: the stored runs, what is complete, and atomic rewrites in grid order."""

    def __init__(self, path: Path, order: Sequence[str], runs: int) -> None:
        self.path = path
        self.rank = {key: i for i, key in enumerate(order)}
        self.frame = _read_runs(path)
        # A key whose rows do not make a whole cell (a hand-edited file) is run again.
        counts = self.frame.groupby("run_key", sort=False)["run"].nunique()
        mine = [k for k in counts.index if k in self.rank]
        broken = {k for k in mine if counts[k] != runs}
        if broken:
            self.frame = self.frame[~self.frame["run_key"].isin(broken)]
        self.complete = {k for k in mine if k not in broken}
        self.new: list[pd.DataFrame] = []
        self.dirty = bool(broken)

    def add(self, rows: pd.DataFrame) -> None:
        self.new.append(rows)
        self.complete.add(str(rows["run_key"].iloc[0]))
        self.dirty = True

    def drop(self, keys: Iterator[str] | Sequence[str]) -> None:
        """Forget stored cells that must run again (their degrees were not kept)."""
        gone = set(keys)
        self.frame = self.frame[~self.frame["run_key"].isin(gone)]
        self.complete -= gone
        self.dirty = True

    def flush(self) -> None:
        """Write every stored row, the grid's cells first in the grid's order, then runs of
        other grids in their stored order; nothing if nothing changed."""
        if not self.dirty:
            return
        frame = pd.concat([self.frame, *self.new], ignore_index=True)
        first = {k: i for i, k in enumerate(dict.fromkeys(frame["run_key"]))}
        rank = frame["run_key"].map(lambda k: self.rank.get(k, len(self.rank) + first[k]))
        frame = frame.assign(_rank=rank).sort_values(["_rank", "run"], kind="mergesort")
        self.frame = frame.drop(columns="_rank").reset_index(drop=True)
        self.new = []
        write_csv_atomic(self.frame, self.path)
        self.dirty = False


#: The columns of ``degrees.csv``: per run key of an approach with options of its own (IDL,
#: CL), its mean independent degree per robot and cell over the runs (Fig. 7; for CL, 1 - the
#: share of runs in which the cell was coordinated).  An approach that reports none stores
#: one row with ``robot`` 0, so that its key still counts as complete.
DEGREE_COLUMNS = ("run_key", "robot", "cell", "independent_degree")


def _read_degrees(path: Path) -> pd.DataFrame:
    # the run keys as text (a key of digits only is not a number), an empty degree as NaN
    return pd.read_csv(path, dtype={"run_key": str}, keep_default_na=False, na_values=[""])


class _DegreeStore:
    """``degrees.csv``: the independent degrees of the stored cells, in the runs' order."""

    def __init__(self, path: Path, order: Sequence[str]) -> None:
        self.path = path
        self.rank = {key: i for i, key in enumerate(order)}
        if path.exists():
            self.frame = _read_degrees(path)
            if tuple(self.frame.columns) != DEGREE_COLUMNS:
                raise SweepError(f"{path}: not a sweep's degrees file; choose another --out")
        else:
            self.frame = pd.DataFrame(
                {c: pd.Series(dtype=str if c == "run_key" else float) for c in DEGREE_COLUMNS}
            )
        self.keys = set(self.frame["run_key"])
        self.new: list[pd.DataFrame] = []

    def adopt(self, key: str, rows: pd.DataFrame) -> None:
        """Take a cell's stored degrees from another sweep's file."""
        self.new.append(rows)
        self.keys.add(key)

    def add(self, key: str, results: list[RunSummary]) -> None:
        self.new.append(_degree_rows(key, results))
        self.keys.add(key)

    def flush(self) -> None:
        if not self.new:
            return
        frame = pd.concat([self.frame, *self.new], ignore_index=True)
        first = {k: i for i, k in enumerate(dict.fromkeys(frame["run_key"]))}
        rank = frame["run_key"].map(lambda k: self.rank.get(k, len(self.rank) + first[k]))
        frame = frame.assign(_rank=rank).sort_values(["_rank", "robot", "cell"], kind="mergesort")
        self.frame = frame.drop(columns="_rank").reset_index(drop=True)
        self.new = []
        write_csv_atomic(self.frame, self.path)


def _degree_rows(key: str, results: list[RunSummary]) -> pd.DataFrame:
    """A cell's rows of ``degrees.csv``: the mean independent degree over its runs."""
    xs = [r.independent_degree for r in results if r.independent_degree is not None]
    if not xs:
        return pd.DataFrame(
            {"run_key": [key], "robot": [0], "cell": [-1], "independent_degree": [np.nan]}
        )
    xi = np.mean(xs, axis=0)
    robot = np.repeat([1, 2], xi.shape[1])
    cell = np.tile(np.arange(xi.shape[1]), 2)
    return pd.DataFrame(
        {"run_key": key, "robot": robot, "cell": cell, "independent_degree": xi.reshape(-1)}
    )


def _adopt(
    other: Path,
    store: _RunStore,
    degrees: _DegreeStore,
    first: Mapping[str, tuple[int, str, str]],
    ids: Sequence[str],
    runs: int,
) -> None:
    """Take from another sweep's folder the whole cells that this sweep needs and lacks (with
    their degrees, for IDL and CL), as if they had run here: the rows name this grid's first
    reading of the cell, so the files are the same bytes as without reuse."""
    if not (other / "runs.csv").exists():
        return
    theirs = _read_runs(other / "runs.csv")
    wanted = theirs["run_key"].isin([k for k in first if k not in store.complete])
    theirs = theirs[wanted]
    their_degrees = pd.DataFrame(columns=list(DEGREE_COLUMNS))
    if (other / "degrees.csv").exists():
        their_degrees = _read_degrees(other / "degrees.csv")
    with_degrees = set(their_degrees["run_key"])
    for key, rows in theirs.groupby("run_key", sort=False):
        key = str(key)
        if rows["run"].nunique() != runs or len(rows) != runs:
            continue
        ri, _, approach = first[key]
        if _has_degrees(approach):
            if key not in with_degrees:
                continue
            if key not in degrees.keys:
                degrees.adopt(key, their_degrees[their_degrees["run_key"] == key])
        store.add(rows.assign(reading_id=ids[ri]).reset_index(drop=True))


def _has_degrees(approach: str) -> bool:
    # the approaches with open options of their own (IDL, CL) are the ones that learn where
    # to coordinate; their degrees are kept beside their runs
    return get_spec(approach).options is not None


def _read_runs(path: Path) -> pd.DataFrame:
    if not path.exists():
        return pd.DataFrame({c: pd.Series(dtype=_dtype(c)) for c in RUN_COLUMNS})
    try:
        head = pd.read_csv(path, nrows=0)
    except (pd.errors.EmptyDataError, pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise SweepError(f"{path}: not a sweep's runs file ({exc})") from None
    if tuple(head.columns) != RUN_COLUMNS:
        raise SweepError(
            f"{path}: not a sweep's runs file (its columns are {', '.join(head.columns)}); "
            "choose another --out folder"
        )
    # the keys as text (a key of digits only is not a number) and every measure as a float,
    # so that the summary of a file does not depend on which rows it holds
    return pd.read_csv(
        path,
        dtype={c: _dtype(c) for c in RUN_COLUMNS},
        keep_default_na=False,
        na_values=[""],
    )


def _dtype(column: str) -> Any:
    if column in _TEXT_COLUMNS:
        return str
    return "int64" if column in _INT_COLUMNS else "float64"


def _rows(key: str, rid: str, results: list[RunSummary]) -> pd.DataFrame:
    rows = [
        {"run_key": key, "reading_id": rid, **run_row(r)}
        for r in sorted(results, key=lambda r: r.run)
    ]
    return pd.DataFrame(rows, columns=list(RUN_COLUMNS))


# ------------------------------------------------------------------------------ where it runs


def _execute_checked(index: int, task: Task, version: str) -> tuple[int, RunSummary]:
    """Run one task in a worker process; refuse if the worker loaded other code than the
    process that computed the run keys (a file edited meanwhile, a cluster node with another
    checkout), whose numbers would be stored under the wrong key."""
    mine = code_version()
    if mine != version:
        raise SweepError(
            f"a worker runs code version {mine}, the sweep {version}: the package's sources "
            "changed during the sweep or differ between machines; run the sweep again"
        )
    return index, execute(task)


def _cost_hint(task: Task) -> float:
    return get_spec(task.approach).cost(load_domain(task.domain).n_cells)


def _results(
    tasks: Sequence[Task], jobs: int, dask: str | None
) -> Iterator[tuple[int, RunSummary]]:
    """(task index, result) as the runs finish, in this process, on ``jobs`` processes or on
    Dask; the numbers are the same wherever a run runs (they depend on its seed only)."""
    # The longest runs first (JSAL on the large maps), so that no worker ends alone.
    order = sorted(range(len(tasks)), key=lambda i: -_cost_hint(tasks[i]))
    if dask is not None:
        yield from _dask_results(tasks, order, jobs, dask)
    elif jobs == 1 or len(tasks) <= 1:
        for i, t in enumerate(tasks):
            yield i, execute(t)
    else:
        import joblib  # type: ignore[import-untyped]

        # loky keeps its worker processes between calls, so each compiles (or loads from
        # Numba's cache) the loops once; results come back as they finish
        parallel = joblib.Parallel(n_jobs=jobs, backend="loky", return_as="generator_unordered")
        version = code_version()
        yield from parallel(joblib.delayed(_execute_checked)(i, tasks[i], version) for i in order)


def _dask_results(
    tasks: Sequence[Task], order: Sequence[int], jobs: int, address: str
) -> Iterator[tuple[int, RunSummary]]:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise SweepError(
            "--dask needs Dask: pip install 'coordlearn[cluster]' (dask and distributed)"
        ) from None
    cluster = None
    if address == "local":
        cluster = LocalCluster(
            n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=None
        )
        client = Client(cluster)
    else:
        try:
            client = Client(address, timeout="20s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise SweepError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    try:
        version = code_version()
        futures = [
            client.submit(_execute_checked, i, tasks[i], version, pure=False, priority=-rank)
            for rank, i in enumerate(order)
        ]
        for fut in as_completed(futures):
            yield fut.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _check_dask(dask: str | None) -> None:
    if dask is None or dask == "local":
        return
    if not isinstance(dask, str) or ":" not in dask:
        raise SweepError(
            f"--dask takes local or a scheduler's address such as tcp://host:8786, got {dask!r}"
        )


# ---------------------------------------------------------------------------------- the sweep


@dataclass(frozen=True)
class SweepResult:
    """What :func:`run_sweep` did.

    Attributes:
        out: the output folder.
        readings, reading_ids: the grid's readings and their ids, in grid order.
        cells: reading x domain x approach cells.
        distinct: the distinct run keys among them (cells sharing runs count once).
        reused: run keys that were already stored; ``ran`` = those run now.
        executed: runs executed by this call.
        complete: every cell is stored (False when ``limit`` stopped the sweep early);
            ``readings.csv`` and ``summary.csv`` are written only then.
        summary: the rows of ``summary.csv`` (None when not complete).
        paths: the files written.
    """

    out: Path
    readings: tuple[Reading, ...]
    reading_ids: tuple[str, ...]
    cells: int
    distinct: int
    reused: int
    ran: int
    executed: int
    complete: bool
    summary: pd.DataFrame | None
    paths: tuple[Path, ...]


def run_sweep(
    grid: Grid,
    out: str | Path,
    jobs: int = 1,
    dask: str | None = None,
    progress: bool = True,
    *,
    limit: int | None = None,
) -> SweepResult:
    """Run every (reading, domain, approach) cell of ``grid`` that ``out/runs.csv`` lacks,
    then write ``readings.csv`` and ``summary.csv``.

    Args:
        grid: the sweep (:func:`load_grid`).
        out: the output folder; its ``runs.csv`` is reused (a sweep resumes).
        jobs: worker processes (joblib), or Dask workers with ``dask="local"``.
        dask: None (this machine), ``"local"`` (a local Dask cluster of ``jobs`` worker
            processes) or a scheduler's address (``tcp://host:8786``).
        progress: show a progress bar on stderr.
        limit: run at most this many missing cells (distinct run keys), then stop without
            writing the summary (for tests and for spreading a sweep over sessions).
    """
    if jobs < 1:
        raise SweepError(f"jobs must be at least 1, got {jobs}")
    _check_dask(dask)
    folder = check_writable(out)
    readings = grid.readings()
    ids = [reading_id(r) for r in readings]
    params = grid.params
    cells = [
        (ri, d, a) for ri in range(len(readings)) for d in grid.domains for a in grid.approaches
    ]
    keys = [run_key(readings[ri], d, a, params, grid.seed) for ri, d, a in cells]
    order = list(dict.fromkeys(keys))
    store = _RunStore(folder / "runs.csv", order, grid.runs)
    degrees = _DegreeStore(folder / "degrees.csv", order)
    first: dict[str, tuple[int, str, str]] = {}  # the first cell (and reading) of each key
    for cell, k in zip(cells, keys):
        first.setdefault(k, cell)
    for other in grid.reuse:
        if other.is_dir():
            _adopt(other, store, degrees, first, ids, grid.runs)
    # a cell is stored when its runs are, and (for IDL and CL) its degrees too
    missing = [
        k
        for k in order
        if k not in store.complete or (_has_degrees(first[k][2]) and k not in degrees.keys)
    ]
    if any(k in store.complete for k in missing):
        store.drop(k for k in missing if k in store.complete)
    reused = len(order) - len(missing)
    todo = missing if limit is None else missing[: max(limit, 0)]
    tasks: list[Task] = []
    task_keys: list[str] = []
    for k in todo:
        ri, d, a = first[k]
        for t in make_tasks([d], [a], readings[ri], params, grid.seed, 0, grid.episodes):
            tasks.append(t)
            task_keys.append(k)

    pending: dict[str, list[RunSummary]] = {}
    executed = 0
    bar = tqdm(
        total=len(tasks),
        desc="sweep",
        unit="run",
        file=sys.stderr,
        dynamic_ncols=True,
        disable=not progress,
    )
    last = time.monotonic()
    try:
        for i, result in _results(tasks, jobs, dask):
            k = task_keys[i]
            executed += 1
            ri, d, a = first[k]
            bar.set_postfix_str(f"reading {ri + 1}/{len(readings)} {d} {a}", refresh=False)
            bar.update()
            pending.setdefault(k, []).append(result)
            if len(pending[k]) == grid.runs:
                done = pending.pop(k)
                store.add(_rows(k, ids[ri], done))
                if _has_degrees(a):
                    degrees.add(k, done)
                if time.monotonic() - last >= _FLUSH_SECONDS:
                    degrees.flush()
                    store.flush()
                    last = time.monotonic()
    finally:
        bar.close()
        degrees.flush()  # every finished cell, even when the sweep was interrupted
        store.flush()

    complete = len(todo) == len(missing)
    summary = None
    paths: list[Path] = [store.path] if store.path.exists() else []
    if complete:
        # from the stored (rounded) rows, never from the runs in memory: a resumed sweep
        # then writes the same bytes as one run in one go
        stored = _read_runs(store.path)
        summary = _summary(stored, readings, ids, cells, keys)
        table = pd.DataFrame(
            [{"reading_id": rid, "name": r.name, **r.fields()} for r, rid in zip(readings, ids)]
        )
        write_csv_atomic(table, folder / "readings.csv")
        write_csv_atomic(summary, folder / "summary.csv")
        write_code_version(folder)
        paths += [folder / "readings.csv", folder / "summary.csv", folder / CODE_VERSION_FILE]
        if degrees.path.exists():
            paths.append(degrees.path)
        # earlier versions kept the degrees per cell in a file of their own, which would now
        # describe another set than the one just written (cell_degrees() joins them instead)
        (folder / "independent_degrees.csv").unlink(missing_ok=True)
    return SweepResult(
        folder,
        tuple(readings),
        tuple(ids),
        len(cells),
        len(order),
        reused,
        len(todo),
        executed,
        complete,
        summary,
        tuple(paths),
    )


def _summary(
    stored: pd.DataFrame,
    readings: Sequence[Reading],
    ids: Sequence[str],
    cells: Sequence[tuple[int, str, str]],
    keys: Sequence[str],
) -> pd.DataFrame:
    """One row per cell: the reading's id, the columns of Tables II and III (Step from the
    reading's own metric, ``steps_max`` or ``steps_mean`` of the stored runs) and the run key
    of the cell's runs (in ``runs.csv`` and, for IDL and CL, ``degrees.csv``)."""
    by_key = {
        str(k): g.sort_values("run", kind="mergesort")
        for k, g in stored.groupby("run_key", sort=False)
    }
    # Each (runs, Step metric) is summarised once, all in one call: many readings share runs.
    units: dict[tuple[str, str], int] = {}
    parts = []
    for (ri, _, _), k in zip(cells, keys):
        metric = readings[ri].dynamics.step_metric
        if (k, metric) in units:
            continue
        units[k, metric] = len(units)
        g = by_key[k]
        parts.append(
            pd.DataFrame(
                {
                    "domain": str(units[k, metric]),  # one group per unit
                    "approach": g["approach"].to_numpy(),
                    "states": g["states"].to_numpy(),
                    "q_values": g["q_values"].to_numpy(),
                    "reward": g["reward"].to_numpy(),
                    "collision_fraction": g["collision_fraction"].to_numpy(),
                    "steps": g[f"steps_{metric}"].to_numpy(),
                }
            )
        )
    table = summarise_frame(pd.concat(parts, ignore_index=True)) if parts else None
    rows = []
    for (ri, d, _), k in zip(cells, keys):
        assert table is not None
        row = table.iloc[units[k, readings[ri].dynamics.step_metric]].to_dict()
        row["domain"] = d
        rows.append({"reading_id": ids[ri], **row, "run_key": k})
    return pd.DataFrame(rows, columns=["reading_id", *SUMMARY_COLUMNS, "run_key"])


def read_summary(folder: str | Path) -> pd.DataFrame:
    """A sweep's ``summary.csv``, its reading ids and run keys as text."""
    return pd.read_csv(Path(folder) / "summary.csv", dtype={"reading_id": str, "run_key": str})


#: The columns of :func:`cell_degrees` (those of ``coordlearn reproduce``'s
#: ``independent_degrees.csv`` and the reading's id).
CELL_DEGREE_COLUMNS = ("reading_id", "domain", "approach", "robot", "cell", "independent_degree")


def cell_degrees(folder: str | Path, summary: pd.DataFrame | None = None) -> pd.DataFrame:
    """A complete sweep's independent degrees per cell of IDL or CL: each row of
    ``summary.csv`` (reading, domain, approach; or of ``summary``, that file already read)
    joined by its run key with ``degrees.csv``; an empty frame when the sweep has no IDL or
    CL cells."""
    where = Path(folder)
    path = where / "degrees.csv"
    if not path.exists():
        return pd.DataFrame(columns=list(CELL_DEGREE_COLUMNS))
    stored = _read_degrees(path)
    stored = stored[stored["robot"] > 0]
    if summary is None:
        summary = read_summary(where)
    if "run_key" not in summary.columns:
        raise SweepError(
            f"{where / 'summary.csv'}: no run_key column (written by an older coordlearn); "
            f"run the sweep again to rewrite it"
        )
    cells = summary[["reading_id", "domain", "approach", "run_key"]]
    out = cells.merge(stored, on="run_key", how="inner", sort=False)[list(CELL_DEGREE_COLUMNS)]
    return out.astype({"robot": int, "cell": int}).reset_index(drop=True)


# ---------------------------------------------------------------------------- the command line


def add_parser(sub: argparse._SubParsersAction[Any]) -> None:
    """Add ``coordlearn sweep GRID.toml --out DIR [--jobs N] [--dask local|ADDRESS]``."""
    p = sub.add_parser(
        "sweep",
        help="run a grid of readings of the open points (the multiverse) and summarise it",
    )
    p.add_argument("grid", help="the grid file (TOML), e.g. data/sweep/example.toml")
    p.add_argument(
        "--out", required=True, help="output folder (its runs.csv is reused: a sweep resumes)"
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="worker processes, or Dask workers with --dask local (default 1)",
    )
    p.add_argument(
        "--dask",
        default=None,
        metavar="local|ADDRESS",
        help="run on Dask: a local cluster, or a scheduler's address (tcp://host:8786)",
    )


def main(args: argparse.Namespace) -> int:
    """``coordlearn sweep``: run the grid file ``args.grid`` into ``args.out``."""
    grid = load_grid(args.grid)
    if args.jobs < 1:
        raise SweepError(f"--jobs must be at least 1, got {args.jobs}")
    _check_dask(args.dask)
    out = check_writable(args.out)
    where = (
        f"{args.jobs} job(s)"
        if args.dask is None
        else (f"a local Dask cluster of {args.jobs}" if args.dask == "local" else args.dask)
    )
    print(
        f"coordlearn: sweep {grid.path}: {len(grid.readings())} reading(s) x "
        f"{len(grid.domains)} domain(s) x {len(grid.approaches)} approach(es) x {grid.runs} "
        f"runs x {grid.episodes} episodes, on {where}; writing to {out}",
        file=sys.stderr,
    )
    try:
        result = run_sweep(grid, out, args.jobs, args.dask)
    except KeyboardInterrupt:
        print(
            f"coordlearn: interrupted; the finished cells are kept in {out / 'runs.csv'}, "
            "and the same command resumes",
            file=sys.stderr,
        )
        return 130
    for path in result.paths:
        print(f"wrote {path}", file=sys.stderr)
    print(
        f"{len(result.readings)} readings, {result.cells} cells ({result.distinct} distinct "
        f"runs of {grid.runs}): {result.ran} run now ({result.executed} runs), "
        f"{result.reused} reused; summary in {out / 'summary.csv'}"
    )
    return 0


__all__ = [
    "CODE_VERSION_ENV",
    "CODE_VERSION_FILE",
    "Factor",
    "GRID_KEYS",
    "Grid",
    "RUN_COLUMNS",
    "SweepError",
    "SweepResult",
    "add_parser",
    "cell_degrees",
    "code_version",
    "read_summary",
    "latin_hypercube",
    "load_grid",
    "main",
    "reading_id",
    "run_key",
    "run_sweep",
]
