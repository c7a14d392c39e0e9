"""Readings of the open points: one declarative object per reading, and the two that travel
through the whole reproduction.

A :class:`Reading` is the set of decisions on what the paper leaves open, in five groups
(:data:`coordlearn.open_points.GROUPS`): the environment (step cap, collisions, arrival), the
learning rules the baselines share (initial Q, ties, what a collision teaches, JSAL's
exploration, ...), the metric (Step), and the open options of IDL and of CL.  Each decision is
a field declared with :func:`coordlearn.open_points.open_point`, whose metadata gives its
wording, its defensible values and its evidence; so a reading's departures
(:attr:`Reading.departures`), the book's table of open points (:func:`open_points_table`), a
reading read back from a CSV row (:func:`reading_from_row`) and any grid of readings
(:func:`grid`) are all generated from the declarations.

* **literal**: only what the paper states, each open point at its most natural value (every
  field's default);
* **identified**: the reading that best fits the paper's IL and JSAL rows in the
  identification study (:mod:`coordlearn.experiment.identify`, results in
  ``data/identification/``), with every departure from the literal reading named.

IDL's and CL's rows are never used to choose anything here.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import pandas as pd

from coordlearn.env.config import DynamicsConfig
from coordlearn.env.domains import Domain, load_domain
from coordlearn.learners import Approach, get_spec, specs
from coordlearn.open_points import GROUPS, OpenPoint, coerce, open_points

RobotCells = dict[str, tuple[tuple[int, int], tuple[int, int]]]
BlockedCells = dict[str, tuple[tuple[int, int], ...]]


def option_groups() -> dict[str, Any]:
    """The registered approaches' option groups (``idl``, ``cl``) and their default options."""
    out: dict[str, Any] = {}
    for spec in specs():
        if spec.options and spec.options not in out:
            out[spec.options] = spec.default_options
    return {g: out[g] for g in sorted(out, key=_group_rank)}


def _group_rank(group: str) -> tuple[int, str]:
    # the known groups in their book order, then any other (a new approach's) by name
    return (GROUPS.index(group) if group in GROUPS else len(GROUPS), group)


@dataclass(frozen=True)
class Reading:
    """A named set of decisions on the open points.

    Attributes:
        name: ``literal`` or ``identified`` (or a candidate's name in a study).
        dynamics: the environment, the shared learning rules and the metric
            (:class:`~coordlearn.env.config.DynamicsConfig`; its fields carry their groups).
        robot_cells: per domain, other (row, col) start cells for robots 1 and 2 than the map
            file's (only for maps whose robot cells are a reconstruction).
        learner_options: per option group of a registered approach (``idl``, ``cl``), the
            options this reading sets; a group it does not set has the approach's defaults.
        blocked_cells: per domain, free cells of the map file that this reading blocks
            (only for MIT, whose recovered map has one free cell more than the paper's).
    """

    name: str
    dynamics: DynamicsConfig = field(default_factory=DynamicsConfig)
    robot_cells: RobotCells = field(default_factory=dict)
    learner_options: dict[str, Any] = field(default_factory=dict)
    blocked_cells: BlockedCells = field(default_factory=dict)

    def domain(self, name: str) -> Domain:
        """The domain as this reading uses it (cells blocked and robot cells replaced where
        the reading says)."""
        domain = load_domain(name)
        domain = domain.without_cells(self.blocked_cells.get(domain.name, ()))
        cells = self.robot_cells.get(domain.name)
        if cells is None:
            return domain
        return domain.with_starts((domain.cell(*cells[0]), domain.cell(*cells[1])))

    def options(self, group: str) -> Any:
        """The options of an approach's option group (``idl``, ``cl``) under this reading."""
        if group in self.learner_options:
            return self.learner_options[group]
        defaults = option_groups()
        if group not in defaults:
            raise KeyError(f"no registered approach has the option group {group!r}")
        return defaults[group]

    def approach(self, name: str) -> Approach:
        """A fresh learner of the registered approach ``name`` with this reading's options."""
        spec = get_spec(name)
        return spec.make(self.options(spec.options) if spec.options else None)

    def settings(self) -> Iterator[tuple[OpenPoint, Any]]:
        """Every open point with this reading's value, group by group (:data:`GROUPS`)."""
        parts = [self.dynamics] + [self.options(g) for g in option_groups()]
        found = [pair for part in parts for pair in open_points(part)]
        for group in sorted({op.group for op, _ in found}, key=_group_rank):
            yield from (pair for pair in found if pair[0].group == group)

    def fields(self) -> dict[str, Any]:
        """Every open point as ``{"group.name": value}``, plus ``robot_cells`` and
        ``blocked_cells`` (JSON, empty when the reading keeps the map files')."""
        out = {f"{op.group}.{op.name}": value for op, value in self.settings()}
        for key in MAP_FIELDS:
            cells = getattr(self, key)
            out[key] = json.dumps(cells, sort_keys=True) if cells else ""
        return out

    def replace(self, name: str | None = None, **values: Any) -> Reading:
        """A copy with some open points changed, named by field (``step_cap``) or by group
        and field (``environment.step_cap``, ``idl.decay``); values are coerced to the
        field's type, so strings read from a file work."""
        dyn: dict[str, Any] = {}
        opts: dict[str, dict[str, Any]] = {}
        cells = self.robot_cells
        blocked = self.blocked_cells
        for key, value in values.items():
            if key == "robot_cells":
                cells = _robot_cells(value)
                continue
            if key == "blocked_cells":
                blocked = _blocked_cells(value)
                continue
            op = resolve(key)
            if op.group in option_groups():
                config = type(self.options(op.group))
                opts.setdefault(op.group, {})[op.name] = coerce(config, op.name, value)
            else:
                dyn[op.name] = coerce(DynamicsConfig, op.name, value)
        learner = dict(self.learner_options)
        defaults = option_groups()
        for group, changes in opts.items():
            learner[group] = dataclasses.replace(self.options(group), **changes)
            if learner[group] == defaults[group]:  # keep equal readings equal
                del learner[group]
        out = Reading(
            self.name if name is None else name,
            self.dynamics.replace(**dyn),
            dict(cells),
            learner,
            blocked,
        )
        for dom in blocked:  # refuse a blocked cell that the map cannot lose, here and now
            out.domain(dom)
        return out

    @property
    def departures(self) -> tuple[str, ...]:
        """Each way in which this reading departs from the literal one, in words."""
        literal = {(op.group, op.name): value for op, value in LITERAL.settings()}
        out = [
            op.describe(value)
            for op, value in _field_order(self)
            if value != literal[op.group, op.name]
        ]
        for dom, (r1, r2) in sorted(self.robot_cells.items()):
            out.append(
                f"{dom}: the robots start at {r1} and {r2} (row, col) instead of the "
                "map file's cells"
            )
        for dom, blocked in sorted(self.blocked_cells.items()):
            n = load_domain(dom).n_cells
            out.append(
                f"{dom}: {', '.join(map(str, blocked))} (row, col) blocked, "
                f"{n - len(blocked)} free cells instead of the map file's {n}"
            )
        return tuple(out)


def _field_order(reading: Reading) -> list[tuple[OpenPoint, Any]]:
    # The order the fields are declared in: the dynamics first, then each option group.
    parts = [reading.dynamics] + [reading.options(g) for g in option_groups()]
    return [pair for part in parts for pair in open_points(part)]


def _by_domain(value: Any) -> dict[str, Any]:
    # a map field as given: a mapping by domain, or its JSON text ("" for none)
    if isinstance(value, str):
        return json.loads(value) if value.strip() else {}
    return dict(value or {})


def _robot_cells(value: Any) -> RobotCells:
    return {
        str(d): ((int(pair[0][0]), int(pair[0][1])), (int(pair[1][0]), int(pair[1][1])))
        for d, pair in _by_domain(value).items()
    }


def _blocked_cells(value: Any) -> BlockedCells:
    out = {
        str(d).upper(): tuple(sorted((int(c[0]), int(c[1])) for c in cells))
        for d, cells in _by_domain(value).items()
    }
    return {d: cells for d, cells in out.items() if cells}  # none blocked: the map's own


#: The fields of a reading that change a map rather than an open point's value, each a JSON
#: object by domain in :meth:`Reading.fields` (empty when the reading keeps the map files').
MAP_FIELDS = ("robot_cells", "blocked_cells")


def resolve(key: str) -> OpenPoint:
    """The open point named ``key``: a field name (``step_cap``) when it is unambiguous, or
    group and field (``environment.step_cap``).  KeyError names the choices."""
    points = [op for op, _ in LITERAL.settings()]
    group, _, name = key.rpartition(".")
    hits = [op for op in points if op.name == name and (not group or op.group == group)]
    if len(hits) == 1:
        return hits[0]
    if not hits:
        known = ", ".join(f"{op.group}.{op.name}" for op in points)
        raise KeyError(f"unknown open point {key!r}; choose from {known}")
    raise KeyError(
        f"{key!r} is ambiguous: say " + " or ".join(f"{op.group}.{op.name}" for op in hits)
    )


def reading_from_row(row: Mapping[str, Any], name: str | None = None) -> Reading:
    """The reading a CSV row describes: columns named like open points (plain or
    ``group.name``) and optionally ``robot_cells`` and ``blocked_cells`` (JSON); other
    columns are ignored and missing open points keep the literal value."""
    known = {op.name for op, _ in LITERAL.settings()} | {
        f"{op.group}.{op.name}" for op, _ in LITERAL.settings()
    }
    values = {k: v for k, v in row.items() if k in known or k in MAP_FIELDS}
    for key in MAP_FIELDS:
        if key in values and pd.isna(values[key]):
            values[key] = ""
    label = name if name is not None else str(row.get("candidate", row.get("name", "row")))
    return LITERAL.replace(name=label, **values)


def grid(base: Reading, factors: Mapping[str, Sequence[Any]]) -> list[Reading]:
    """Every combination of the ``factors`` (open point -> values) applied to ``base``."""
    keys = list(factors)
    out = []
    for combo in itertools.product(*(factors[k] for k in keys)):
        label = ",".join(f"{k}={v}" for k, v in zip(keys, combo))
        out.append(base.replace(name=label or base.name, **dict(zip(keys, combo))))
    return out


#: Decisions the reproduction takes that are not parameters: how the tables' columns are
#: read, and the structure of IDL's and CL's algorithms (group, section, point, decision,
#: where it is implemented, evidence).  With the open points' fields they make the book's
#: table of open points.
FIXED_DECISIONS: tuple[dict[str, str], ...] = (
    dict(
        group="metric",
        section="1",
        point="Reward column",
        decision="mean of the two robots' undiscounted returns",
        where="metrics",
        evidence="[tables] the optimum is 'a bit lower than 20', not 40",
    ),
    dict(
        group="metric",
        section="1",
        point="Collision column",
        decision="fraction of episodes with a collision",
        where="metrics",
        evidence="[tables] values such as 0.65",
    ),
    dict(
        group="metric",
        section="1",
        point="Step averaged over",
        decision="episodes where both arrive without a collision",
        where="metrics",
        evidence="[paper] Section V-B",
    ),
    dict(
        group="metric",
        section="1",
        point="95% interval",
        decision="mean ± t(0.975, 24) s / sqrt(25)",
        where="metrics.mean_ci95",
        evidence="[choice] the usual interval of a mean over 25 runs",
    ),
    dict(
        group="idl",
        section="2",
        point="Alg. 2 lines 5 and 14 (<= tau vs < tau)",
        decision="coordinate when xi <= tau and the other robot is perceived; line 14 = "
        "'the action came from Q_c'",
        where="idl_loop",
        evidence="[choice] the notes' reading of line 14",
    ),
    dict(
        group="idl",
        section="2",
        point="Alg. 2 lines 15-16",
        decision="Q_c updated when the action came from Q_c, else Q_i; both bootstrap from "
        "max Q_i(s_i')",
        where="idl_loop",
        evidence="[paper] Fig. 3",
    ),
    dict(
        group="cl",
        section="4",
        point="CL itself",
        decision="a reconstruction (notes, section 4)",
        where="learners.cl",
        evidence="[paper] refs. [36], [43] not public",
    ),
)


def open_points_table(readings: Sequence[Reading]) -> pd.DataFrame:
    """One row per open point and fixed decision, group by group: its section, what is open,
    each reading's value (column = the reading's name), where it is set (``parameter``), the
    evidence, the study candidates that bear on it, and whether the rule is invented."""
    rows = []
    settings = [{(op.group, op.name): (op, v) for op, v in r.settings()} for r in readings]
    for group in sorted(
        {op.group for op, _ in settings[0].values()} | {d["group"] for d in FIXED_DECISIONS},
        key=_group_rank,
    ):
        for fixed in (d for d in FIXED_DECISIONS if d["group"] == group):
            row: dict[str, Any] = {
                "group": group,
                "section": fixed["section"],
                "point": fixed["point"],
            }
            row.update({r.name: fixed["decision"] for r in readings})
            row.update(
                parameter=f"fixed ({fixed['where']})",
                evidence=fixed["evidence"],
                study=(),
                invented=False,
            )
            rows.append(row)
        for op, _ in (pair for pair in settings[0].values() if pair[0].group == group):
            owner = (
                "DynamicsConfig"
                if group not in option_groups()
                else type(readings[0].options(group)).__name__
            )
            row = {"group": group, "section": op.section, "point": op.point}  # same columns
            row.update({r.name: str(s[op.group, op.name][1]) for r, s in zip(readings, settings)})
            row.update(
                parameter=f"{owner}.{op.name}",
                evidence=op.evidence,
                study=op.study,
                invented=op.invented,
            )
            rows.append(row)
    return pd.DataFrame(rows)


LITERAL = Reading("literal")
LITERAL_DYNAMICS = LITERAL.dynamics

# The first identification (`coordlearn identify`, the capped study of chapter 8): the
# best-scoring reading of data/identification/readings.csv and, for the maps with
# reconstructed robot cells, the best pair of data/identification/cells.csv.  The screens
# of the multiverse centre on it (data/sweep/screen-identified.toml); tests/test_readings.py
# checks the agreement.
FIRST_IDENTIFIED = Reading(
    "first-identified",
    LITERAL_DYNAMICS.replace(
        initial_q=5.0,
        swap_is_collision=False,
        collision_update="bootstrap_start",
        jsal_exploration="per_robot",
        step_metric="mean",
    ),
    robot_cells={
        "PTG": ((6, 1), (7, 5)),
        "CIT": ((10, 10), (11, 0)),
        "SUNY": ((1, 2), (7, 2)),
    },
)

# The second identification (`coordlearn identify --stage pool`, after the robot-cell
# study): the best reading of the rebuilt plausible set (data/sweep/plausible-cells) on the
# 18 IL and JSAL rows by the mean rank over the three uncapped objectives; its robot cells
# are plausible pairs of the exhaustive screen.  It keeps an invented rule (action_noise
# 0.1: a move fails one time in ten), which the book labels.  tests/test_readings.py checks
# it against data/identification/identified.csv.
IDENTIFIED = Reading(
    "identified",
    LITERAL_DYNAMICS.replace(
        step_cap=500,
        swap_is_collision=False,
        action_noise=0.1,
        initial_q=4.0,
        collision_update="bootstrap_next",
        jsal_exploration="per_robot",
        jsal_arrived="fixed",
        baseline_trace=True,
        step_metric="mean",
    ),
    robot_cells={
        "MIT": ((0, 2), (14, 0)),
        "PTG": ((7, 5), (9, 4)),
        "CIT": ((0, 12), (9, 10)),
        "SUNY": ((20, 1), (20, 7)),
    },
)

READINGS: dict[str, Reading] = {
    "literal": LITERAL,
    "identified": IDENTIFIED,
    "first-identified": FIRST_IDENTIFIED,
}


def get_reading(name: str) -> Reading:
    """``literal``, ``identified`` or ``first-identified``."""
    try:
        return READINGS[name.strip().lower()]
    except KeyError:
        raise KeyError(f"unknown reading {name!r}; choose from {', '.join(READINGS)}") from None
