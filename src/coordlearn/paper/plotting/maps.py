"""Grid maps: :func:`draw_domain`, the one map drawing used throughout (free and blocked cells,
thin walls, robot starts and goals, and optionally a per-cell heat map, e.g. 1 - xi for Fig. 7,
per-cell action arrows of a learnt policy and cell paths of sampled trajectories, Fig. 6), a
row of maps (:func:`draw_domains`) and the robots' cell marks.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.patches import FancyArrowPatch, Rectangle

from coordlearn.env.domains import OFFSETS, Domain
from coordlearn.paper.plotting.style import (
    BLOCKED_COLOR,
    GRID_COLOR,
    ROBOT_COLORS,
    WALL_COLOR,
)


def thin_walls(domain: Domain) -> list[tuple[int, int]]:
    """Pairs (s, t) of free, adjacent cells with a wall between them (s < t).

    A thin wall is where ``moves[s, a] == s`` although the neighbour in direction ``a`` is a
    free cell.
    """
    walls = set()
    for s, (r, c) in enumerate(domain.coords):
        for a, (dr, dc) in enumerate(OFFSETS):
            rr, cc = r + dr, c + dc
            if 0 <= rr < domain.height and 0 <= cc < domain.width:
                t = int(domain.cell_index[rr, cc])
                if t >= 0 and domain.moves[s, a] == s:
                    walls.add((min(s, t), max(s, t)))
    return sorted(walls)


def _edge(r: int, c: int, dr: int, dc: int) -> tuple[tuple[float, float], tuple[float, float]]:
    """The side of cell (r, c) facing direction (dr, dc), in (x, y) = (column, row) units."""
    if dr == -1:
        return (c, r), (c + 1, r)
    if dr == 1:
        return (c, r + 1), (c + 1, r + 1)
    if dc == -1:
        return (c, r), (c, r + 1)
    return (c + 1, r), (c + 1, r + 1)


def cell_label_size(ax: Axes, domain: Domain) -> float:
    """A font size (points) that fits about three characters in one cell of this axes."""
    fig: Any = ax.get_figure()  # a Figure or a SubFigure: both know their size
    pos = ax.get_position()
    w_in = pos.width * fig.get_figwidth() / domain.width
    h_in = pos.height * fig.get_figheight() / domain.height
    return float(np.clip(min(w_in, h_in) * 72 * 0.42, 4.0, 12.0))


@dataclass(frozen=True)
class Heat:
    """A per-cell heat map for :func:`draw_domain`.

    Attributes:
        values: per-cell values (length N, NaN for none).
        cmap, vmin, vmax: colour map and range (default: the finite values' range).
        colorbar: add a colour bar next to the axes, labelled ``label``.
        annotate: write each cell's value in the cell (``fmt``).
    """

    values: Sequence[float] | np.ndarray
    cmap: str = "viridis"
    vmin: float | None = None
    vmax: float | None = None
    colorbar: bool = False
    label: str = ""
    annotate: bool = False
    fmt: str = "{:.2f}"


def draw_domain(
    ax: Axes,
    domain: Domain,
    *,
    heat: Heat | None = None,
    arrows: Sequence[int] | np.ndarray | None = None,
    paths: Iterable[Sequence[int]] | None = None,
    path_colors: Sequence[str] | None = None,
    show_robots: bool = True,
    show_walls: bool = True,
    title: str | None = None,
    label_size: float | None = None,
):
    """Draw one grid domain on ``ax``.

    Args:
        ax: the axes to draw on (its aspect is set equal, row 0 at the top).
        domain: a :class:`coordlearn.env.domains.Domain`.
        heat: an optional per-cell heat map (:class:`Heat`).
        arrows: optional per-cell action index (0..3 in N, E, S, W order; -1 for none),
            drawn as an arrow from the cell's centre.
        paths: optional sequences of cells, each drawn as a polyline of arrows.
        path_colors: one colour per path (default: the robot colours, alternating).
        show_robots: mark the starts (R1, R2) and goals (G1, G2; G when shared).
        show_walls: draw the thin walls between free cells (thick black lines).
        title: the axes title.
        label_size: font size of cell labels (default: fitted to the cell size).

    Returns:
        The heat map's ``PatchCollection`` (for a shared colour bar), or None.
    """
    H, W = domain.height, domain.width
    n = domain.n_cells
    size = label_size if label_size is not None else cell_label_size(ax, domain)

    # Blocked cells.
    blocked = [
        Rectangle((c, r), 1, 1) for r in range(H) for c in range(W) if domain.cell_index[r, c] < 0
    ]
    ax.add_collection(
        PatchCollection(
            blocked, facecolor=BLOCKED_COLOR, edgecolor=BLOCKED_COLOR, linewidth=0.5, zorder=1
        )
    )

    # Free cells: white, or coloured by value.
    cells = [Rectangle((c, r), 1, 1) for r, c in domain.coords]
    mappable = None
    if heat is not None:
        vals = np.asarray(heat.values, dtype=float)
        if vals.shape != (n,):
            raise ValueError(f"values must have length {n} (one per free cell), got {vals.shape}")
        finite = vals[np.isfinite(vals)]
        lo = heat.vmin if heat.vmin is not None else (float(finite.min()) if finite.size else 0.0)
        hi = heat.vmax if heat.vmax is not None else (float(finite.max()) if finite.size else 1.0)
        if hi <= lo:
            hi = lo + 1.0
        mappable = PatchCollection(
            cells,
            cmap=heat.cmap,
            norm=Normalize(lo, hi),
            edgecolor=GRID_COLOR,
            linewidth=0.5,
            zorder=1,
        )
        mappable.set_array(np.ma.masked_invalid(vals))
        mappable.set_cmap(mappable.cmap.with_extremes(bad="#eeeeee"))  # NaN cells grey
        ax.add_collection(mappable)
        if heat.colorbar:
            fig: Any = ax.get_figure()
            fig.colorbar(mappable, ax=ax, shrink=0.8, label=heat.label)
        if heat.annotate:
            norm: Any = mappable.norm
            for s, (r, c) in enumerate(domain.coords):
                if np.isfinite(vals[s]):
                    shade = norm(vals[s])
                    ax.text(
                        c + 0.5,
                        r + 0.5,
                        heat.fmt.format(vals[s]),
                        ha="center",
                        va="center",
                        fontsize=size * 0.8,
                        zorder=4,
                        color="white" if shade < 0.5 else "black",
                    )
    else:
        ax.add_collection(
            PatchCollection(cells, facecolor="white", edgecolor=GRID_COLOR, linewidth=0.5, zorder=1)
        )

    # Walls: the outline of the free area (against blocked cells or the grid's edge) and the
    # thin walls between two free cells.
    outline = []
    for r, c in domain.coords:
        for dr, dc in OFFSETS:
            rr, cc = r + dr, c + dc
            if not (0 <= rr < H and 0 <= cc < W) or domain.cell_index[rr, cc] < 0:
                outline.append(_edge(r, c, dr, dc))
    ax.add_collection(LineCollection(outline, colors=WALL_COLOR, linewidths=1.2, zorder=3))
    if show_walls:
        thin = []
        for s, t in thin_walls(domain):
            (r1, c1), (r2, c2) = domain.coords[s], domain.coords[t]
            thin.append(_edge(int(r1), int(c1), int(r2 - r1), int(c2 - c1)))
        ax.add_collection(
            LineCollection(thin, colors=WALL_COLOR, linewidths=3.0, zorder=3, capstyle="round")
        )

    if arrows is not None:
        acts = np.asarray(arrows, dtype=int)
        if acts.shape != (n,):
            raise ValueError(f"arrows must have length {n} (one per free cell), got {acts.shape}")
        for s, a in enumerate(acts):
            if a < 0:
                continue
            r, c = domain.coords[s]
            dr, dc = OFFSETS[a]
            ax.annotate(
                "",
                xy=(c + 0.5 + 0.32 * dc, r + 0.5 + 0.32 * dr),
                xytext=(c + 0.5 - 0.18 * dc, r + 0.5 - 0.18 * dr),
                arrowprops=dict(arrowstyle="-|>", color="black", lw=1.0, shrinkA=0, shrinkB=0),
                zorder=5,
            )

    if paths is not None:
        for k, path in enumerate(paths):
            color = (
                path_colors[k] if path_colors is not None else ROBOT_COLORS[k % len(ROBOT_COLORS)]
            )
            pts = [(domain.coords[s][1] + 0.5, domain.coords[s][0] + 0.5) for s in path]
            for p, q in zip(pts[:-1], pts[1:]):
                if p == q:
                    continue
                ax.add_patch(
                    FancyArrowPatch(
                        p,
                        q,
                        arrowstyle="-|>",
                        mutation_scale=8,
                        color=color,
                        lw=1.4,
                        zorder=6,
                        shrinkA=2,
                        shrinkB=2,
                    )
                )

    callouts_above = False
    if show_robots and size < MIN_LABEL_SIZE:
        callouts_above = _robot_callouts(ax, domain)
    elif show_robots:
        labels: dict[int, list[tuple[str, str, str]]] = {}
        for k in (0, 1):
            labels.setdefault(domain.starts[k], []).append((f"R{k + 1}", ROBOT_COLORS[k], "bold"))
        if domain.goals[0] == domain.goals[1]:
            labels.setdefault(domain.goals[0], []).append(("G", "black", "bold"))
        else:
            for k in (0, 1):
                labels.setdefault(domain.goals[k], []).append(
                    (f"G{k + 1}", ROBOT_COLORS[k], "normal")
                )
        for s, items in labels.items():
            r, c = domain.coords[s]
            m = len(items)
            for i, (text, color, weight) in enumerate(items):
                y = r + 0.5 + (i - (m - 1) / 2) * 0.36
                ax.text(
                    c + 0.5,
                    y,
                    text,
                    ha="center",
                    va="center",
                    color=color,
                    fontsize=size * (0.85 if m > 1 else 1.0),
                    fontweight=weight,
                    zorder=7,
                )

    ax.set_xlim(-0.05, W + 0.05)
    ax.set_ylim(H + 0.05, -0.05)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)
    if title is not None:
        ax.set_title(title, pad=20 if callouts_above else None)
    return mappable


#: The smallest font (points) of a robot's label inside its cell; on maps whose cells are
#: smaller, the labels go beside the map (:func:`_robot_callouts`).
MIN_LABEL_SIZE = 9.0


def _frame(
    ax: Axes, r: int, c: int, inset: float, mark: tuple[str, str, str], width: float
) -> None:
    """Frame cell (r, c) ``inset`` inside its edges in a mark's colour and line style."""
    _, color, style = mark
    ax.add_patch(
        Rectangle(
            (c + inset, r + inset),
            1 - 2 * inset,
            1 - 2 * inset,
            fill=False,
            edgecolor=color,
            linestyle=style,
            linewidth=width,
            zorder=7,
        )
    )


def _robot_marks(domain: Domain) -> dict[int, list[tuple[str, str, str]]]:
    """Per marked cell, its marks in drawing order as (label, colour, line style): each
    robot's start (R1, R2; solid) and goal (G1, G2, or one black G when the goal is shared;
    dashed)."""
    marks: dict[int, list[tuple[str, str, str]]] = {}
    for k in (0, 1):
        marks.setdefault(domain.starts[k], []).append((f"R{k + 1}", ROBOT_COLORS[k], "-"))
    shared = domain.goals[0] == domain.goals[1]
    for k in (0,) if shared else (0, 1):
        color = "black" if shared else ROBOT_COLORS[k]
        label = "G" if shared else f"G{k + 1}"
        marks.setdefault(domain.goals[k], []).append((label, color, "--"))
    return marks


def _robot_callouts(ax: Axes, domain: Domain) -> bool:
    """Mark the robots' cells on a map too fine for labels inside them: each start and goal
    cell framed in its robot's colour (dashed for a goal), and one label per cell ("R1 / G2")
    beside the map, at the nearer of its top and bottom edges, with a line to the cell.
    Returns whether a label sits above the map (the title then needs more room)."""
    any_above = False
    marks = _robot_marks(domain)
    placed: dict[bool, list[int]] = {True: [], False: []}  # label columns above and below
    room = max(6, domain.width // 4)  # cells between two labels on one side
    for s, items in marks.items():
        r, c = (int(x) for x in domain.coords[s])
        for i, mark in enumerate(items):
            _frame(ax, r, c, 0.04 + 0.14 * i, mark, 1.8)
        above = r < domain.height / 2
        if any(abs(c - x) < room for x in placed[above]):
            above = not above  # the nearer side is taken: the other one
        placed[above].append(c)
        any_above |= above
        ax.annotate(
            " / ".join(text for text, _, _ in items),
            xy=(c + 0.5, r + (0.0 if above else 1.0)),
            xytext=(c + 0.5, 1.01 if above else -0.01),
            textcoords=ax.get_xaxis_transform(),  # x in cells, y in the axes' height
            ha="center",
            va="bottom" if above else "top",
            fontsize=9,
            fontweight="bold",
            color=items[0][1],
            annotation_clip=False,
            arrowprops=dict(arrowstyle="-", color="black", lw=0.8, shrinkA=0, shrinkB=0),
            bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.9),
            zorder=9,
        )
    return any_above


def draw_domains(
    domains: Sequence[Domain],
    ncols: int | None = None,
    *,
    rows: Sequence[Sequence[int]] | None = None,
    width: float = 7.5,
    same_scale: bool = True,
    max_row_height: float | None = None,
    panel_letters: bool = True,
    **kwargs,
) -> Figure:
    """Several domains in one figure, titled "(a) HG", "(b) TTG", ... like the paper's panels.

    Args:
        domains: the domains, in panel order.
        ncols: panels per row (ignored when ``rows`` is given; default: all in one row).
        rows: the panels of each row as lists of indices into ``domains``.
        width: figure width in inches.
        same_scale: draw every map at the same scale (one grid cell the same size in every
            panel, so the figure also compares the domains' sizes); otherwise each row is
            scaled to fill the width.
        max_row_height: shrink a row's scale so that it is at most this tall (inches).
        panel_letters: prefix the titles with (a), (b), ...
        **kwargs: passed on to :func:`draw_domain`.
    """
    n = len(domains)
    if rows is None:
        k = ncols or n
        rows = [list(range(i, min(i + k, n))) for i in range(0, n, k)]
    gap = 1.0  # cells of space between two panels
    totals = [sum(domains[i].width for i in row) + gap * (len(row) - 1) for row in rows]
    heights = [max(domains[i].height for i in row) for row in rows]
    units = [width / (max(totals) if same_scale else t) for t in totals]
    if max_row_height is not None:
        units = [min(u, max_row_height / h) for u, h in zip(units, heights)]
        if same_scale:
            units = [min(units)] * len(rows)
    title_in = 0.35
    row_heights = [u * h + title_in for u, h in zip(units, heights)]
    fig = Figure(figsize=(width, sum(row_heights)), layout="constrained")
    subfigs = fig.subfigures(len(rows), 1, squeeze=False, height_ratios=row_heights)[:, 0]
    for sub, row, unit in zip(subfigs, rows, units):
        ratios: list[float] = []
        for j, i in enumerate(row):
            if j:
                ratios.append(gap)
            ratios.append(domains[i].width)
        filler = width / unit - sum(ratios)
        if filler > 1e-9:
            ratios.append(filler)
        axes = sub.subplots(
            1, len(ratios), squeeze=False, gridspec_kw={"width_ratios": ratios, "wspace": 0.0}
        )[0]
        for ax in axes:
            ax.set_axis_off()
        row_kwargs = dict(kwargs)
        row_kwargs.setdefault("label_size", float(np.clip(unit * 72 * 0.42, 4.0, 12.0)))
        for j, i in enumerate(row):
            ax = axes[2 * j]
            ax.set_axis_on()
            d = domains[i]
            title = f"({chr(ord('a') + i)}) {d.name}" if panel_letters else d.name
            draw_domain(ax, d, title=title, **row_kwargs)
    return fig


def mark_robot_cells(ax: Axes, domain: Domain, label_size: float | None = None) -> None:
    """Mark the robots' start and goal cells without covering a cell's centre (where a heat
    map writes its value): a frame in the robot's colour (dashed for a goal) and a small
    label in the cell's top-left corner (R1, R2; G1, G2, or G when the goal is shared)."""
    size = 0.75 * (label_size if label_size is not None else cell_label_size(ax, domain))
    marks = _robot_marks(domain)
    for s, items in marks.items():
        r, c = domain.coords[s]
        for i, (text, color, style) in enumerate(items):
            _frame(ax, r, c, 0.06 + 0.08 * i, (text, color, style), 1.6)
            ax.text(
                c + 0.1 + 0.42 * i,
                r + 0.1,
                text,
                ha="left",
                va="top",
                color=color,
                fontsize=size,
                fontweight="bold",
                zorder=8,
                bbox=dict(boxstyle="square,pad=0.05", fc="white", ec="none", alpha=0.85),
            )
