"""Open points: what the paper leaves open, declared once, on the field that holds the decision.

The paper is silent on several rules (how long an episode may last, whether swapping cells is
a collision, what Q starts at, ...).  Each such rule is a field of a frozen dataclass
(:class:`~coordlearn.env.config.DynamicsConfig` for the environment, the baselines and the
metric; :class:`~coordlearn.learners.idl.IDLOptions` and
:class:`~coordlearn.learners.cl.CLOptions` for the two methods) declared with
:func:`open_point`, which stores in the field's metadata everything the rest of the
reproduction says about it: the words for a reading that departs from the text, the values
that are defensible, the evidence, and whether the rule is invented (not in the text at all).

From these declarations come a reading's departures (:attr:`Reading.departures`), the book's
table of open points and every grid of readings (:mod:`coordlearn.experiment.readings`).  A
new open point is one new field.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

#: The groups of a reading, in the order the book lists them; a new approach with open options
#: of its own adds a group (named like its options, e.g. ``idl``), listed after these.
GROUPS: tuple[str, ...] = ("environment", "baselines", "metric", "idl", "cl")


@dataclass(frozen=True)
class OpenPoint:
    """What the reproduction says about one open point (the metadata of its field).

    Attributes:
        name: the field's name (``step_cap``).
        group: one of :data:`GROUPS`.
        point: the open point in a few words, for the book's table.
        wording: a departure in words, with ``{}`` for the value (or its label).
        labels: words for some values (``{False: "do not collide"}``).
        values: the defensible values, for grids of readings (the multiverse).
        evidence: the evidence for the decision, tagged [paper] (stated), [tables] (follows
            from Tables II and III) or [choice] (nothing public decides it).
        section: the section of the book's list of open points (1 episode protocol, 2 IDL,
            4 CL, 5 found by the identification study).
        study: names of identification-study candidates whose scores bear on it; a name
            ending in ``*`` stands for the best-scoring candidate with that prefix.
        invented: the rule is not in the paper's text at all (for example a learning-only
            move cost); the book labels such rules as invented.
        closed: ``values`` are the only values there are (a choice between named rules,
            such as ``collision_update``): :func:`check_closed` refuses any other, and
            :func:`code` gives the compiled loops each value's index among them.
    """

    name: str
    group: str
    point: str
    wording: str
    labels: Mapping[Any, str]
    values: tuple[Any, ...]
    evidence: str
    section: str
    study: tuple[str, ...]
    invented: bool
    closed: bool

    def describe(self, value: Any) -> str:
        """The departure "this reading sets the point to ``value``" in words; a rule the
        paper does not state says so."""
        text = self.wording.format(self.labels.get(value, value))
        return f"{text} (an invented rule)" if self.invented else text


def open_point(
    default: Any,
    *,
    group: str,
    point: str,
    wording: str,
    values: tuple[Any, ...],
    evidence: str,
    section: str,
    labels: Mapping[Any, str] | None = None,
    study: tuple[str, ...] = (),
    invented: bool = False,
    closed: bool = False,
) -> Any:
    """A dataclass field that is an open point (see :class:`OpenPoint` for the arguments).

    ``default`` is the literal reading's value: what the text says, or its most natural
    reading where it says nothing.  It must be one of ``values``.
    """
    if not group.isidentifier():
        raise ValueError(f"a group is a lower-case word such as {', '.join(GROUPS)}, got {group!r}")
    if default not in values:
        raise ValueError(f"the default {default!r} is not among the values {values!r}")
    meta = {
        "open_point": dict(
            group=group,
            point=point,
            wording=wording,
            labels=dict(labels or {}),
            values=tuple(values),
            evidence=evidence,
            section=section,
            study=tuple(study),
            invented=invented,
            closed=closed,
        )
    }
    return dataclasses.field(default=default, metadata=meta)


def open_points(config: Any) -> Iterator[tuple[OpenPoint, Any]]:
    """The open points of a dataclass instance (or class) with their values, in field order."""
    for f in dataclasses.fields(config):
        meta = f.metadata.get("open_point")
        if meta is not None:
            value = getattr(config, f.name) if not isinstance(config, type) else f.default
            yield OpenPoint(name=f.name, **meta), value


def check_closed(config: Any) -> None:
    """Raise ValueError naming the first open point of ``config`` declared ``closed`` whose
    value is not one of its values (the dataclasses call it from ``__post_init__``)."""
    for op, value in open_points(config):
        if op.closed and value not in op.values:
            allowed = ", ".join(str(v) for v in op.values)
            raise ValueError(f"{op.name} must be one of {allowed}, got {value!r}")


def code(config: Any, name: str) -> int:
    """The integer the compiled loops receive for the closed open point ``name`` of
    ``config``: the index of its value among the declared values (the one place where a
    named rule becomes a number; the loops compare it with constants made the same way)."""
    for op, value in open_points(config):
        if op.name == name:
            if not op.closed:
                raise ValueError(f"{name} is not a closed open point: it has no code")
            return op.values.index(value)
    raise ValueError(f"{type(config).__name__} has no open point {name!r}")


def coerce(config_type: type, name: str, value: Any) -> Any:
    """``value`` (for example a string read from a CSV file) as the type of the field ``name``
    of the dataclass ``config_type``: ``"True"`` -> True, ``"5.0"`` -> 5.0, ``"250"`` -> 250."""
    kinds = {f.name: f.type for f in dataclasses.fields(config_type)}
    kind = kinds[name]
    kind = kind if isinstance(kind, str) else getattr(kind, "__name__", str(kind))
    if kind == "bool":
        if isinstance(value, str):
            if value not in ("True", "False"):
                raise ValueError(f"{name} must be True or False, got {value!r}")
            return value == "True"
        return bool(value)
    if kind == "int":
        number = float(value)
        if number != int(number):
            raise ValueError(f"{name} must be a whole number, got {value!r}")
        return int(number)
    if kind == "float":
        return float(value)
    return str(value)
