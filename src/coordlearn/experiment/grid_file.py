"""Grid files: the TOML file that describes a sweep, checked and turned into readings.

A grid file names the domains, the approaches, the protocol (``runs``, ``episodes``,
``window``, ``seed``), the base reading and what varies (see
:mod:`coordlearn.experiment.sweep` for the modes and keys).  :func:`load_grid` reads and
checks it (every mistake is one :class:`~coordlearn.experiment.errors.SweepError` naming the
file, the key and the problem) and returns the sweep as a
:class:`~coordlearn.experiment.grid_readings.Grid`, whose readings
:mod:`coordlearn.experiment.grid_readings` builds.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import tomllib
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from coordlearn.env.config import DynamicsConfig
from coordlearn.env.domains import DOMAIN_NAMES, load_domain
from coordlearn.experiment.errors import SweepError
from coordlearn.experiment.grid_readings import Factor, Grid, with_values
from coordlearn.experiment.readings import (
    LITERAL,
    MAP_FIELDS,
    READINGS,
    Reading,
    get_reading,
    option_groups,
    resolve,
)
from coordlearn.learners import get_spec
from coordlearn.open_points import OpenPoint
from coordlearn.small_files import FileRefused, read_small_file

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
    "fixed",
    "readings",
    "reuse",
)
MODES = ("grid", "sample", "oat", "list")

#: Limits checked before any work: a grid file is a small text file (the largest committed
#: one, a list of 150 readings, is 64 KB), and a sweep's readings and cells are bounded so
#: that building them cannot exhaust the memory or take hours (the largest committed screen
#: has 2,700 readings).  A larger study is several sweeps.
MAX_GRID_BYTES = 1024 * 1024
MAX_READINGS = 100_000
MAX_SAMPLE_SIZE = 10_000
MAX_CELLS = 500_000
MAX_RUNS = 10_000_000


def load_grid(path: str | Path) -> Grid:
    """Read and check a grid file (TOML; see the module's docstring for its keys).

    Raises:
        SweepError: one line naming the file, the key and the problem.
    """
    p = Path(path)
    try:
        raw = tomllib.loads(_grid_bytes(p).decode("utf-8"))
    except FileNotFoundError:
        raise SweepError(f"{p}: no such grid file") from None
    except OSError as exc:
        raise SweepError(f"{p}: cannot read the grid file: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise SweepError(f"{p}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"{p}: not valid TOML: {exc}") from None
    return _GridReader(p, raw).grid()


def _grid_bytes(p: Path) -> bytes:
    """The bytes of grid file ``p``: a regular file of at most :data:`MAX_GRID_BYTES`,
    refused before it is read otherwise (a FIFO is not waited for, ``/dev/zero`` not read
    without end: :func:`coordlearn.small_files.read_small_file`)."""
    try:
        return read_small_file(p, MAX_GRID_BYTES)
    except FileRefused as exc:
        if exc.kind is not None:
            problem = f"not a regular file ({exc.kind}); a grid file is a TOML text file"
        elif exc.size is not None:
            problem = (
                f"the file is {exc.size} bytes, above the limit of {MAX_GRID_BYTES} "
                "bytes for a grid file (MAX_GRID_BYTES)"
            )
        else:
            problem = f"more than {MAX_GRID_BYTES} bytes, the limit for a grid file"
        raise SweepError(f"{p}: {problem}") from None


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
            if size > MAX_SAMPLE_SIZE:
                raise self.fail(
                    "size",
                    f"{size} is above the limit of {MAX_SAMPLE_SIZE} readings for a "
                    "sample (MAX_SAMPLE_SIZE); split the study into several sweeps",
                )
            sample_seed = self.integer("sample_seed", 0, "a whole number >= 0")
        else:
            for key in ("size", "sample_seed"):
                if key in self.raw:
                    raise self.fail(key, 'only with mode = "sample"')
        listed: tuple[tuple[tuple[int, int], ...], ...] = ()
        fixed = self.fixed(get_reading(base))
        start = Grid(self.path, domains, approaches, 2, 2, 1, base=base, fixed=fixed).base_reading
        if mode == "list":
            if "factors" in self.raw:
                raise self.fail("factors", 'not with mode = "list" (list the readings instead)')
            factors, listed = self.listed(start, domains)
        else:
            if "readings" in self.raw:
                raise self.fail("readings", 'only with mode = "list"')
            factors = self.factors(start, domains)
        for factor in factors:
            twin = next((f for f, _ in fixed if f.name == factor.name), None)
            if twin is not None:
                raise self.fail(f"fixed.{twin.key}", "also varies; set it in one place only")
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
            fixed=fixed,
        )
        if size is not None and size > grid.combinations:
            raise self.fail(
                "size",
                f"{size} is more than the {grid.combinations} readings the factors make; "
                'use mode = "grid"',
            )
        self.limits(grid)
        grid.readings()  # combinations that the fields reject together fail here, not later
        return grid

    def limits(self, grid: Grid) -> None:
        """The sweep's size, from its factors alone, before any reading is built."""
        count = grid.reading_count
        key = {"list": "readings", "sample": "size"}.get(grid.mode, "factors")
        if count > MAX_READINGS:
            raise self.fail(
                key,
                f"{count} readings, above the limit of {MAX_READINGS} (MAX_READINGS); "
                'draw a sample (mode = "sample") or split the grid',
            )
        cells = count * len(grid.domains) * len(grid.approaches)
        if cells > MAX_CELLS:
            raise self.fail(
                key,
                f"{count} readings x {len(grid.domains)} domain(s) x "
                f"{len(grid.approaches)} approach(es) = {cells} cells, above the limit of "
                f"{MAX_CELLS} (MAX_CELLS); split the grid",
            )
        if cells * grid.runs > MAX_RUNS:
            raise self.fail(
                "runs",
                f"{cells} cells x {grid.runs} runs = {cells * grid.runs} runs, above "
                f"the limit of {MAX_RUNS} for a sweep (MAX_RUNS); split the grid",
            )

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
        # the cells that some reading of this grid blocks are never robot cells ("pairs")
        never: dict[str, set[tuple[int, int]]] = {
            d: set(cells) for d, cells in base.blocked_cells.items()
        }
        for key, values in _flatten(table):
            group, _, rest = key.partition(".")
            if group == "blocked_cells" and isinstance(values, list):
                for v in values:
                    cells = [_cell(c) for c in v] if isinstance(v, list) else []
                    never.setdefault(rest.strip().upper(), set()).update(
                        c for c in cells if c is not None
                    )
        for key, values in _flatten(table):
            where = f"{prefix}.{key}"
            group, _, rest = key.partition(".")
            if key in MAP_FIELDS:
                raise self.fail(
                    where, f"name the domain: {key}.<DOMAIN>, e.g. {key}.{_MAP_EXAMPLE[key]}"
                )
            if group == "robot_cells":
                blocked = never.get(rest.strip().upper(), set())
                factor = self.cells_factor(where, key, rest, values, domains, blocked)
            elif group == "blocked_cells":
                factor = self.blocked_factor(where, key, rest, values, domains, base)
            else:
                factor = self.point_factor(where, key, values, base)
            twin = next((f for f in out if f.name == factor.name), None)
            if twin is not None:
                raise self.fail(where, f"the same open point as {prefix}.{twin.key}")
            out.append(factor)
        return tuple(out)

    def fixed(self, base: Reading) -> tuple[tuple[Factor, Any], ...]:
        """``[fixed]``: departures from the named base that every reading takes, with the
        keys of ``[factors]`` and one value each (checked as a factor of one value)."""
        table = self.raw.get("fixed", {})
        if not isinstance(table, dict):
            raise self.fail("fixed", "must be a table: [fixed] with open point = value")
        one = {key: [value] for key, value in _flatten(table)}
        # (any domain's cells: the base is a whole reading, whichever maps the grid runs)
        factors = self.factors(base, tuple(DOMAIN_NAMES), table=one, where="fixed")
        pairs = tuple((f, f.values[0]) for f in factors)
        try:
            with_values(base, list(pairs))
        except ValueError as exc:  # values that the fields reject together
            raise self.fail("fixed", str(exc)) from None
        return pairs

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
        self,
        where: str,
        key: str,
        domain: str,
        values: Any,
        domains: tuple[str, ...],
        blocked: set[tuple[int, int]],
    ) -> Factor:
        name = self.domain_name(where, domain)
        if name not in domains:
            raise self.fail(where, f"{name} is not among the grid's domains")
        dom = load_domain(name)
        if values == "pairs":  # every unordered pair of cells that no reading blocks
            cells = [(int(r), int(c)) for r, c in dom.coords]
            free = [c for c in cells if c not in blocked]
            return Factor(key, f"robot_cells.{name}", tuple(itertools.combinations(free, 2)))
        if not isinstance(values, list) or not values:
            raise self.fail(
                where, 'must be a non-empty list of [[row, col], [row, col]] pairs (or "pairs")'
            )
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
                if cell in blocked:
                    raise self.fail(where, f"{list(cell)} is a cell that a reading blocks")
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


__all__ = [
    "GRID_KEYS",
    "MAX_CELLS",
    "MAX_GRID_BYTES",
    "MAX_READINGS",
    "MAX_RUNS",
    "MAX_SAMPLE_SIZE",
    "MODES",
    "load_grid",
]
