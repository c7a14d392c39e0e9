"""Ours beside the paper's: Tables II and III side by side, and the headline rewards.

The committed results live in ``data/results/<reading>/`` (written by ``coordlearn
reproduce``; where they are absent, a classroom version, :mod:`coordlearn.paper.classroom`);
the paper's numbers in ``src/coordlearn/data/paper/reported_tables.csv``.  Section V's claims,
checked on the same tables, are :mod:`coordlearn.paper.claims`; the identification study's
tables are read by :mod:`coordlearn.experiment.identify`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from coordlearn.env.domains import LARGE_DOMAINS, SMALL_DOMAINS
from coordlearn.experiment.manifest import verified
from coordlearn.experiment.reporting import paper_tables
from coordlearn.paper.claims.base import cell_value
from coordlearn.paper.classroom import results_dir

READING_NAMES = ("literal", "identified")


def load_summary(reading: str, folder: str | Path | None = None) -> pd.DataFrame:
    """The ``summary.csv`` of a reading (by default the committed one)."""
    return pd.read_csv(verified(Path(folder or results_dir(reading))) / "summary.csv")


def load_degrees(reading: str, folder: str | Path | None = None) -> pd.DataFrame:
    return pd.read_csv(verified(Path(folder or results_dir(reading))) / "independent_degrees.csv")


def _pm(value: float, half: float, digits: int = 2) -> str:
    if not np.isfinite(value):
        return "n/a"
    if not np.isfinite(half):
        return f"{value:.{digits}f}"
    return f"{value:.{digits}f} ± {half:.{digits}f}"


def _count(value: float) -> str:
    """A count as printed in the tables: whole numbers as integers (``49``, ``283,024``),
    means over runs with two decimals."""
    if not np.isfinite(value):
        return "n/a"
    return f"{value:,.0f}" if float(value).is_integer() else f"{value:,.2f}"


def side_by_side(
    summaries: dict[str, pd.DataFrame], domains: tuple[str, ...], measure: str
) -> pd.DataFrame:
    """One row per (domain, approach): the paper's ``measure`` and ours under each reading.

    ``measure`` is ``reward``, ``collision_fraction``, ``steps`` or ``q_values`` (the counts
    have no interval).
    """
    ci = {
        "reward": "reward_ci95",
        "collision_fraction": "collision_ci95",
        "steps": "steps_ci95",
    }.get(measure)
    paper = paper_tables()
    paper = paper[paper["domain"].isin(domains)]
    rows = []
    for _, p in paper.iterrows():
        row = {"domain": p["domain"], "approach": p["approach"]}
        sources = {"paper": paper}
        sources.update(summaries)
        for name, table in sources.items():
            hit = table[(table["domain"] == p["domain"]) & (table["approach"] == p["approach"])]
            if hit.empty:
                row[name] = "n/a"
                continue
            h = hit.iloc[0]
            if ci is None:
                row[name] = _count(float(h[measure]))
            else:
                row[name] = _pm(float(h[measure]), float(h[ci]))
        rows.append(row)
    return pd.DataFrame(rows)


def headline(
    summaries: dict[str, pd.DataFrame], approaches: tuple[str, ...] = ("IL", "IDL", "JSAL")
) -> pd.DataFrame:
    """Per domain, the reward of each approach: the paper's and ours under each reading."""
    paper = paper_tables()
    rows = []
    for d in SMALL_DOMAINS + LARGE_DOMAINS:
        row: dict[str, object] = {"domain": d}
        for a in approaches:
            row[f"{a} paper"] = cell_value(paper, d, a, "reward")
            for name, table in summaries.items():
                row[f"{a} {name}"] = cell_value(table, d, a, "reward")
        rows.append(row)
    return pd.DataFrame(rows)
