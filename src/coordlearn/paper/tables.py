"""The book's tables: :func:`md_table`, how every chapter writes a DataFrame as a Markdown
table, and the tables that chapters 6 and 7 (small and large domains) share: our results beside
the paper's, per domain and approach, built from the summaries of
:mod:`coordlearn.paper.compare`.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pandas as pd

from coordlearn.env.domains import Domain
from coordlearn.experiment.readings import Reading, get_reading
from coordlearn.experiment.reporting import paper_tables
from coordlearn.learners import approach_names
from coordlearn.paper import classroom
from coordlearn.paper.compare import READING_NAMES, side_by_side

#: The interval column of each measure of Tables II and III.
CI = {"reward": "reward_ci95", "collision_fraction": "collision_ci95", "steps": "steps_ci95"}
COUNTS = {"states": "States", "actions": "Actions", "q_values": "Q values"}


def md_table(frame: pd.DataFrame, floatfmt: str | dict[str, str] = "{:.4g}", index: bool = False):
    """A DataFrame as a Markdown table (an IPython ``Markdown`` object).

    myst-nb renders it as a table of the book (``nb_render_markdown_format: myst``); nbval
    compares its text.  ``floatfmt`` is a format string for every float column, or a dict of
    format strings per column.
    """
    from IPython.display import Markdown

    df = frame.reset_index() if index else frame
    cols = [str(c) for c in df.columns]

    def fmt(col: str, v: object) -> str:
        if isinstance(v, (float, np.floating)):
            if math.isnan(v):
                return "–"
            f = floatfmt.get(col, "{:.4g}") if isinstance(floatfmt, dict) else floatfmt
            return f.format(v)
        return str(v).replace("|", "\\|").replace("\n", " ")

    lines = [
        "| " + " | ".join(c.replace("|", "\\|") for c in cols) + " |",
        "|" + "|".join("---" for _ in cols) + "|",
    ]
    for row in df.itertuples(index=False):
        lines.append("| " + " | ".join(fmt(c, v) for c, v in zip(cols, row)) + " |")
    if classroom.active():  # the chapter shows classroom numbers: every table says so
        lines += ["", f"*{classroom.label()}*"]
    return Markdown("\n".join(lines))


def departures(
    reading: Reading, domains: tuple[str, ...] | None = None, maps_only: bool = False
) -> str:
    """The reading's departures from the literal one as a Markdown list; with ``domains``,
    only the general ones and those about these domains (a departure about one map starts
    with its name and a colon); ``maps_only`` drops the general ones."""
    maps = set(reading.robot_cells)
    keep = []
    for d in reading.departures:
        head = d.split(":")[0]
        about_map = head in maps
        if maps_only and not about_map:
            continue
        if domains is None or not about_map or head in domains:
            keep.append(f"- {d}")
    return "\n".join(keep)


def counts_table(summaries: dict[str, pd.DataFrame], domains: tuple[str, ...]) -> pd.DataFrame:
    """One column per count (States, Actions, Q values), each cell "paper / literal /
    identified" (whole numbers as integers)."""
    sources = ["paper", *summaries]
    out: pd.DataFrame | None = None
    for col, name in COUNTS.items():
        t = side_by_side(summaries, domains, col)
        t[f"{name}: {' / '.join(sources)}"] = t[sources].agg(" / ".join, axis=1)
        t = t.drop(columns=sources)
        out = t if out is None else out.merge(t, on=["domain", "approach"])
    assert out is not None
    return out


def agreement(summaries: dict[str, pd.DataFrame], domains: tuple[str, ...]) -> pd.DataFrame:
    """Per reading and approach, in how many of the domains our Reward, Collision and Step
    differ from the paper's by at most the sum of the two 95% half-widths (a missing value
    counts as a disagreement)."""
    paper = paper_tables()
    p = paper[paper["domain"].isin(domains)].set_index(["domain", "approach"])
    rows = []
    for reading, summary in summaries.items():
        ours = summary.set_index(["domain", "approach"]).loc[p.index]
        for approach in approach_names(paper_only=True):
            sel = p.index.get_level_values("approach") == approach
            row: dict[str, object] = {"reading": reading, "approach": approach}
            for measure, ci in CI.items():
                diff = (ours.loc[sel, measure] - p.loc[sel, measure]).abs()
                ok = diff <= ours.loc[sel, ci].fillna(0) + p.loc[sel, ci]
                row[measure] = f"{int(ok.sum())} of {int(sel.sum())}"
            rows.append(row)
    return pd.DataFrame(rows)


def claims_long(claims: pd.DataFrame, readings: tuple[str, ...] = READING_NAMES) -> pd.DataFrame:
    """One row per claim and source (the paper's table, then each reading) of a
    :func:`coordlearn.paper.claims.evaluate_claims` table."""
    rows = []
    for c in claims.to_dict("records"):
        for source in ("paper", *readings):
            first = source == "paper"
            rows.append(
                {
                    "claim (criterion)": f"{c['claim']} ({c['criterion']})" if first else "",
                    "on": source,
                    "verdict": c[source],
                    "numbers": c[f"{source}_numbers"],
                }
            )
    return pd.DataFrame(rows)


def _cell(domain: Domain, s: int) -> str:
    return f"({domain.coords[s, 0]}, {domain.coords[s, 1]})"


def robot_cells_table(domains: tuple[str, ...]) -> pd.DataFrame:
    """The maps as each reading uses them: free cells, each robot's start and goal as
    (row, column), and each robot's shortest path in moves."""
    rows = []
    for name in domains:
        for reading in READING_NAMES:
            d = get_reading(reading).domain(name)
            (s1, s2), (g1, g2) = d.starts, d.goals
            cell = functools.partial(_cell, d)
            rows.append(
                {
                    "domain": name,
                    "reading": reading,
                    "free cells N": d.n_cells,
                    "R1: start → goal": f"{cell(s1)} → {cell(g1)}",
                    "R2: start → goal": f"{cell(s2)} → {cell(g2)}",
                    "shortest paths": f"{d.distances[s1, g1]}, {d.distances[s2, g2]}",
                }
            )
    return pd.DataFrame(rows)
