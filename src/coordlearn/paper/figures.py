"""The paper's Figs. 5 to 7 from the committed results, each with a table of its numbers.

Every generator reads the CSV files of ``data/results/<reading>/`` (written by ``coordlearn
reproduce``; see :mod:`coordlearn.experiment.reporting` for their formats) and returns
``(figure, table)``: a matplotlib ``Figure`` built without pyplot and a pandas ``DataFrame``
of the numbers the figure shows.

* :func:`fig5`: learning curves (reward per episode, mean over runs) of the five approaches;
* :func:`fig6`: the most frequent one-step transitions of each robot near HG's doorway in the
  sampled episodes of the last 2,000;
* :func:`fig7`: robot 1's dependence ``1 - xi`` as a heat map on each map.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.patches import FancyArrowPatch

from coordlearn.env.domains import SMALL_DOMAINS
from coordlearn.experiment.manifest import verified
from coordlearn.experiment.readings import get_reading
from coordlearn.learners import approach_names, get_spec
from coordlearn.paper import classroom, plotting
from coordlearn.paper.compare import READING_NAMES, load_degrees, results_dir

#: The paper's five approaches, in the order of Tables II and III (from the registry).
APPROACHES = approach_names(paper_only=True)
#: Episodes at which :func:`fig5`'s table reads the curves.
CHECKPOINTS = (500, 1000, 2000, 5000, 10000)
#: HG's doorway, (row, column).
HG_DOORWAY = (2, 2)


def _folder(reading: str, folders: dict[str, str | Path] | None) -> Path:
    return Path((folders or {}).get(reading) or results_dir(reading))


def _cell_name(domain, s: int) -> str:
    r, c = domain.coords[s]
    return f"({int(r)}, {int(c)})"


# --------------------------------------------------------------------------- Fig. 5


def approach_color(name: str) -> str:
    """The colour of a registered approach in every figure."""
    return get_spec(name).color


def load_curves(reading: str, folder: str | Path | None = None) -> pd.DataFrame:
    """The ``curves.csv`` of a reading: mean reward per bin of episodes (``episode`` is the
    last episode of its bin)."""
    return pd.read_csv(verified(Path(folder or results_dir(reading))) / "curves.csv")


def window_column(reading: str) -> str:
    """The name of :func:`fig5`'s column of the averaged last episodes ("last 2000" at the
    paper's protocol)."""
    return f"last {classroom.size_of(reading).window}"


#: The approaches that the paper's claims about the learning curves compare (IDL with JSAL
#: and CL): a zoomed panel's y axis is fitted to them, and IL, far below on most maps, is
#: noted at the panel's edge when it falls outside.
ZOOM_FOCUS = ("CL1", "CL2", "IDL", "JSAL")


def _draw_curves(ax, curves: pd.DataFrame, dom: str, approaches: Sequence[str], first: int) -> None:
    """The learning curves of one map from episode ``first`` on; from a later episode (a zoom)
    the y axis is fitted to the curves of :data:`ZOOM_FOCUS`."""
    low, high, means = np.inf, -np.inf, {}
    for a in approaches:
        c = curves[(curves["domain"] == dom) & (curves["approach"] == a)].sort_values("episode")
        c = c[c["episode"] > first]
        if c.empty:
            continue
        ax.plot(c["episode"], c["reward"], lw=1.1, label=a, **plotting.approach_line(a))
        means[a] = float(c["reward"].mean())
        if a in ZOOM_FOCUS or not set(ZOOM_FOCUS) & set(approaches):
            low, high = min(low, float(c["reward"].min())), max(high, float(c["reward"].max()))
    if first and np.isfinite(low):
        pad = 0.08 * max(high - low, 0.5)
        ax.set_ylim(low - pad, high + pad)
        outside = [a for a, m in means.items() if not low - pad <= m <= high + pad]
        for k, a in enumerate(outside):
            below = means[a] < low
            ax.annotate(
                f"{a} {'below' if below else 'above'}: {means[a]:.1f}",
                xy=(0.01, 0.03 + 0.12 * k if below else 0.97 - 0.12 * k),
                xycoords="axes fraction",
                ha="left",
                va="bottom" if below else "top",
                fontsize=8,
                color=plotting.approach_line(a)["color"],
                bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.85),
                zorder=5,
            )
    ax.grid(alpha=0.3)


def fig5(
    domains: Sequence[str] = SMALL_DOMAINS,
    readings: Sequence[str] = READING_NAMES,
    approaches: Sequence[str] = APPROACHES,
    checkpoints: Sequence[int] = CHECKPOINTS,
    folders: dict[str, str | Path] | None = None,
    width: float = 7.5,
    panel_height: float = 2.4,
    zoom: bool = True,
) -> tuple[Figure, pd.DataFrame]:
    """Learning curves: one row of panels per reading, one panel per domain; with ``zoom``,
    under each row a second one of the averaged last episodes (the last 2,000 at the paper's
    protocol), whose y axis is fitted to them so that the gaps the claims are about show.

    Returns the figure and a table with one row per (reading, domain, approach) and one
    column per checkpoint episode (the mean reward of the bin of episodes ending there; the
    checkpoints that the runs reach), plus ``last 2000`` (:func:`window_column`), the mean of
    the bins over the averaged last episodes.
    """
    per_reading = 2 if zoom else 1
    heights = [panel_height, 0.8 * panel_height] if zoom else [panel_height]
    fig, axes = _curve_axes(width, heights, len(readings), len(domains))
    letters = "abcdefghij"
    rows = []
    for i, reading in enumerate(readings):
        curves = load_curves(reading, _folder(reading, folders))
        last_episode = int(curves["episode"].max())
        window = classroom.size_of(reading).window
        for j, dom in enumerate(domains):
            panel = letters[j] if len(domains) > 1 else letters[3]
            ax = axes[per_reading * i, j]
            _draw_curves(ax, curves, dom, approaches, 0)
            ax.set_title(f"({panel}) {dom}, {reading}")
            ax.axhline(0.0, color="black", lw=0.5, alpha=0.5)
            if j == 0:
                ax.set_ylabel("reward per episode")
            if zoom:
                ax.axvspan(last_episode - window, last_episode, color="#dddddd", alpha=0.5, lw=0)
                low = axes[per_reading * i + 1, j]
                _draw_curves(low, curves, dom, approaches, last_episode - window)
                low.set_title(f"({panel}) {dom}, {reading}: the last {window:,}", fontsize=9)
                if j == 0:
                    low.set_ylabel("reward (zoom)")
            axes[per_reading * i + per_reading - 1, j].set_xlabel("episode")
            for a in approaches:
                c = curves[(curves["domain"] == dom) & (curves["approach"] == a)]
                if c.empty:
                    continue
                row: dict[str, object] = {"reading": reading, "domain": dom, "approach": a}
                for e in checkpoints:
                    if e > last_episode:
                        continue
                    hit = c[c["episode"] == e]
                    row[str(e)] = float(hit["reward"].iloc[0]) if len(hit) else float("nan")
                tail = c[c["episode"] > last_episode - window]
                row[f"last {window}"] = float(tail["reward"].mean())
                rows.append(row)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), frameon=False)
    return fig, pd.DataFrame(rows)


def _curve_axes(
    width: float, heights: list[float], n_readings: int, n_domains: int
) -> tuple[Figure, np.ndarray]:
    ratios = heights * n_readings
    fig = Figure(figsize=(width, sum(ratios) + 0.4), layout="constrained")
    axes = fig.subplots(
        len(ratios), n_domains, squeeze=False, gridspec_kw={"height_ratios": ratios}
    )
    return fig, axes


# --------------------------------------------------------------------------- Fig. 6


def load_transitions(reading: str, folder: str | Path | None = None) -> pd.DataFrame:
    """The committed ``transitions.csv`` of a reading (see reporting.transitions_frame)."""
    return pd.read_csv(verified(Path(folder or results_dir(reading))) / "transitions.csv")


def transition_counts(moves: pd.DataFrame, area: np.ndarray) -> pd.DataFrame:
    """From a ``transitions.csv`` table (one domain and approach): each robot's moves between
    two different cells of ``area``, and the collisions (``robot`` 0) on a cell of ``area``.

    Columns: ``robot`` (1, 2 or 0 for a collision), ``from_cell``, ``to_cell``, ``count``.
    """
    inside = moves["from_cell"].isin(area) & moves["to_cell"].isin(area)
    walk = (moves["robot"] > 0) & (moves["from_cell"] != moves["to_cell"])
    keep = inside & (walk | (moves["robot"] == 0))
    return moves.loc[keep, ["robot", "from_cell", "to_cell", "count"]].reset_index(drop=True)


def fig6(
    reading: str = "identified",
    approaches: Sequence[str] = ("IL", "CL1", "IDL", "JSAL"),
    radius: int = 2,
    top: int = 5,
    top_collisions: int = 3,
    folder: str | Path | None = None,
    width: float = 6.5,
    labels: bool = False,
) -> tuple[Figure, pd.DataFrame]:
    """HG: each robot's ``top`` most frequent one-step transitions among the cells within
    ``radius`` grid steps of the doorway, over the sampled episodes (50 per run of the last
    2,000), one panel per approach; an arrow's width grows with its count; circles mark the
    ``top_collisions`` cells where most sampled episodes ended in a collision (circle area
    grows with the count).  ``labels`` also writes each count beside its arrow (crowded at
    the doorway: the returned table holds them).

    Returns the figure and a table with one row per drawn transition or collision cell:
    approach, robot (``R1``, ``R2`` or ``both`` for a collision), from, to, count, the count
    per 100 sampled episodes, and the sampled episodes of the approach.
    """
    dom = get_reading(reading).domain("HG")
    door = dom.cell(*HG_DOORWAY)
    area = np.flatnonzero(dom.distances[door] <= radius)
    moves_all = load_transitions(reading, folder)
    moves_all = moves_all[moves_all["domain"] == "HG"]
    ncols = 2 if len(approaches) > 2 else len(approaches)
    nrows = -(-len(approaches) // ncols)
    fig, axes = plotting.new_figure(width, nrows * (width / ncols + 0.35), nrows, ncols)
    axes = axes.reshape(1, -1)
    rows = []
    letters = "abcd"
    for k, (ax, a) in enumerate(zip(axes[0], approaches)):
        t = moves_all[moves_all["approach"] == a]
        n_ep = int(t["episodes"].iloc[0])
        counts = transition_counts(t, area)
        shade = np.full(dom.n_cells, np.nan)
        shade[area] = 0.0
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PendingDeprecationWarning)
            plotting.draw_domain(
                ax, dom, heat=plotting.Heat(shade, "Greys", 0.0, 4.0), title=f"({letters[k]}) {a}"
            )
        for robot in (1, 2):
            c = counts[counts["robot"] == robot].nlargest(top, "count")
            biggest = float(c["count"].max()) if len(c) else 1.0
            for _, row in c.iterrows():
                s, u, n = int(row["from_cell"]), int(row["to_cell"]), int(row["count"])
                (r0, c0), (r1, c1) = dom.coords[s], dom.coords[u]
                # Offset the two robots' arrows to either side of the line between the cells.
                # (the side is fixed per edge, not per direction, so that robot 1's and
                # robot 2's moves along one edge never overlap).
                # A robot's moves in the two directions of one edge sit at two distances.
                dx, dy = int(c1 - c0), int(r1 - r0)
                reverse = dx < 0 or (dx == 0 and dy < 0)
                if reverse:
                    dx, dy = -dx, -dy
                off = (0.28 if reverse else 0.1) * (1 if robot == 1 else -1)
                px, py = -dy * off, dx * off
                p = (c0 + 0.5 + px, r0 + 0.5 + py)
                q = (c1 + 0.5 + px, r1 + 0.5 + py)
                color = plotting.ROBOT_COLORS[robot - 1]
                ax.add_patch(
                    FancyArrowPatch(
                        p,
                        q,
                        arrowstyle="-|>",
                        mutation_scale=14,
                        color=color,
                        lw=1.0 + 3.0 * n / biggest,
                        zorder=6,
                        shrinkA=3,
                        shrinkB=3,
                    )
                )
                if labels:
                    # The count sits beside its arrow, on the side away from the edge's centre
                    # line, and further along for the outer arrow, so no label covers an arrow.
                    side = (abs(off) + 0.15) / abs(off)
                    along = 0.3  # from the arrow's own start: opposite arrows get opposite ends
                    ax.text(
                        p[0] + along * (q[0] - p[0]) + px * (side - 1.0),
                        p[1] + along * (q[1] - p[1]) + py * (side - 1.0),
                        str(n),
                        color=color,
                        fontsize=7,
                        ha="center",
                        va="center",
                        zorder=8,
                        bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.8),
                    )
                rows.append(
                    {
                        "approach": a,
                        "robot": f"R{robot}",
                        "from": _cell_name(dom, s),
                        "to": _cell_name(dom, u),
                        "count": n,
                        "per 100 episodes": 100.0 * n / n_ep,
                        "episodes": n_ep,
                    }
                )
        coll = counts[counts["robot"] == 0].nlargest(top_collisions, "count")
        for _, row in coll.iterrows():
            s, n = int(row["from_cell"]), int(row["count"])
            r0, c0 = dom.coords[s]
            ax.scatter(
                [c0 + 0.5],
                [r0 + 0.5],
                s=60 + 1500 * n / n_ep,
                facecolors="none",
                edgecolors="black",
                linewidths=1.2,
                zorder=9,
            )
            rows.append(
                {
                    "approach": a,
                    "robot": "both",
                    "from": _cell_name(dom, s),
                    "to": "collision",
                    "count": n,
                    "per 100 episodes": 100.0 * n / n_ep,
                    "episodes": n_ep,
                }
            )
    return fig, pd.DataFrame(rows)


# --------------------------------------------------------------------------- Fig. 7


def fig7(
    readings: Sequence[str] = READING_NAMES,
    domains: Sequence[str] = SMALL_DOMAINS,
    approach: str = "IDL",
    robot: int = 1,
    folders: dict[str, str | Path] | None = None,
    width: float = 7.5,
) -> tuple[Figure, pd.DataFrame]:
    """Robot ``robot``'s dependence ``1 - xi`` (final xi, mean over runs) as a heat map on
    each map: one row of panels per reading, one panel per domain, one colour scale.

    Returns the figure and a table with one row per (reading, domain, cell): row, col and
    ``dependence`` (``1 - xi``).
    """
    frames = []
    for reading in readings:
        xi = load_degrees(reading, _folder(reading, folders))
        g = xi[(xi["approach"] == approach) & (xi["robot"] == robot) & xi["domain"].isin(domains)]
        g = g.assign(reading=reading, dependence=1.0 - g["independent_degree"])
        frames.append(g[["reading", "domain", "cell", "row", "col", "dependence"]])
    table = pd.concat(frames, ignore_index=True)
    vmax = max(float(table["dependence"].max()), 1e-6)
    doms = {d: get_reading(readings[0]).domain(d) for d in domains}
    ratios = [doms[d].width for d in domains]
    unit = (width - 0.9) / (sum(ratios) + 0.6 * len(domains))
    height = len(readings) * (max(doms[d].height for d in domains) * unit + 0.45)
    fig = Figure(figsize=(width, height), layout="constrained")
    axes = fig.subplots(
        len(readings), len(domains), squeeze=False, gridspec_kw={"width_ratios": ratios}
    )
    letters = "abcdefghij"
    mappable = None
    for i, reading in enumerate(readings):
        for j, d in enumerate(domains):
            dom = get_reading(reading).domain(d)
            t = table[(table["reading"] == reading) & (table["domain"] == d)].sort_values("cell")
            vals = np.full(dom.n_cells, np.nan)
            vals[t["cell"].to_numpy()] = t["dependence"].to_numpy()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", PendingDeprecationWarning)
                heat = plotting.Heat(vals, "viridis", 0.0, vmax, annotate=True, fmt="{:.2f}")
                m = plotting.draw_domain(
                    axes[i, j],
                    dom,
                    heat=heat,
                    show_robots=False,
                    title=f"({letters[j]}) {d}, {reading}",
                )
                plotting.mark_robot_cells(axes[i, j], dom)
            mappable = m if m is not None else mappable
    if mappable is not None:
        fig.colorbar(mappable, ax=axes, shrink=0.7, label=f"1 - ξ of robot {robot} ({approach})")
    return fig, table


def top_cells(table: pd.DataFrame, k: int = 3) -> pd.DataFrame:
    """From :func:`fig7`'s table: per reading and domain, the ``k`` cells of highest
    dependence and the map's mean dependence."""
    rows = []
    for (reading, dom), g in table.groupby(["reading", "domain"], sort=False):
        best = g.nlargest(k, "dependence")
        rows.append(
            {
                "reading": reading,
                "domain": dom,
                "mean 1 - ξ": float(g["dependence"].mean()),
                "highest cells (row, col): 1 - ξ": "; ".join(
                    f"({int(r.row)}, {int(r.col)}): {r.dependence:.2f}" for r in best.itertuples()
                ),
            }
        )
    return pd.DataFrame(rows)


__all__ = [
    "APPROACHES",
    "approach_color",
    "window_column",
    "CHECKPOINTS",
    "HG_DOORWAY",
    "fig5",
    "fig6",
    "fig7",
    "load_curves",
    "load_transitions",
    "top_cells",
    "transition_counts",
]


# --------------------------------------------------------------------------- Figure 8.1

#: Colours of the identification study's figure: the readings' colours of every figure.
SCORE_COLORS = {k: plotting.reading_color(k) for k in ("identified", "literal", "other")}


def fig8a(
    readings: pd.DataFrame, identified: str, margin: float = 0.1, below: float = 0.3
) -> Figure:
    """The identification study's candidates by score (``readings.csv``), best at the top:
    one bar per candidate from ``below`` under the best score, the identified candidate and
    the literal reading in their colours, diamonds for the second coordinate-descent step
    (names joined by "+"), a dashed line at the best score plus ``margin``."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    ranked = readings.sort_values("score").reset_index(drop=True)
    fig, axes = plotting.new_figure(8.0, 7.5)
    ax = axes[0, 0]
    names = ranked["candidate"]
    kind = [
        "identified" if n == identified else "literal" if n == "literal" else "other" for n in names
    ]
    y = np.arange(len(ranked))
    start = float(ranked["score"].iloc[0]) - below
    ax.hlines(y, start, ranked["score"], color=[SCORE_COLORS[k] for k in kind], lw=5)
    second = names.str.contains("+", regex=False).to_numpy()
    ax.scatter(ranked["score"][second], y[second], marker="D", s=30, color="black", zorder=3)
    ax.axvline(float(ranked["score"].iloc[0]) + margin, color="black", ls="--", lw=0.8)
    ax.set_yticks(y, names, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlim(start, float(ranked["score"].max()) + 0.1)
    ax.set_xlabel(
        "score: mean capped z over the 54 values of the IL and JSAL rows (lower is better)"
    )
    handles = [
        Patch(color=SCORE_COLORS["identified"], label="identified reading"),
        Patch(color=SCORE_COLORS["literal"], label="literal reading"),
        Patch(color=SCORE_COLORS["other"], label="other candidates"),
        Line2D([], [], marker="D", color="black", ls="", label="second coordinate-descent step"),
        Line2D([], [], color="black", ls="--", lw=0.8, label=f"best score + {margin:g}"),
    ]
    ax.legend(handles=handles, loc="center right")
    return fig
