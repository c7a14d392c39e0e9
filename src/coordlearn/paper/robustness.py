"""How robust is the reproduction? The multiverse's screens, scored and drawn for the book.

Reads a sweep's output folder (``data/sweep/<screen>/``: ``readings.csv``, ``summary.csv``)
and scores every reading against the paper's baseline rows with the objectives of
:mod:`coordlearn.experiment.multiverse`.  For a one-at-a-time screen, :func:`factor_effects`
says how far each single change moves the fit from the base reading.
"""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from coordlearn.experiment import multiverse as mv
from coordlearn.experiment.manifest import verified
from coordlearn.experiment.readings import MAP_FIELDS, READINGS, resolve
from coordlearn.paper import plotting, robust_claims
from coordlearn.paths import data_dir

#: The sweep the book's verdicts rest on: the plausible set rebuilt with the robot cells of
#: the exhaustive screen (:mod:`coordlearn.experiment.robot_cells`, ``data/sweep/plausible-cells``).
#: ``data/sweep/plausible`` is the set before that study, which chapter 10 compares with it.
VERDICT_SWEEP = "plausible-cells"


def sweep_dir(name: str) -> Path:
    """The committed output folder of a sweep (``data/sweep/<name>``)."""
    return data_dir() / "sweep" / name


def screen_scores(name: str, folder: str | Path | None = None) -> pd.DataFrame:
    """Every reading of a screen with its scores and ranks under each objective, best
    (lowest ``mean_z``) first, with the reading's ``name``."""
    where = verified(Path(folder) if folder is not None else sweep_dir(name))
    summary = pd.read_csv(where / "summary.csv")
    readings = pd.read_csv(where / "readings.csv", keep_default_na=False)
    table = mv.scores(mv.misfits(summary))
    table = table.merge(readings[["reading_id", "name"]], on="reading_id")
    return table.sort_values(["mean_z", "name"]).reset_index(drop=True)


def worst_rows(
    name: str, reading: str, n: int = 3, folder: str | Path | None = None
) -> pd.DataFrame:
    """The ``n`` baseline rows and columns where one reading of a screen (by name) fits the
    paper least: ours beside the paper's, and the misfit z."""
    where = verified(Path(folder) if folder is not None else sweep_dir(name))
    readings = pd.read_csv(where / "readings.csv", keep_default_na=False)
    hit = readings.loc[readings["name"] == reading, "reading_id"]
    if hit.empty:
        raise KeyError(f"no reading named {reading!r} in {where}")
    rid = hit.iloc[0]
    summary = pd.read_csv(where / "summary.csv")
    m = mv.misfits(summary[summary["reading_id"] == rid])
    cols = ["domain", "approach", "column", "ours", "paper", "z"]
    return m.nlargest(n, "z")[cols].reset_index(drop=True)


def cross_validation(summary: pd.DataFrame, table: pd.DataFrame) -> pd.DataFrame:
    """:func:`multiverse.cross_validate` of a screen's summary, with the chosen reading's
    name (from ``table``, a :func:`screen_scores` table) and short column names."""
    cv = mv.cross_validate(mv.misfits(summary))
    label = "label" if "label" in table else "name"
    cv = cv.merge(
        table[["reading_id", label]].rename(columns={label: "name"}), on="reading_id", how="left"
    )
    cv = cv.rename(
        columns={
            "name": "reading",
            "rank there": "rank",
            "score there": "score",
            "best there": "best",
            "chosen on": "on",
        }
    )
    return cv[["objective", "on", "reading", "rank", "score", "best"]]


def factor_effects(table: pd.DataFrame, base: str) -> pd.DataFrame:
    """For a one-at-a-time screen: per changed open point (the part of a reading's name
    before ``=``), the best and the worst change of ``mean_z`` from the base reading over
    its values, with the values that give them (negative: the change fits better)."""
    ref = float(table.loc[table["name"] == base, "mean_z"].iloc[0])
    rows = []
    changed = table[table["name"] != base].assign(
        factor=lambda t: t["name"].str.split("=", n=1).str[0],
        value=lambda t: t["name"].str.split("=", n=1).str[1],
        change=lambda t: t["mean_z"] - ref,
    )
    for factor, g in changed.groupby("factor", sort=False):
        best, worst = g.loc[g["change"].idxmin()], g.loc[g["change"].idxmax()]
        rows.append(
            {
                "open point": factor,
                "best value": best["value"],
                "best change": float(best["change"]),
                "worst value": worst["value"],
                "worst change": float(worst["change"]),
            }
        )
    return pd.DataFrame(rows).sort_values("best change").reset_index(drop=True)


def score_curve(
    table: pd.DataFrame,
    marks: dict[str, str],
    width: float = 7.0,
    labels: dict[str, str] | None = None,
) -> Figure:
    """A specification curve of the fit: every reading's score under each objective, each
    objective's readings sorted from best to worst, with the named readings marked (name ->
    colour, e.g. :func:`coordlearn.paper.plotting.reading_color`; ``labels`` gives a legend
    entry other than the name)."""
    fig, axes = plotting.new_figure(width, 2.6, 1, len(mv.OBJECTIVES))
    for ax, objective in zip(axes[0], mv.OBJECTIVES):
        ordered = table.sort_values(objective.key).reset_index(drop=True)
        x = np.arange(1, len(ordered) + 1)
        (every,) = ax.plot(x, ordered[objective.key], ".", color=plotting.reading_color("other"))
        every.set_markersize(4)  # pragma: no mutate
        for name, color in marks.items():
            hit = ordered.index[ordered["name"] == name]
            if len(hit):
                i = int(hit[0])
                label = (labels or {}).get(name, name)
                (mark,) = ax.plot(
                    x[i], ordered.loc[i, objective.key], "o", color=color, label=label
                )
                mark.set_markersize(6)  # pragma: no mutate
        ax.set_yscale("log")
        ax.set_title(objective.key)
        ax.set_xlabel("rank")
        ax.grid(alpha=0.3)  # pragma: no mutate
    axes[0, 0].set_ylabel("misfit (log scale)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    legend = fig.legend(handles, labels, loc="outside lower center", ncol=len(labels))
    legend.set_frame_on(False)  # pragma: no mutate
    return fig


class SweepClaims(NamedTuple):
    """A sweep on all 45 cells, judged: its readings and summary, the evidence per whole
    reading, every claim's verdict per reading and the headline claims' margins."""

    readings: pd.DataFrame
    summary: pd.DataFrame
    evidence: dict[str, robust_claims.Evidence]
    verdicts: pd.DataFrame
    margins: pd.DataFrame


def sweep_claims(name: str, folder: str | Path | None = None) -> SweepClaims:
    """Read a committed sweep (``data/sweep/<name>``) and judge every claim on each of its
    whole readings (:mod:`coordlearn.paper.robust_claims`)."""
    readings, summary, degrees = robust_claims.load_sweep(folder or sweep_dir(name))
    found = robust_claims.evidence(readings, summary, degrees)
    names = dict(zip(readings["reading_id"], readings["name"]))
    return SweepClaims(
        readings,
        summary,
        found,
        robust_claims.verdicts(found),
        robust_claims.margins(found, names),
    )


def margin_summary(claims: SweepClaims) -> pd.DataFrame:
    """Per headline claim: its threshold, the lowest and highest margin over the readings,
    and the share of readings under which it holds."""
    rows = []
    for m in robust_claims.MARGINS:
        g = claims.margins[claims.margins["claim"] == m.claim]
        rows.append(
            {
                "claim": m.claim,
                "holds if": m.rule,
                "lowest": float(g["value"].min()),
                "highest": float(g["value"].max()),
                "share": float(g["holds"].mean()),
            }
        )
    return pd.DataFrame(rows)


def robust_share_column(claims: pd.DataFrame, sweep: str) -> pd.Series:
    """For a table with one row per claim in :data:`claims.CLAIMS`' order (chapter 8's
    :func:`claims.claims_report`), the share of a committed sweep's whole readings under
    which each claim holds, as text ("0.93")."""
    judged = sweep_claims(sweep)
    share = robust_claims.robust_shares(judged.verdicts).set_index("claim")["share"]
    keys = [c.key for c in robust_claims.CLAIMS]
    if len(claims) != len(keys):
        raise ValueError(f"expected one row per claim ({len(keys)}), got {len(claims)}")
    return pd.Series([f"{share[k]:.2f}" for k in keys], index=claims.index)


def factor_columns(readings: pd.DataFrame) -> pd.DataFrame:
    """A sweep's ``readings.csv`` with its ``robot_cells`` and ``blocked_cells`` JSON split
    into one column per domain (``robot_cells.<DOMAIN>``: the pair as text;
    ``blocked_cells.<DOMAIN>``: the blocked cells as text; "map" for the map file's own)."""
    out = readings.copy()
    for key in (k for k in MAP_FIELDS if k in readings.columns):
        cells = readings[key].map(_map_cells)
        out = out.drop(columns=key)
        for d in sorted({d for c in cells for d in c}):
            out[f"{key}.{d}"] = cells.map(lambda c, d=d: json.dumps(c[d]) if d in c else "map")
    return out


def _map_cells(text: object) -> dict[str, object]:
    # a map field of readings.csv: JSON by domain, empty (or missing) for the map files' own
    return json.loads(text) if isinstance(text, str) and text else {}


#: How the book names a factor of a map: ``robot_cells.SUNY`` -> "SUNY cells".
_MAP_WORDS = {"robot_cells": "cells", "blocked_cells": "blocked cells"}


def factor_words(factor: str) -> str:
    """A factor's short name: the open point's field, or "SUNY cells" / "MIT blocked cells"."""
    group, _, rest = factor.partition(".")
    if group in _MAP_WORDS:
        return f"{rest} {_MAP_WORDS[group]}"
    return factor.split(".")[-1]


def _compact(level: object) -> str:
    # a level as short text: robot cells "[[0, 0], [7, 5]]" as "[[0,0],[7,5]]"
    return str(level).replace(", ", ",")


def hinges(claims: SweepClaims, min_readings: int = 3) -> pd.DataFrame:
    """Per claim: its share over the sweep's readings and the factor it hinges on most, the
    one whose values move the share most (:func:`robust_claims.shares_by_level`, values held
    by at least ``min_readings`` readings), with the lowest and highest share over its values."""
    table = factor_columns(claims.readings)
    varying = [
        c
        for c in table.columns
        if c not in ("reading_id", "name") and table[c].astype(str).nunique() > 1
    ]
    levels = robust_claims.shares_by_level(claims.verdicts, table, varying)
    levels = levels[levels["readings"] >= min_readings]
    share = robust_claims.robust_shares(claims.verdicts).set_index("claim")
    rows = []
    for c in robust_claims.CLAIMS:
        g = levels[levels["claim"] == c.key]
        row: dict[str, object] = {"claim": c.key, "share": float(share.loc[c.key, "share"])}
        swing = g.groupby("factor", sort=False)["share"].agg(lambda x: x.max() - x.min())
        if not g.empty and swing.max() == 0:
            row.update({"hinges most on": "nothing", "lowest": "", "highest": ""})
        elif not g.empty:
            factor = str(swing.idxmax())
            f = g[g["factor"] == factor]
            low, high = f.loc[f["share"].idxmin()], f.loc[f["share"].idxmax()]
            row.update(
                {
                    "hinges most on": factor_words(factor),
                    "lowest": f"{low['share']:.2f} ({_compact(low['level'])})",
                    "highest": f"{high['share']:.2f} ({_compact(high['level'])})",
                }
            )
        rows.append(row)
    return pd.DataFrame(rows)


def noise_table(
    noise: dict[str, float], table: pd.DataFrame, changes: pd.DataFrame | None = None
) -> pd.DataFrame:
    """Per objective: its noise (:func:`multiverse.score_noise`), the largest change of a
    re-run reading's score (from ``changes``, :func:`multiverse.score_changes`, if given),
    the best score of ``table`` and how many readings lie within the noise of it."""
    rows = []
    for o in mv.OBJECTIVES:
        best = float(table[o.key].min())
        row: dict[str, object] = {"objective": o.key, "noise": noise[o.key]}
        if changes is not None:
            row["largest change"] = float(changes[f"{o.key}_change"].max())
        row["best"] = best
        row["within"] = int((table[o.key] - best <= noise[o.key]).sum())
        rows.append(row)
    return pd.DataFrame(rows)


def plausible_table(judged: SweepClaims) -> pd.DataFrame:
    """Per claim: its robust share over the plausible set (``judged``) and what it hinges
    on (:func:`hinges`, with short column names)."""
    out = hinges(judged)
    return out.rename(columns={"hinges most on": "hinges on", "lowest": "low", "highest": "high"})


def row_ranges(judged: SweepClaims, column: str = "reward") -> pd.DataFrame:
    """Per row (map, approach) of Tables II and III: the paper's value of ``column``, our
    lowest and highest over the sweep's whole readings, and whether the paper's lies inside:
    ``yes`` inside our range, ``by the paper's interval`` outside it but within the paper's
    own 95% half-width of it, ``no`` otherwise."""
    ranges = robust_claims.table_ranges(judged.summary, list(judged.evidence), (column,))
    out = ranges.drop(columns="column")
    strictly = (out["low"] <= out["paper"]) & (out["paper"] <= out["high"])
    out["inside"] = np.where(
        strictly, "yes", np.where(out["inside"], "by the paper's interval", "no")
    )
    return out


#: A claim is *robust* when it holds under at least this share of the plausible readings,
#: and *fails throughout* when under at most 1 - this share (a rule of this reproduction).
#: A fraction, compared with the fraction of whole counts: in floats 1 - 0.9 is
#: 0.09999999999999998, so 3 of 30 readings (0.1) was not "at most 10%" while 27 of 30 was
#: "at least 90%".
ROBUST = Fraction(9, 10)


def robust_verdict(holds: int, readings: int) -> str:
    """``robust``, ``fails throughout`` or ``hinges on a guess`` for a claim that holds under
    ``holds`` of ``readings`` readings (:data:`ROBUST`, in exact fractions)."""
    if readings < 1:
        raise ValueError(f"a verdict needs at least one reading, got {readings}")
    share = Fraction(int(holds), int(readings))
    if share >= ROBUST:
        return "robust"
    if share <= 1 - ROBUST:
        return "fails throughout"
    return "hinges on a guess"


def _settle(factor: str) -> str:
    # what would fix the open point that a claim hinges on
    if factor == "nothing":
        return "the paper's rules for several open points together"
    if factor.endswith(" blocked cells"):
        return f"which free cells the paper's {factor.split()[0]} map lacks"
    if factor.endswith(" cells"):
        return f"the robots' start cells on {factor.split()[0]} (not in the paper)"
    if resolve(factor).invented:
        return f"whether the paper's runs had any {factor} (an invented rule)"
    return f"the paper's rule for {factor}"


def conclusion(judged: SweepClaims) -> pd.DataFrame:
    """Per claim, in plain words: its robust share, whether it is robust, fails throughout
    or hinges on a guess (:func:`robust_verdict`), and what evidence would settle it."""
    table = hinges(judged)
    counts = robust_claims.robust_shares(judged.verdicts).set_index("claim")
    rows = []
    for _, r in table.iterrows():
        share = float(r["share"])
        factor = str(r.get("hinges most on", "nothing"))
        c = counts.loc[r["claim"]]
        word = robust_verdict(int(c["holds"]), int(c["readings"]))
        if word == "robust":
            settle = "nothing more: it holds across the readings"
        elif word == "fails throughout":
            settle = "not the open points we vary: the authors' code, or rules the text omits"
        else:
            settle = _settle(factor)
        rows.append(
            {
                "claim": r["claim"],
                "robust share": share,
                "verdict": word,
                "what would settle it": settle,
            }
        )
    return pd.DataFrame(rows)


def before_after(before: SweepClaims, after: SweepClaims) -> pd.DataFrame:
    """Per claim: its robust share and verdict (:func:`robust_verdict`) across two sweeps'
    readings, ``before`` and ``after`` (chapter 10: the plausible set before and after the
    robot-cell study)."""
    rows = []
    sides = {
        "before": robust_claims.robust_shares(before.verdicts).set_index("claim"),
        "after": robust_claims.robust_shares(after.verdicts).set_index("claim"),
    }
    for c in robust_claims.CLAIMS:
        row: dict[str, object] = {"claim": c.key}
        for side, shares in sides.items():
            got = shares.loc[c.key]
            row[f"share {side}"] = float(got["share"])
            row[f"verdict {side}"] = robust_verdict(int(got["holds"]), int(got["readings"]))
        rows.append(row)
    return pd.DataFrame(rows)


def claim_table(sides: dict[str, SweepClaims]) -> pd.DataFrame:
    """Per claim: for each one-at-a-time sweep (by its base reading's name), the verdict
    under the base reading and the share of the sweep's readings under which it holds."""
    out = pd.DataFrame({"claim": [c.key for c in robust_claims.CLAIMS]})
    for base, claims in sides.items():
        v = claims.verdicts
        names = claims.readings.set_index("reading_id")["name"]
        at_base = v[v["reading_id"].map(names) == base].set_index("claim")["holds"]
        share = robust_claims.robust_shares(v).set_index("claim")["share"]
        out[base] = out["claim"].map(at_base.map({True: "holds", False: "fails"}))
        out[f"{base} share"] = out["claim"].map(share)
    return out


def range_counts(sides: dict[str, SweepClaims]) -> pd.DataFrame:
    """Per column of Tables II and III: how many of the paper's values lie in our range
    over each sweep's readings (:func:`robust_claims.table_ranges`)."""
    parts, sizes = {}, None
    for base, claims in sides.items():
        ranges = robust_claims.table_ranges(claims.summary, list(claims.evidence))
        by_column = ranges.groupby("column", sort=False)["inside"]
        parts[base] = by_column.sum().astype(int)
        sizes = by_column.size()  # the paper's values per column (the same for every sweep)
    out = pd.DataFrame(parts).reset_index(names="column")
    out["of"] = out["column"].map(sizes).astype(int)
    return out


def departures(readings: pd.DataFrame, base: str) -> dict[str, list[str]]:
    """Per reading of a sweep's ``readings.csv`` (by id): the fields in which it departs from
    the reading named ``base`` (open points as ``group.name``, robot cells as
    ``robot_cells.<DOMAIN>`` and ``blocked_cells.<DOMAIN>``); ``base`` is a reading of the
    sweep or, if the sweep does not hold it, one of the named readings (``literal``,
    ``identified``)."""
    rows = readings.set_index("reading_id")
    ref = rows.loc[rows["name"] == base]
    if not ref.empty:
        ref_row = ref.iloc[0]
    elif base in READINGS:
        ref_row = pd.Series(READINGS[base].fields())
    else:
        raise KeyError(f"no reading named {base!r} in the sweep")
    known = set(READINGS["literal"].fields()) - set(MAP_FIELDS)  # the open points' columns
    fields = [c for c in rows.columns if c in known]
    maps = [k for k in MAP_FIELDS if k in rows.columns]
    out: dict[str, list[str]] = {}
    for rid, row in rows.iterrows():
        changed = [f for f in fields if str(row[f]) != str(ref_row[f])]
        for key in maps:
            own, ref_cells = _map_cells(row[key]), _map_cells(ref_row.get(key, ""))
            changed += [
                f"{key}.{d}"
                for d in sorted(set(own) | set(ref_cells))
                if own.get(d) != ref_cells.get(d)
            ]
        out[str(rid)] = changed
    return out


def changes_from(readings: pd.DataFrame, rid: str, base: str = "identified") -> list[str]:
    """The open points (``name = value``) in which one reading of ``readings`` departs from
    the named reading ``base``, robot cells as ``CIT cells = [[r, c], [r, c]]`` and blocked
    cells as ``MIT blocked cells = [[r, c]]``."""
    row = readings.set_index("reading_id").loc[rid]
    out = []
    for field in departures(readings[readings["reading_id"] == rid], base)[rid]:
        group, _, domain = field.partition(".")
        if group in MAP_FIELDS:
            cells = _map_cells(row[group])
            own = "the map file" if group == "robot_cells" else "none"
            out.append(f"{factor_words(field)} = {cells.get(domain, own)}")
        else:
            out.append(f"{field.split('.', 1)[-1]} = {row[field]}")
    return out


def _spec_rows(
    table: pd.DataFrame, readings: pd.DataFrame, margin: robust_claims.Margin, base: str
) -> tuple[pd.DataFrame, dict[str, list[str]], list[str]]:
    rows = table[table["claim"] == margin.claim].sort_values(["value", "name"])
    rows = rows.reset_index(drop=True)
    changed = departures(readings, base)
    # the open points in the order of readings.csv (by group), then the robot cells
    seen = {f for rid in rows["reading_id"] for f in changed[rid]}
    order = [c for c in readings.columns if c in seen]
    return rows, changed, order + sorted(seen - set(order))


#: Inches per open point in the lower panel of a specification curve: room for its labels.
SPEC_ROW = 0.19


def _draw_spec_curve(
    fig: Figure | Any,
    rows: pd.DataFrame,
    changed: dict[str, list[str]],
    used: list[str],
    margin: robust_claims.Margin,
    base: str,
    title: str,
) -> None:
    top, bottom = fig.subplots(
        2, 1, sharex=True, gridspec_kw={"height_ratios": [2.4, SPEC_ROW * max(len(used), 1)]}
    )
    x = np.arange(len(rows))
    colors = np.where(rows["holds"], HOLDS_COLOR, FAILS_COLOR)
    dots = top.scatter(x, rows["value"], c=colors)
    dots.set(sizes=[14], zorder=3)  # pragma: no mutate
    at_base = rows.index[rows["name"] == base]
    if len(at_base):
        i = int(at_base[0])
        ring = top.scatter([i], [rows.loc[i, "value"]], label=base)
        ring.set(sizes=[60], facecolors="none", edgecolors="black", zorder=4)  # pragma: no mutate
        top.legend(loc="best", frameon=False)  # pragma: no mutate
    rule = top.axhline(margin.threshold)
    rule.set(color="black", linewidth=0.8, linestyle="--")  # pragma: no mutate
    top.set_title(title)
    top.set_ylabel("margin")
    top.grid(alpha=0.3)  # pragma: no mutate
    for j, field in enumerate(used):
        hits = [k for k, rid in enumerate(rows["reading_id"]) if field in changed[rid]]
        cells = bottom.scatter(hits, [j] * len(hits), marker="s")
        cells.set(sizes=[8], color="#4a4a4a")  # pragma: no mutate
    bottom.set_yticks(range(len(used)), [f.split(".", 1)[-1] for f in used])
    bottom.tick_params(axis="y", labelsize=9)  # pragma: no mutate
    bottom.set_ylim(-0.5, max(len(used), 1) - 0.5)  # one empty row when no field departs
    bottom.invert_yaxis()
    bottom.set_xlabel(f"readings, sorted by the margin ({len(rows)})")
    bottom.grid(alpha=0.2)  # pragma: no mutate


def spec_curve(
    table: pd.DataFrame,
    readings: pd.DataFrame,
    margin: robust_claims.Margin,
    base: str,
    width: float = 7.0,
) -> Figure:
    """A specification curve of one headline claim (Simonsohn, Simmons & Nelson 2020): every
    reading's margin (:func:`robust_claims.margins`), sorted, coloured by the verdict, with the
    claim's threshold; below it, which open points each reading changes from ``base``."""
    rows, changed, used = _spec_rows(table, readings, margin, base)
    fig = Figure(figsize=(width, 2.4 + SPEC_ROW * max(len(used), 1)), layout="constrained")
    _draw_spec_curve(fig, rows, changed, used, margin, base, f"{margin.claim}: {margin.label}")
    return fig


def spec_curves(
    table: pd.DataFrame,
    readings: pd.DataFrame,
    base: str,
    margins: tuple[robust_claims.Margin, ...] = robust_claims.MARGINS,
    width: float = 7.0,
) -> Figure:
    """:func:`spec_curve` of each headline claim, one figure with panels (a), (b), ...
    (one figure, so that one caption speaks for all of them)."""
    parts = [_spec_rows(table, readings, m, base) for m in margins]
    heights = [2.4 + 0.35 + SPEC_ROW * max(len(used), 1) for _, _, used in parts]
    fig = Figure(figsize=(width, sum(heights)), layout="constrained")
    subfigs = fig.subfigures(len(margins), 1, squeeze=False, height_ratios=heights)[:, 0]
    for k, (sub, m, (rows, changed, used)) in enumerate(zip(subfigs, margins, parts)):
        title = f"({chr(ord('a') + k)}) {m.claim}: {m.label}"
        _draw_spec_curve(sub, rows, changed, used, m, base, title)
    return fig


#: Colours of a specification curve: the claim holds, the claim fails.
HOLDS_COLOR = "#2ca02c"
FAILS_COLOR = "#bbbbbb"


__all__ = [
    "SweepClaims",
    "ROBUST",
    "robust_verdict",
    "changes_from",
    "claim_table",
    "conclusion",
    "cross_validation",
    "departures",
    "range_counts",
    "robust_share_column",
    "row_ranges",
    "margin_summary",
    "noise_table",
    "plausible_table",
    "sweep_claims",
    "factor_columns",
    "factor_effects",
    "hinges",
    "score_curve",
    "screen_scores",
    "spec_curve",
    "spec_curves",
    "sweep_dir",
    "worst_rows",
]
