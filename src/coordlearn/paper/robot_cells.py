"""Where were the paper's robots?  The robot-cell study drawn and tabulated for the book.

Reads the committed screens and re-runs of :mod:`coordlearn.experiment.robot_cells`: per map,
every free cell coloured by the best score of the pairs that contain it, the plausible pairs
as lines, the earlier hand-picked candidates marked; beside it the plausible pairs' IL and
JSAL rows next to the paper's.  CL's and IDL's rows chose nothing; :func:`held_out` compares
them afterwards, as the honest test of the choice.
"""

from __future__ import annotations

import tomllib
from collections.abc import Sequence

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from coordlearn.env.domains import Domain, load_domain
from coordlearn.experiment import multiverse as mv
from coordlearn.experiment import robot_cells as rc
from coordlearn.experiment.reporting import paper_tables
from coordlearn.paper import plotting
from coordlearn.paths import data_dir

Pair = tuple[tuple[int, int], tuple[int, int]]

#: The colour of each base's plausible pairs in the figures.
BASE_COLORS = {"identified": "#d62728", "best": "#1f77b4"}
#: How the book names each base of the screen.
BASE_LABELS = {"identified": "first identified", "best": "best of the pooled screen"}
#: The colour of the identified reading's pair (the second identification's choice).
CHOSEN_COLOR = "#ffbf00"


def old_candidates(domain: str) -> list[Pair]:
    """The hand-picked robot-cell candidates of the earlier screens (the map file's pair and
    the first identification's best pairs; ``data/sweep/screen-identified.toml``)."""
    path = data_dir() / "sweep" / "screen-identified.toml"
    raw = tomllib.loads(path.read_text(encoding="utf-8"))
    values = raw.get("factors", {}).get(f"robot_cells.{domain}", [])
    return [((int(a[0]), int(a[1])), (int(b[0]), int(b[1]))) for a, b in values]


def cell_best(table: pd.DataFrame, domain: Domain, objective: str = "mean_z") -> np.ndarray:
    """Per free cell of ``domain``, the best (lowest) score under ``objective`` of the
    screened pairs that contain it (a screen's table, :func:`robot_cells.screen`)."""
    best = np.full(domain.n_cells, np.inf)
    for pair, score in zip(table["pair"], table[objective]):
        for cell in pair:
            s = domain.cell(*cell)
            best[s] = min(best[s], float(score))
    return best


def _centre(cell: tuple[int, int]) -> tuple[float, float]:
    return cell[1] + 0.5, cell[0] + 0.5


def draw_pairs(
    ax: Axes, pairs: Sequence[Pair], color: str, style: str = "-", width: float = 1.6
) -> None:
    """Each pair as a line between its two cells' centres, with a dot on each end."""
    for a, b in pairs:
        (x0, y0), (x1, y1) = _centre(a), _centre(b)
        ax.plot([x0, x1], [y0, y1], style, color=color, lw=width, alpha=0.8, zorder=5)
        ax.plot([x0, x1], [y0, y1], "o", color=color, ms=3.5, zorder=6)


def plot_study(
    domain: str, plausible: pd.DataFrame | None = None, chosen: Pair | None = None
) -> Figure:
    """One panel per base: ``domain``'s cells coloured by the best ``mean_z`` (log scale) of
    the screened pairs that contain them, the base's plausible pairs as lines, the old
    candidates as dashed grey lines with crosses, and ``chosen`` (the identified reading's
    pair) as a thick gold line with stars."""
    dom = load_domain(domain)
    cells = rc.plausible_cells() if plausible is None else plausible
    tall = dom.height / max(dom.width, 1)
    fig, grid = plotting.new_figure(
        3.6 * len(rc.BASES), 1.2 + 3.0 * min(max(tall, 0.8), 1.8), 1, len(rc.BASES)
    )
    axes = grid[0]
    old = old_candidates(domain)
    for ax, base in zip(axes, rc.BASES):
        table, _ = rc.screen(base, domain)
        best = np.log10(cell_best(table, dom))
        plotting.draw_domain(
            ax,
            dom,
            heat=plotting.Heat(best, cmap="viridis_r", label="log10 best mean z", colorbar=True),
            show_robots=False,
            title=f"{domain}, base: {BASE_LABELS[base]}",
        )
        for a, b in old:
            (x0, y0), (x1, y1) = _centre(a), _centre(b)
            ax.plot([x0, x1], [y0, y1], "--", color="#7f7f7f", lw=1.0, zorder=4)
            ax.plot([x0, x1], [y0, y1], "x", color="black", ms=5, zorder=6)
        mine = cells[(cells["base"] == base) & (cells["domain"] == domain)]
        draw_pairs(ax, list(mine["pair"]), BASE_COLORS[base])
        if chosen is not None:
            (x0, y0), (x1, y1) = _centre(chosen[0]), _centre(chosen[1])
            ax.plot([x0, x1], [y0, y1], "-", color=CHOSEN_COLOR, lw=3.2, zorder=7)
            ax.plot([x0, x1], [y0, y1], "*", color=CHOSEN_COLOR, mec="black", ms=11, zorder=8)
    handles = [
        Line2D([], [], color=BASE_COLORS[b], marker="o", label=f"plausible ({BASE_LABELS[b]})")
        for b in rc.BASES
    ] + [Line2D([], [], color="#7f7f7f", ls="--", marker="x", mec="black", label="old candidates")]
    if chosen is not None:
        handles.append(
            Line2D([], [], color=CHOSEN_COLOR, lw=3, marker="*", mec="black", label="identified")
        )
    fig.legend(handles=handles, loc="outside lower center", ncol=4, frameon=False, fontsize=8)
    return fig


def plausible_table(domain: str, plausible: pd.DataFrame | None = None) -> pd.DataFrame:
    """The plausible pairs of ``domain`` (both bases), one row each, with their IL and JSAL
    Reward, Collision and Step at 25 runs (seed 0, ``cells-rerun``), after the paper's row."""
    cells = rc.plausible_cells() if plausible is None else plausible
    mine = cells[cells["domain"] == domain]
    folder = rc.complete_folder(rc.RERUN)
    summary = pd.read_csv(folder / "summary.csv", dtype={"reading_id": str})
    summary = summary[summary["domain"] == domain]
    paper = paper_tables()
    paper = paper[paper["domain"] == domain]
    rows = [_row("paper", "", paper)]
    for _, c in mine.iterrows():
        runs = summary[summary["reading_id"] == c["reading_id"]]
        rows.append(_row(BASE_LABELS[c["base"]], _pair_text(c["pair"]), runs))
    return pd.DataFrame(rows)


def _pair_text(pair: Pair) -> str:
    (a, b), (c, d) = pair
    return f"({a},{b})-({c},{d})"


#: The columns of :func:`plausible_table` per approach (short: the table fits the page).
_COLUMNS = {"reward": "reward", "collision_fraction": "coll.", "steps": "step"}


def _row(base: str, pair: str, rows: pd.DataFrame) -> dict[str, object]:
    out: dict[str, object] = {"base": base, "pair": pair}
    for approach in mv.BASELINES:
        (s,) = [r for _, r in rows.iterrows() if r["approach"] == approach]
        for col, short in _COLUMNS.items():
            out[f"{approach} {short}"] = float(s[col])
    return out


def held_out(summary: pd.DataFrame, domains: Sequence[str] = rc.MAPS) -> pd.DataFrame:
    """Per row of CL1, CL2 and IDL on ``domains`` and column (Reward, Collision, Step) of a
    summary (one reading): ours, the paper's, z (the difference in the paper's half-widths,
    floored as in :mod:`coordlearn.experiment.multiverse`), and whether ours lies within the
    paper's interval (z <= 1) and within the interval and one more (z <= 2).  These rows
    choose nothing: they test the choice."""
    paper = paper_tables()
    rows = []
    for d in domains:
        for a in ("CL1", "CL2", "IDL"):
            ours = summary[(summary["domain"] == d) & (summary["approach"] == a)].iloc[0]
            p = paper[(paper["domain"] == d) & (paper["approach"] == a)].iloc[0]
            for col in mv.COLUMNS:
                unit = max(float(p[mv.CI[col]]), mv.FLOORS[col])
                diff = abs(float(ours[col]) - float(p[col]))
                z = diff / unit if np.isfinite(diff) else mv.Z_MISSING
                rows.append(
                    {
                        "domain": d,
                        "approach": a,
                        "column": col,
                        "ours": float(ours[col]),
                        "paper": float(p[col]),
                        "z": z,
                        "inside": z <= 1.0,
                        "within_two": z <= 2.0,
                    }
                )
    return pd.DataFrame(rows)


__all__ = [
    "BASE_COLORS",
    "BASE_LABELS",
    "CHOSEN_COLOR",
    "cell_best",
    "draw_pairs",
    "held_out",
    "old_candidates",
    "plausible_table",
    "plot_study",
]
