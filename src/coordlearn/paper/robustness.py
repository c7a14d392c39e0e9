"""How robust is the reproduction? The multiverse's screens, scored and drawn for the book.

Reads a sweep's output folder (``data/sweep/<screen>/``: ``readings.csv``, ``summary.csv``)
and scores every reading against the paper's baseline rows with the objectives of
:mod:`coordlearn.experiment.multiverse`.  For a one-at-a-time screen, :func:`factor_effects`
says how far each single change moves the fit from the base reading.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from coordlearn.experiment import multiverse as mv
from coordlearn.paper import plotting
from coordlearn.paths import data_dir


def sweep_dir(name: str) -> Path:
    """The committed output folder of a sweep (``data/sweep/<name>``)."""
    return data_dir() / "sweep" / name


def screen_scores(name: str, folder: str | Path | None = None) -> pd.DataFrame:
    """Every reading of a screen with its scores and ranks under each objective, best
    (lowest ``mean_z``) first, with the reading's ``name``."""
    where = Path(folder) if folder is not None else sweep_dir(name)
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
    where = Path(folder) if folder is not None else sweep_dir(name)
    readings = pd.read_csv(where / "readings.csv", keep_default_na=False)
    hit = readings.loc[readings["name"] == reading, "reading_id"]
    if hit.empty:
        raise KeyError(f"no reading named {reading!r} in {where}")
    rid = hit.iloc[0]
    summary = pd.read_csv(where / "summary.csv")
    m = mv.misfits(summary[summary["reading_id"] == rid])
    cols = ["domain", "approach", "column", "ours", "paper", "z"]
    return m.nlargest(n, "z")[cols].reset_index(drop=True)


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


def score_curve(table: pd.DataFrame, marks: dict[str, str], width: float = 7.0) -> Figure:
    """A specification curve of the fit: every reading's score under each objective, each
    objective's readings sorted from best to worst, with the named readings marked."""
    fig, axes = plotting.new_figure(width, 2.6, 1, len(mv.OBJECTIVES))
    for ax, objective in zip(axes[0], mv.OBJECTIVES):
        ordered = table.sort_values(objective.key).reset_index(drop=True)
        x = np.arange(1, len(ordered) + 1)
        ax.plot(x, ordered[objective.key], ".", color="#7f7f7f", ms=4)
        for name, color in marks.items():
            hit = ordered.index[ordered["name"] == name]
            if len(hit):
                i = int(hit[0])
                ax.plot(x[i], ordered.loc[i, objective.key], "o", color=color, ms=6, label=name)
        ax.set_yscale("log")
        ax.set_title(objective.key)
        ax.set_xlabel("rank")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("misfit (log scale)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), frameon=False)
    return fig


__all__ = ["factor_effects", "score_curve", "screen_scores", "sweep_dir", "worst_rows"]
