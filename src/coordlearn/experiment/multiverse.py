"""Which readings fit the paper's baselines? Objectives, their agreement, and the plausible set.

The multiverse (:mod:`coordlearn.experiment.sweep`) runs many readings of the open points on
the 18 IL and JSAL cells of Tables II and III.  IL and JSAL are textbook learners, so their
rows are evidence about the environment the paper ran; CL's and IDL's rows are never read
here.  The earlier identification study (:mod:`coordlearn.experiment.identify`) capped every
misfit at 10 paper intervals, so that most misfits saturated and a reading whose robots
wander (HG IL Step 49 against 12.5) could still win.  The objectives here hide no hopeless
row:

* ``mean_z``: the mean over the 54 values (18 rows x Reward, Collision, Step) of
  z = |ours - paper| / max(paper's 95% half-width, floor), with no cap;
* ``pooled_z``: the same with both intervals, z = |ours - paper| / sqrt(paper^2 + ours^2)
  (half-widths, the paper's floored), so that our own run-to-run spread counts too;
* ``worst_row``: the largest of the 18 rows' mean z (a reading is as good as its worst row).

A row whose Step is undefined (no episode in which both robots arrived) counts as
:data:`Z_MISSING` = 100 intervals, far above any misfit that a reading could be forgiven.
Floors (0.1 for Reward and Step, 0.01 for Collision) stand in for intervals printed as 0.00.

The **plausible set** is every reading that no objective separates from the best by more than
the objective's noise, measured by re-running the best readings with a second master seed
(:func:`score_noise`: the change that nine re-run readings in ten stay within).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from coordlearn.env.domains import LARGE_DOMAINS, SMALL_DOMAINS
from coordlearn.experiment.reporting import paper_tables

BASELINES = ("IL", "JSAL")
COLUMNS = ("reward", "collision_fraction", "steps")
CI = {"reward": "reward_ci95", "collision_fraction": "collision_ci95", "steps": "steps_ci95"}
FLOORS = {"reward": 0.1, "collision_fraction": 0.01, "steps": 0.1}
#: The misfit of an undefined value (Step when no episode had both robots arrive), in
#: intervals: far above any plausible misfit, so a hopeless row can never hide.
Z_MISSING = 100.0


def misfits(summary: pd.DataFrame, paper: pd.DataFrame | None = None) -> pd.DataFrame:
    """One row per (reading, domain, approach, column) of the baselines: ours, the paper's,
    both half-widths, and the two z values of the module docstring.

    ``summary`` has the columns of ``summary.csv`` plus ``reading_id`` (a sweep's summary).
    """
    paper = paper_tables() if paper is None else paper
    paper = paper[paper["approach"].isin(BASELINES)]
    ours = summary[summary["approach"].isin(BASELINES)]
    merged = ours.merge(paper, on=["domain", "approach"], suffixes=("", "_paper"))
    parts = []
    for col in COLUMNS:
        unit = np.maximum(merged[f"{CI[col]}_paper"].to_numpy(), FLOORS[col])
        mine = merged[CI[col]].fillna(0.0).to_numpy()
        diff = (merged[col] - merged[f"{col}_paper"]).abs().to_numpy()
        z = np.where(np.isfinite(diff), diff / unit, Z_MISSING)
        pooled = np.where(np.isfinite(diff), diff / np.sqrt(unit**2 + mine**2), Z_MISSING)
        parts.append(
            pd.DataFrame(
                {
                    "reading_id": merged["reading_id"],
                    "domain": merged["domain"],
                    "approach": merged["approach"],
                    "column": col,
                    "ours": merged[col],
                    "paper": merged[f"{col}_paper"],
                    "ours_ci95": merged[CI[col]],
                    "paper_ci95": merged[f"{CI[col]}_paper"],
                    "z": z,
                    "pooled_z": pooled,
                }
            )
        )
    return pd.concat(parts, ignore_index=True)


@dataclass(frozen=True)
class Objective:
    """A way to score a reading's fit to the baselines (lower is better)."""

    key: str
    text: str
    score: Callable[[pd.DataFrame], float]  # the misfits of one reading -> its score


def _mean_z(m: pd.DataFrame) -> float:
    return float(m["z"].mean())


def _pooled_z(m: pd.DataFrame) -> float:
    return float(m["pooled_z"].mean())


def _worst_row(m: pd.DataFrame) -> float:
    return float(m.groupby(["domain", "approach"])["z"].mean().max())


OBJECTIVES: tuple[Objective, ...] = (
    Objective("mean_z", "mean misfit in units of the paper's interval, no cap", _mean_z),
    Objective("pooled_z", "mean misfit in units of both intervals, no cap", _pooled_z),
    Objective(
        "worst_row",
        "the worst row's mean misfit (a reading is as good as its worst row)",
        _worst_row,
    ),
)


def scores(
    misfit: pd.DataFrame,
    domains: Sequence[str] | None = None,
    objectives: Sequence[Objective] = OBJECTIVES,
) -> pd.DataFrame:
    """One row per reading: its score under each objective (columns named by key) and its
    rank (``rank_<key>``, 1 = best), on all baseline rows or on those of ``domains``.

    A reading that lacks one of the rows is not scored (it was not run on every cell)."""
    m = misfit if domains is None else misfit[misfit["domain"].isin(domains)]
    expected = m.groupby(["domain", "approach", "column"]).ngroups
    rows = []
    for rid, g in m.groupby("reading_id", sort=False):
        if len(g) != expected:
            continue
        rows.append({"reading_id": rid, **{o.key: o.score(g) for o in objectives}})
    table = pd.DataFrame(rows, columns=["reading_id", *(o.key for o in objectives)])
    for o in objectives:
        table[f"rank_{o.key}"] = table[o.key].rank(method="min").astype(int)
    return table


def rank_agreement(
    table: pd.DataFrame, top: int = 20, objectives: Sequence[Objective] = OBJECTIVES
) -> pd.DataFrame:
    """Spearman's rank correlation between every two objectives, over the readings in
    either's top ``top``: do the objectives agree on which readings fit best?"""
    keys = [o.key for o in objectives]
    out = pd.DataFrame(index=keys, columns=keys, dtype=float)
    for a in keys:
        for b in keys:
            best = table[(table[f"rank_{a}"] <= top) | (table[f"rank_{b}"] <= top)]
            rho = stats.spearmanr(best[a], best[b]).statistic if len(best) > 2 else np.nan
            out.loc[a, b] = 1.0 if a == b else float(rho)
    return out


def cross_validate(
    misfit: pd.DataFrame, objectives: Sequence[Objective] = OBJECTIVES
) -> pd.DataFrame:
    """Choose on one half of the maps, judge on the other: per objective and direction, the
    reading that fits best on the first half, its score and rank on the second, and the
    score of the second half's own best (what the choice costs)."""
    rows = []
    halves = {"small": SMALL_DOMAINS, "large": LARGE_DOMAINS}
    for train, test in (("small", "large"), ("large", "small")):
        fit, check = (
            scores(misfit, halves[train], objectives),
            scores(misfit, halves[test], objectives),
        )
        for o in objectives:
            chosen = fit.loc[fit[o.key].idxmin(), "reading_id"]
            held = check.set_index("reading_id").loc[chosen]
            rows.append(
                {
                    "objective": o.key,
                    "chosen on": train,
                    "judged on": test,
                    "reading_id": chosen,
                    "score there": float(held[o.key]),
                    "rank there": int(held[f"rank_{o.key}"]),
                    "best there": float(check[o.key].min()),
                    "readings": len(check),
                }
            )
    return pd.DataFrame(rows)


#: The share of re-run readings whose score change the noise covers (:func:`score_noise`).
NOISE_QUANTILE = 0.9


def score_changes(
    first: pd.DataFrame, second: pd.DataFrame, objectives: Sequence[Objective] = OBJECTIVES
) -> pd.DataFrame:
    """Per reading scored under both master seeds: its score under each and the absolute
    change (``<key>_change``)."""
    both = first.merge(second, on="reading_id", suffixes=("", "_2"))
    if both.empty:
        raise ValueError("no reading was scored under both seeds")
    for o in objectives:
        both[f"{o.key}_change"] = (both[o.key] - both[f"{o.key}_2"]).abs()
    return both


def score_noise(
    first: pd.DataFrame,
    second: pd.DataFrame,
    objectives: Sequence[Objective] = OBJECTIVES,
    quantile: float = NOISE_QUANTILE,
) -> dict[str, float]:
    """Per objective, what a second master seed changes in a reading's score: the
    ``quantile`` of the absolute changes over the readings scored under both (the best
    readings, re-run).  A score difference must exceed it before it means anything.

    Not the largest change (``quantile=1``): one reading whose robots sometimes never
    arrive changes its score by hundreds of intervals between seeds, and its change would
    make every reading "plausible".  Nine readings in ten (the default) is a rule of this
    reproduction; the book shows every change beside it."""
    both = score_changes(first, second, objectives)
    return {o.key: float(both[f"{o.key}_change"].quantile(quantile)) for o in objectives}


def plausible(
    table: pd.DataFrame, noise: dict[str, float], objectives: Sequence[Objective] = OBJECTIVES
) -> pd.DataFrame:
    """The plausible set: every reading within ``noise`` of the best under every objective."""
    keep = np.ones(len(table), dtype=bool)
    for o in objectives:
        keep &= (table[o.key] - table[o.key].min()).to_numpy() <= noise[o.key]
    return table[keep].sort_values(objectives[0].key).reset_index(drop=True)


__all__ = [
    "OBJECTIVES",
    "Objective",
    "Z_MISSING",
    "cross_validate",
    "misfits",
    "plausible",
    "rank_agreement",
    "NOISE_QUANTILE",
    "score_changes",
    "score_noise",
    "scores",
]
