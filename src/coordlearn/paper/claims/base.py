"""What every claim is made of: the :class:`Evidence` it is judged on, the :class:`Threshold`
its margin must pass, and the :class:`Claim` that joins a margin, a threshold, the numbers
behind the verdict and an explanation.  The claims themselves live by subject beside this
module (:mod:`.rewards`, :mod:`.costs`, :mod:`.degrees`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import pandas as pd

from coordlearn.env.domains import LARGE_DOMAINS, SMALL_DOMAINS
from coordlearn.experiment.readings import Reading, get_reading

#: Every map of Tables II and III: the maps of the claims that span both tables.
ALL_MAPS = SMALL_DOMAINS + LARGE_DOMAINS


def cell_value(table: pd.DataFrame, domain: str, approach: str, col: str) -> float:
    """``col`` of the (first) row of ``domain`` and ``approach``, nan when there is none.
    (The claims read a table through :meth:`Evidence.value`, which indexes it once.)"""
    hit = (table["domain"].to_numpy() == domain) & (table["approach"].to_numpy() == approach)
    values = table[col].to_numpy()[hit]
    return float(values[0]) if len(values) else float("nan")


def conflict_cells(domain_name: str, reading: str | Reading = "identified") -> np.ndarray:
    """Cells that lie on a shortest path of robot 1 and on a shortest path of robot 2: where
    the two robots can meet when both take a shortest route (the doorway of HG, the tunnel
    of TTG, ...)."""
    setting = reading if isinstance(reading, Reading) else get_reading(reading)
    dom = setting.domain(domain_name)
    d = dom.distances
    on = []
    for i in (0, 1):
        s, g = dom.starts[i], dom.goals[i]
        on.append(d[s] + d[:, g] == d[s, g])
    return np.flatnonzero(on[0] & on[1])


@dataclass(frozen=True, eq=False)
class Evidence:
    """What a claim is judged on: a summary table shaped like Tables II and III, the learnt
    independent degrees (an empty frame where there are none) and the name of the reading
    both come from (``paper`` for the paper's own tables); ``setting`` is the reading itself
    where it is not one of the named ones (a reading of a sweep), for its robot cells.

    The tables are read, never changed: the claims read thousands of cells per sweep, so the
    lookups below index them once (change a table only before its evidence is made)."""

    table: pd.DataFrame
    degrees: pd.DataFrame
    reading: str
    setting: Reading | None = None
    _shared: dict[str, np.ndarray] = field(default_factory=dict, init=False, repr=False)

    @property
    def where(self) -> str | Reading:
        """The reading whose maps (robot cells) the evidence comes from."""
        return self.setting if self.setting is not None else self.reading

    @cached_property
    def _rows(self) -> dict[tuple[str, str], int]:
        rows: dict[tuple[str, str], int] = {}
        for i, key in enumerate(zip(self.table["domain"], self.table["approach"])):
            rows.setdefault(key, i)  # the first row, as cell_value reads it
        return rows

    @cached_property
    def _columns(self) -> dict[str, np.ndarray]:
        return {str(c): self.table[c].to_numpy() for c in self.table.columns}

    def value(self, domain: str, approach: str, col: str) -> float:
        """:func:`cell_value` of the table: ``col`` of the first row of ``domain`` and
        ``approach``, nan when there is none (a missing column is a KeyError)."""
        values = self._columns[col]
        row = self._rows.get((domain, approach))
        return float("nan") if row is None else float(values[row])

    @cached_property
    def _dependences(self) -> dict[str, pd.Series]:
        xi = self.degrees
        if xi.empty:
            return {}
        own = xi[(xi["approach"] == "IDL") & (xi["robot"] == 1)]
        return {
            str(d): 1.0 - g.set_index("cell")["independent_degree"]
            for d, g in own.groupby("domain", sort=False)
        }

    def dependence(self, domain: str) -> pd.Series | None:
        """Robot 1's dependence 1 - xi per cell of ``domain`` under IDL (Fig. 7), None
        without IDL degrees there."""
        return self._dependences.get(domain)

    def shared_cells(self, domain: str) -> np.ndarray:
        """:func:`conflict_cells` of ``domain`` under the evidence's reading."""
        if domain not in self._shared:
            self._shared[domain] = conflict_cells(domain, self.where)
        return self._shared[domain]


#: A margin within this much of its threshold (relative to the threshold, or absolute below
#: 1) is *at* the threshold: the tables' values are six-digit decimals, whose differences
#: and ratios are off by rounding in the last bits of a float (IDL's 352.8 Q values over
#: JSAL's 7,056 is 0.05 in decimals), so an equality in the numbers is an equality here.
TOLERANCE = 1e-9

#: The comparisons a :class:`Threshold` can make.
RULES = (">", ">=", "<", "<=")


@dataclass(frozen=True)
class Threshold:
    """Where a claim's margin must lie: ``rule`` (``>``, ``>=``, ``<``, ``<=``) ``value``.

    A margin within :data:`TOLERANCE` of ``value`` is at it: it holds for ``>=`` and ``<=``
    and fails for ``>`` and ``<``.  A margin that is not a number (a missing row) fails.
    """

    value: float
    rule: str

    def __post_init__(self) -> None:
        if self.rule not in RULES:
            raise ValueError(f"rule must be one of {', '.join(RULES)}, got {self.rule!r}")

    def at(self, margin: float) -> bool:
        """Whether ``margin`` is at the threshold (within :data:`TOLERANCE`)."""
        return abs(margin - self.value) <= TOLERANCE * max(1.0, abs(self.value))

    def holds(self, margin: float) -> bool:
        """Whether a claim whose margin is ``margin`` holds."""
        if np.isnan(margin):
            return False
        if self.at(margin):
            return self.rule in (">=", "<=")
        return margin > self.value if self.rule.startswith(">") else margin < self.value

    def __str__(self) -> str:
        return f"{self.rule} {self.value:g}"


@dataclass(frozen=True)
class Claim:
    """One statement of Section V: where it is made, the criterion that checks it, and the
    check itself as one number and one threshold: the claim holds when its ``margin`` on the
    evidence satisfies its :class:`Threshold` (the same threshold for chapter 8's verdicts,
    the explanation and the multiverse's robust shares and specification curves).  ``label``
    says what the margin is; ``numbers`` gives the numbers behind the verdict and ``explain``
    a short explanation of it, both computed from the same evidence."""

    key: str
    text: str
    where: str
    criterion: str
    label: str
    margin: Callable[[Evidence], float]
    threshold: Threshold
    numbers: Callable[[Evidence], str]
    explain: Callable[[Evidence], str]
    #: The claim rests on the independent degrees of Fig. 7, which the paper does not
    #: publish: it can be checked on our readings only.
    needs_degrees: bool = False

    def holds(self, e: Evidence) -> bool:
        """The verdict: the margin on ``e`` against the threshold."""
        return self.threshold.holds(float(self.margin(e)))

    def check(self, e: Evidence) -> tuple[bool, str]:
        """The verdict and the numbers behind it."""
        return self.holds(e), self.numbers(e)


#: A margin or the numbers behind it, computed on the maps given (the claims that span both
#: tables, judged on one table's maps: ``SPANNING`` of each subject module).
OnMaps = Callable[[Evidence, tuple[str, ...]], float | str]


def lowest(values: list[float]) -> float:
    """The smallest value, or nan when one is missing (Python's ``min`` would depend on
    where the nan is)."""
    return float("nan") if any(np.isnan(v) for v in values) else float(min(values))


def highest(values: list[float]) -> float:
    """The largest value, or nan when one is missing."""
    return float("nan") if any(np.isnan(v) for v in values) else float(max(values))


def fmt_list(items: list[str], empty: str) -> str:
    """The items joined by semicolons, or ``empty`` when there are none."""
    return "; ".join(items) if items else empty
