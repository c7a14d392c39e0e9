"""Which of the paper's claims survive the multiverse? Verdicts across a sweep's readings.

A sweep on all 45 cells of Tables II and III (``coordlearn sweep``, e.g.
``data/sweep/tables-identified.toml``) gives, per reading, a table shaped like the paper's and
the independent degrees of IDL and CL.  Every claim of Section V (:data:`claims.CLAIMS`) is
judged on each reading exactly as chapter 8 judges it on the two named readings; here the
verdicts are counted:

* :func:`robust_shares`: per claim, the share of readings under which it holds (the *robust
  share*; over the plausible set it is the issue's measure of how much a claim hinges on the
  open points);
* :func:`shares_by_level`: the same share per value of each factor (which choices flip it);
* :func:`flips`: for a one-at-a-time screen, the single changes that flip a claim's verdict
  from the base reading's;
* :func:`table_ranges`: per table row and column, our range over the readings against the
  paper's value, and whether the paper's value lies inside it;
* :data:`MARGINS` and :func:`margins`: for the headline claims, how far each reading is from
  the claim's threshold (the y axis of a specification curve, Simonsohn, Simmons & Nelson
  2020).

Only readings with all 45 cells are judged (a reading that misses one cell is left out).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from coordlearn.env.domains import LARGE_DOMAINS, SMALL_DOMAINS
from coordlearn.experiment.manifest import verified
from coordlearn.experiment.readings import Reading, reading_from_row
from coordlearn.experiment.reporting import paper_tables
from coordlearn.experiment.run_rows import read_summary
from coordlearn.experiment.run_store import cell_degrees
from coordlearn.learners import approach_names
from coordlearn.paper.claims import CLAIMS, Claim, Evidence, get_claim

#: The columns of Tables II and III that a reading's range is given for.
TABLE_COLUMNS = ("reward", "collision_fraction", "steps", "states", "q_values")


def load_sweep(folder: str | Path) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """A sweep's ``readings.csv``, ``summary.csv`` and independent degrees per cell
    (:func:`coordlearn.experiment.run_store.cell_degrees`; an empty frame when the sweep has no
    IDL or CL cells)."""
    where = verified(folder)  # the readings too, before they are read
    readings = pd.read_csv(where / "readings.csv", dtype={"reading_id": str}, keep_default_na=False)
    summary = read_summary(where)  # read once: the degrees are joined to it by run key
    return readings, summary, cell_degrees(where, summary)


def whole_readings(summary: pd.DataFrame) -> list[str]:
    """The reading ids of ``summary`` that hold every cell of the paper's tables (nine maps x
    every registered approach of the paper), in the file's order."""
    paper = paper_tables()
    wanted = {(d, a) for d, a in zip(paper["domain"], paper["approach"])}
    wanted &= {(d, a) for d in SMALL_DOMAINS + LARGE_DOMAINS for a in approach_names()}
    out = []
    for rid, g in summary.groupby("reading_id", sort=False):
        if wanted <= set(zip(g["domain"], g["approach"])):
            out.append(str(rid))
    return out


def evidence(
    readings: pd.DataFrame, summary: pd.DataFrame, degrees: pd.DataFrame
) -> dict[str, Evidence]:
    """Per whole reading (by id): its table, its degrees and the reading itself, as chapter
    8's claims take them."""
    rows = readings.set_index("reading_id")
    out: dict[str, Evidence] = {}
    for rid in whole_readings(summary):
        table = summary[summary["reading_id"] == rid].drop(columns="reading_id")
        xi = (
            degrees[degrees["reading_id"] == rid].drop(columns="reading_id")
            if not degrees.empty
            else pd.DataFrame()
        )
        setting = reading_from_row(rows.loc[rid].to_dict(), name=str(rows.loc[rid, "name"]))
        out[rid] = Evidence(table.reset_index(drop=True), xi.reset_index(drop=True), rid, setting)
    return out


def verdicts(found: Mapping[str, Evidence]) -> pd.DataFrame:
    """One row per (reading, claim): ``holds`` and the numbers behind the verdict."""
    rows = []
    for rid, e in found.items():
        for claim in CLAIMS:
            ok, why = claim.check(e)
            rows.append({"reading_id": rid, "claim": claim.key, "holds": bool(ok), "numbers": why})
    return pd.DataFrame(rows, columns=["reading_id", "claim", "holds", "numbers"])


def robust_shares(table: pd.DataFrame, ids: Sequence[str] | None = None) -> pd.DataFrame:
    """Per claim (in :data:`CLAIMS`' order): the readings judged, how many the claim holds
    under, and that share, over ``ids`` (default every reading of ``table``)."""
    t = table if ids is None else table[table["reading_id"].isin(list(ids))]
    g = t.groupby("claim", sort=False)["holds"]
    out = pd.DataFrame({"readings": g.size(), "holds": g.sum().astype(int)})
    out["share"] = out["holds"] / out["readings"]
    order = [c.key for c in CLAIMS if c.key in out.index]
    return out.loc[order].reset_index()


def shares_by_level(
    table: pd.DataFrame, readings: pd.DataFrame, factors: Sequence[str]
) -> pd.DataFrame:
    """Per claim, factor (a column of ``readings.csv``) and value: the readings with that
    value and the share of them under which the claim holds.  A factor whose share moves
    much between its values is one the claim hinges on."""
    merged = table.merge(readings[["reading_id", *factors]], on="reading_id")
    parts = []
    for factor in factors:
        g = merged.groupby(["claim", factor], sort=False)["holds"]
        part = pd.DataFrame({"readings": g.size(), "share": g.mean()}).reset_index()
        parts.append(part.rename(columns={factor: "level"}).assign(factor=factor))
    out = pd.concat(parts, ignore_index=True)
    out["level"] = out["level"].astype(str)
    return out[["claim", "factor", "level", "readings", "share"]]


def flips(table: pd.DataFrame, readings: pd.DataFrame, base: str) -> pd.DataFrame:
    """For a one-at-a-time screen: per claim, its verdict under the base reading (by name)
    and the readings (single changes, by name) under which the verdict is the other one."""
    names = readings.set_index("reading_id")["name"]
    t = table.assign(name=table["reading_id"].map(names))
    rows = []
    for claim in CLAIMS:
        c = t[t["claim"] == claim.key]
        if c.empty:
            continue
        at_base = c.loc[c["name"] == base, "holds"]
        if at_base.empty:
            raise KeyError(f"no reading named {base!r} among the judged readings")
        ref = bool(at_base.iloc[0])
        other = c.loc[c["holds"] != ref, "name"].tolist()
        rows.append(
            {
                "claim": claim.key,
                "at base": "holds" if ref else "fails",
                "flipped by": len(other),
                "of": len(c) - 1,
                "changes that flip it": "; ".join(other),
            }
        )
    return pd.DataFrame(rows)


def table_ranges(
    summary: pd.DataFrame,
    ids: Sequence[str],
    columns: Sequence[str] = TABLE_COLUMNS,
) -> pd.DataFrame:
    """Per row (map, approach) of Tables II and III and column: the paper's value, our lowest
    and highest value over the readings ``ids``, and whether the paper's value lies in that
    range (``inside``; the paper's own interval counts, so a value just outside our range
    but within its published half-width is inside)."""
    paper = paper_tables()
    ours = summary[summary["reading_id"].isin(list(ids))]
    rows = []
    for (d, a), g in ours.groupby(["domain", "approach"], sort=False):
        p = paper[(paper["domain"] == d) & (paper["approach"] == a)]
        if p.empty:
            continue
        for col in columns:
            value = float(p[col].iloc[0])
            if not np.isfinite(value):
                continue
            ci = f"{col.replace('_fraction', '')}_ci95"
            half = float(p[ci].iloc[0]) if ci in p and np.isfinite(p[ci].iloc[0]) else 0.0
            low, high = float(g[col].min()), float(g[col].max())
            rows.append(
                {
                    "domain": d,
                    "approach": a,
                    "column": col,
                    "paper": value,
                    "low": low,
                    "high": high,
                    "inside": bool(low - half <= value <= high + half),
                }
            )
    return pd.DataFrame(rows)


# .................................................................. specification curves


@dataclass(frozen=True)
class Margin:
    """A headline claim as a number per reading: the claim's own margin and threshold
    (:class:`claims.Claim`), so that a reading's margin and its verdict always agree."""

    source: Claim

    @property
    def claim(self) -> str:
        return self.source.key

    @property
    def label(self) -> str:
        return self.source.label

    @property
    def threshold(self) -> float:
        return self.source.threshold.value

    @property
    def rule(self) -> str:
        """The claim holds when its margin is ``rule threshold`` (``> 0``, ``< 0.05``)."""
        return str(self.source.threshold)

    def value(self, e: Evidence) -> float:
        return float(self.source.margin(e))

    def holds(self, value: float) -> bool:
        return self.source.threshold.holds(value)


#: The three headline claims of the issue as margins.
MARGINS: tuple[Margin, ...] = tuple(
    Margin(get_claim(key)) for key in ("idl_near_jsal", "idl_beats_cl", "idl_q_share")
)


def margins(found: Mapping[str, Evidence], names: Mapping[str, str]) -> pd.DataFrame:
    """Per reading and headline claim: the margin's value and whether the claim holds."""
    rows = []
    for rid, e in found.items():
        for m in MARGINS:
            v = m.value(e)
            rows.append(
                {
                    "reading_id": rid,
                    "name": names.get(rid, rid),
                    "claim": m.claim,
                    "value": v,
                    "holds": m.holds(v),
                }
            )
    return pd.DataFrame(rows)


def get_margin(claim: str) -> Margin:
    for m in MARGINS:
        if m.claim == claim:
            return m
    raise KeyError(
        f"no margin for {claim!r}; the headline claims are {', '.join(m.claim for m in MARGINS)}"
    )


def setting(readings: pd.DataFrame, rid: str) -> Reading:
    """The reading of a sweep's ``readings.csv`` with this id."""
    row = readings.set_index("reading_id").loc[rid]
    return reading_from_row(row.to_dict(), name=str(row["name"]))


__all__ = [
    "MARGINS",
    "Margin",
    "TABLE_COLUMNS",
    "evidence",
    "flips",
    "get_margin",
    "load_sweep",
    "margins",
    "robust_shares",
    "setting",
    "shares_by_level",
    "table_ranges",
    "verdicts",
    "whole_readings",
]
