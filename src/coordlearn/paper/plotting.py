"""Figures and tables for the book: grid maps, the company MDP, and Markdown tables.

Every function draws on a matplotlib ``Axes`` or returns a ``matplotlib.figure.Figure`` built
without pyplot, so a notebook cell shows exactly the figure it returns (no global pyplot state,
no figure drawn twice).  :func:`setup` fixes the backend (Agg) and the style once per notebook.

:func:`draw_domain` is the one map drawing used throughout: free and blocked cells, thin walls,
robot starts and goals, and optionally a per-cell heat map (e.g. 1 - xi for Fig. 7), per-cell
action arrows (a learnt policy) and cell paths (sampled trajectories, Fig. 6).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import matplotlib

matplotlib.use("Agg", force=True)

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.artist import Artist
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.collections import LineCollection, PatchCollection  # noqa: E402
from matplotlib.colors import Normalize  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle, FancyArrowPatch, Rectangle  # noqa: E402

from coordlearn.env.domains import ACTIONS, OFFSETS, Domain  # noqa: E402

#: Colours of robot 1 and robot 2 (colour-blind safe pair from the tab10 palette).
ROBOT_COLORS = ("#1f77b4", "#d62728")
#: The one colour of each reading in every figure of the book (Okabe-Ito colours, apart from
#: the approaches' colours of the registry): the identified and the literal reading, the best
#: reading of a screen, and every other reading.
READING_COLORS = {
    "identified": "#0072b2",
    "first-identified": "#56b4e9",
    "literal": "#d55e00",
    "best": "#cc79a7",
    "other": "#999999",
}
#: Line styles of the approaches whose colours are close (the colours themselves are the
#: registry's, :func:`approach_line`).
APPROACH_LINESTYLES = {"CL1": (0, (5, 1.5)), "CL2": (0, (1.5, 1.2))}
BLOCKED_COLOR = "#4a4a4a"
WALL_COLOR = "black"
GRID_COLOR = "#c8c8c8"

STYLE: dict[str, Any] = {
    "figure.dpi": 110,
    "savefig.dpi": 110,
    "font.size": 10,
    "axes.titlesize": 11,
    "axes.labelsize": 10,
    "legend.fontsize": 9,
    "font.family": "DejaVu Sans",
    "svg.hashsalt": "coordlearn",
    "image.cmap": "viridis",
}


def reading_color(name: str) -> str:
    """The colour of a reading in every figure: the identified or the literal one, ``best``,
    or (any other name) the colour of the other readings."""
    return READING_COLORS.get(name, READING_COLORS["other"])


def approach_line(name: str) -> dict[str, Any]:
    """How an approach's curve is drawn in every figure: its colour from the registry
    (:func:`coordlearn.learners.get_spec`) and a line style that tells CL1 from CL2."""
    from coordlearn.learners import get_spec

    return {"color": get_spec(name).color, "linestyle": APPROACH_LINESTYLES.get(name, "-")}


def setup() -> None:
    """Fix the backend (Agg) and style, and let IPython show returned figures as PNG.

    Call once at the top of a notebook.  Outside IPython only the backend and style are set.
    """
    matplotlib.use("Agg", force=True)
    params: Any = matplotlib.rcParams  # its type stubs take literal keys only
    params.update(STYLE)
    try:
        from IPython import get_ipython
    except ImportError:  # pragma: no cover - IPython is there whenever a notebook runs
        return
    shell = get_ipython()
    if shell is None:
        return
    from matplotlib_inline.backend_inline import set_matplotlib_formats

    set_matplotlib_formats("png")


def new_figure(
    width: float, height: float, nrows: int = 1, ncols: int = 1, **subplot_kw
) -> tuple[Figure, np.ndarray]:
    """A Figure (no pyplot) with constrained layout and an ``(nrows, ncols)`` array of Axes."""
    fig = Figure(figsize=(width, height), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False, subplot_kw=subplot_kw or None)
    return fig, axes


def md_table(frame: pd.DataFrame, floatfmt: str | dict[str, str] = "{:.4g}", index: bool = False):
    """A DataFrame as a Markdown table (an IPython ``Markdown`` object).

    myst-nb renders it as a table of the book (``nb_render_markdown_format: myst``); nbval
    compares its text.  ``floatfmt`` is a format string for every float column, or a dict of
    format strings per column.
    """
    from IPython.display import Markdown

    from coordlearn.paper import classroom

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


# --------------------------------------------------------------------------- grid maps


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


def _cell_label_size(ax: Axes, domain: Domain) -> float:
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
    size = label_size if label_size is not None else _cell_label_size(ax, domain)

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
        mappable.cmap.set_bad("#eeeeee")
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
        for i, (_, color, style) in enumerate(items):
            inset = 0.04 + 0.14 * i
            ax.add_patch(
                Rectangle(
                    (c + inset, r + inset),
                    1 - 2 * inset,
                    1 - 2 * inset,
                    fill=False,
                    edgecolor=color,
                    linestyle=style,
                    linewidth=1.8,
                    zorder=7,
                )
            )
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


# --------------------------------------------------------------------------- the company MDP

#: Where the company MDP's states sit: columns unknown / famous, rows poor (top) / rich.
COMPANY_LAYOUT = {"PU": (0.0, 1.0), "PF": (1.0, 1.0), "RU": (0.0, 0.0), "RF": (1.0, 0.0)}
ACTION_STYLES: dict[str, dict[str, Any]] = {
    "S": dict(color="#1f77b4", linestyle="-"),
    "A": dict(color="#ff7f0e", linestyle="--"),
}


def _fraction(p: float) -> str:
    for num, den in ((1, 1), (1, 2), (1, 3), (2, 3), (1, 4), (3, 4)):
        if abs(p - num / den) < 1e-12:
            return "1" if den == 1 else f"{num}/{den}"
    return f"{p:.2f}"


def draw_mdp(
    ax: Axes, mdp, layout: dict[str, tuple[float, float]] | None = None, node_radius: float = 0.2
) -> None:
    """A state-transition drawing of a small MDP (:class:`coordlearn.mdp.MDP`).

    States are circles (labelled with name, long name and reward); each transition
    P(s, a, s') > 0 is an arrow in the action's colour and line style, labelled with its
    probability.  ``layout`` maps state names to (x, y) positions (default: the company MDP's).
    """
    layout = layout or COMPANY_LAYOUT
    styles = (
        ACTION_STYLES
        if set(mdp.actions) <= set(ACTION_STYLES)
        else {a: dict(color=f"C{i}", linestyle="-") for i, a in enumerate(mdp.actions)}
    )
    centre = np.mean(np.array(list(layout.values())), axis=0)
    circles = {}
    for i, name in enumerate(mdp.states):
        x, y = layout[name]
        circ = Circle((x, y), node_radius, facecolor="#f4f4f4", edgecolor="black", lw=1.2, zorder=3)
        ax.add_patch(circ)
        circles[name] = circ
        long = mdp.state_labels[i] if mdp.state_labels else ""
        reward = mdp.R[i].max()
        ax.text(
            x, y + 0.05, name, ha="center", va="center", fontsize=12, fontweight="bold", zorder=4
        )
        ax.text(
            x,
            y - 0.06,
            f"{long}\nR = {reward:+g}" if long else f"R = {reward:+g}",
            ha="center",
            va="center",
            fontsize=7.5,
            zorder=4,
        )
    for i, s in enumerate(mdp.states):
        for j, a in enumerate(mdp.actions):
            style = styles[a]
            rad = 0.15 if j == 0 else 0.5
            along = 0.42 if j == 0 else 0.58  # where on the curve the label goes
            for k, t in enumerate(mdp.states):
                p = mdp.P[i, j, k]
                if p <= 0:
                    continue
                x0, y0 = layout[s]
                if s == t:
                    # A self-loop on the side of the node away from the drawing's centre.
                    out = np.array([x0, y0]) - centre
                    ang = math.atan2(out[1], out[0]) + (0.0 if j == 0 else 1.3)
                    a1, a2 = ang + 0.5, ang - 0.5
                    p1 = (x0 + node_radius * math.cos(a1), y0 + node_radius * math.sin(a1))
                    p2 = (x0 + node_radius * math.cos(a2), y0 + node_radius * math.sin(a2))
                    ax.add_patch(
                        FancyArrowPatch(
                            p1,
                            p2,
                            connectionstyle="arc3,rad=-1.9",
                            arrowstyle="-|>",
                            mutation_scale=11,
                            lw=1.3,
                            zorder=2,
                            **style,
                        )
                    )
                    lx = x0 + (node_radius + 0.17) * math.cos(ang)
                    ly = y0 + (node_radius + 0.17) * math.sin(ang)
                else:
                    x1, y1 = layout[t]
                    ax.add_patch(
                        FancyArrowPatch(
                            (x0, y0),
                            (x1, y1),
                            connectionstyle=f"arc3,rad={rad}",
                            patchA=circles[s],
                            patchB=circles[t],
                            arrowstyle="-|>",
                            mutation_scale=11,
                            lw=1.3,
                            zorder=2,
                            **style,
                        )
                    )
                    # A point of matplotlib's arc3 curve: the quadratic Bezier curve with
                    # control point mid + rad * (dy, -dx) (valid in equal-aspect axes).
                    dx, dy = x1 - x0, y1 - y0
                    cx, cy = (x0 + x1) / 2 + rad * dy, (y0 + y1) / 2 - rad * dx
                    u = along
                    lx = (1 - u) ** 2 * x0 + 2 * u * (1 - u) * cx + u**2 * x1
                    ly = (1 - u) ** 2 * y0 + 2 * u * (1 - u) * cy + u**2 * y1
                ax.text(
                    lx,
                    ly,
                    f"{a}: {_fraction(p)}",
                    ha="center",
                    va="center",
                    fontsize=8,
                    color=style["color"],
                    zorder=5,
                    bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.9),
                )
    handles = [
        Line2D(
            [],
            [],
            lw=1.5,
            **styles[a],
            label=(f"{a} = {mdp.action_labels[j]}" if mdp.action_labels else a),
        )
        for j, a in enumerate(mdp.actions)
    ]
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, 0.02),
        ncol=len(handles),
        frameon=False,
    )
    xs = [p[0] for p in layout.values()]
    ys = [p[1] for p in layout.values()]
    ax.set_xlim(min(xs) - 0.6, max(xs) + 0.6)
    ax.set_ylim(min(ys) - 0.5, max(ys) + 0.5)
    ax.set_aspect("equal")
    ax.set_axis_off()


# --------------------------------------------------------------------------- Lemma 1


def plot_lemma_check(
    holds: pd.DataFrame,
    fails: pd.DataFrame,
    counterexample,
    mu: float | None = None,
    nu: float | None = None,
) -> Figure:
    """Figure 4.1 of the book: where the solution xi of (8) lies, with and without the assumption.

    Panel (a) draws xi = w nu + (1 - w) mu against the weight w = (A - C) / d for the
    counterexample's degrees (or ``mu``, ``nu``), shading 0 <= w <= 1 (the assumption) and
    [nu, mu]; panel (b) scatters the random instances of :func:`coordlearn.lemma.check_many`
    (``holds``: assumption satisfied, ``fails``: violated) as the position of xi between
    min(mu, nu) and max(mu, nu) against w.
    """
    from coordlearn.paper.lemma import check_instance, xi_of_weight

    mu = counterexample.mu if mu is None else mu
    nu = counterexample.nu if nu is None else nu
    fig, axes = new_figure(7.5, 3.6, 1, 2)
    w = np.linspace(-1.5, 2.5, 401)
    ax = axes[0, 0]
    ax.axvspan(0, 1, color=ROBOT_COLORS[0], alpha=0.12, label="assumption holds")
    ax.axhspan(min(mu, nu), max(mu, nu), color="grey", alpha=0.15, label=r"$[\nu, \mu]$")
    ax.plot(w, xi_of_weight(w, mu=mu, nu=nu), color="black", label=r"$\xi(w)$")
    d = counterexample.denominator
    ax.plot(
        [(counterexample.A - counterexample.C) / d],
        [check_instance(counterexample)["xi"]],
        "x",
        color=ROBOT_COLORS[1],
        ms=9,
        mew=2,
        label="counterexample",
    )
    ax.set(xlabel=r"weight $w = (A - C)/d$", ylabel=r"$\xi$", title="(a)")
    ax.legend(loc="upper right")
    ax = axes[0, 1]
    for frame, color, label in [
        (holds, ROBOT_COLORS[0], r"$(A-C)(B-D) \geq 0$"),
        (fails, ROBOT_COLORS[1], r"$(A-C)(B-D) < 0$"),
    ]:
        weight = (frame["A"] - frame["C"]) / (frame["A"] - frame["C"] + frame["B"] - frame["D"])
        ax.plot(weight, frame["position"], ".", ms=3, color=color, label=label)
    ax.axhspan(0, 1, color="grey", alpha=0.15)
    ax.set(
        xlim=(-1.5, 2.5),
        ylim=(-1.5, 2.5),
        xlabel=r"weight $w$",
        ylabel=r"position of $\xi$ in $[\min, \max]$",
        title="(b)",
    )
    ax.legend(loc="upper right", markerscale=4)
    return fig


__all__ = [
    "ACTIONS",
    "APPROACH_LINESTYLES",
    "READING_COLORS",
    "ROBOT_COLORS",
    "approach_line",
    "reading_color",
    "Heat",
    "draw_domain",
    "draw_domains",
    "draw_mdp",
    "md_table",
    "new_figure",
    "plot_lemma_check",
    "setup",
    "thin_walls",
]


# --------------------------------------------------------------------------- Fig. 3: Q_i and Q_c

#: One colour per action (N, E, S, W) for Fig. 3, and one for a greedy tie.
ACTION_COLORS = ("#4daf4a", "#ff7f00", "#984ea3", "#a6cee3")
TIE_COLOR = "#dddddd"


def _greedy_label(row: np.ndarray) -> str:
    """The greedy action(s) of a Q row: "E", or "N/W" when several share the maximum."""
    row = np.asarray(row, dtype=float)
    best = np.flatnonzero(np.isclose(row, row.max(), rtol=0.0, atol=1e-9))
    return "/".join(ACTIONS[a] for a in best)


def q_relation_frame(
    domain: Domain,
    q: np.ndarray,
    qc: np.ndarray,
    present: np.ndarray,
    robot: int,
    cells: Sequence[int],
    gamma: float | None = None,
) -> pd.DataFrame:
    """The numbers behind Fig. 3: robot ``robot``'s Q_i row in each of ``cells`` and the Q_c
    rows of the joint states it holds there, one row per (cell, table, other robot's cell).

    ``q`` (2, N, 4), ``qc`` (2, N * N, 4) and ``present`` (2, N * N) are IDL's tables
    (:class:`coordlearn.approaches.idl.IDLTables`); Q_c row s_i * N + s_j is robot i's at
    s_i with the other robot at s_j.  Columns: ``cell``, ``table`` (Q_i or Q_c), ``other
    robot at`` (empty for Q_i), the four action values and ``greedy``.  With ``gamma``,
    a last column ``γ max Q_i(s')`` holds the bootstrap term of Algorithm 2, lines 15-16,
    for the (first) greedy action: gamma times the largest Q_i value of the cell that action
    leads to (0 when it leads to the robot's goal, which ends its episode).
    """
    n = domain.n_cells

    def bootstrap(row: np.ndarray, s: int) -> float:
        nxt = int(domain.moves[s, int(np.argmax(row))])
        return 0.0 if nxt == domain.goals[robot] else float(gamma * q[robot, nxt].max())

    def where(s: int) -> str:
        r, c = domain.coords[s]
        return f"({r}, {c})"

    rows = []
    for s in cells:
        rows.append(
            {
                "cell": where(s),
                "table": "Q_i",
                "other robot at": "",
                **{a: float(v) for a, v in zip(ACTIONS, q[robot, s])},
                "greedy": _greedy_label(q[robot, s]),
                **({"γ max Q_i(s')": bootstrap(q[robot, s], s)} if gamma is not None else {}),
            }
        )
        for j in range(n):
            if present[robot, s * n + j]:
                row = qc[robot, s * n + j]
                rows.append(
                    {
                        "cell": where(s),
                        "table": "Q_c",
                        "other robot at": where(j),
                        **{a: float(v) for a, v in zip(ACTIONS, row)},
                        "greedy": _greedy_label(row),
                        **({"γ max Q_i(s')": bootstrap(row, s)} if gamma is not None else {}),
                    }
                )
    return pd.DataFrame(rows)


def draw_q_relation(
    ax: Axes,
    domain: Domain,
    q: np.ndarray,
    qc: np.ndarray,
    present: np.ndarray,
    robot: int,
    cell: int,
    title: str | None = None,
) -> None:
    """One panel of Fig. 3: robot ``robot`` at ``cell``.

    Every cell where the other robot stands in a joint state that the robot's Q_c holds for
    ``cell`` is filled with the colour of the greedy action of that Q_c row and labelled with
    it (grey and "N/E" etc. for a tie); the robot's own cell carries the greedy arrow of its
    Q_i row and its number.  Tables as in :func:`q_relation_frame`.
    """
    n = domain.n_cells
    draw_domain(ax, domain, show_robots=False, title=title)
    size = _cell_label_size(ax, domain)
    for j in range(n):
        if not present[robot, cell * n + j]:
            continue
        row = np.asarray(qc[robot, cell * n + j], dtype=float)
        label = _greedy_label(row)
        color = ACTION_COLORS[ACTIONS.index(label)] if "/" not in label else TIE_COLOR
        r, c = domain.coords[j]
        ax.add_patch(
            Rectangle((c, r), 1, 1, facecolor=color, edgecolor=GRID_COLOR, linewidth=0.5, zorder=2)
        )
        ax.text(
            c + 0.5,
            r + 0.5,
            label,
            ha="center",
            va="center",
            fontsize=size * (0.7 if "/" in label else 1.0),
            zorder=4,
        )
    r, c = domain.coords[cell]
    ax.add_patch(
        Rectangle(
            (c, r), 1, 1, facecolor="white", edgecolor=ROBOT_COLORS[robot], linewidth=2.5, zorder=4
        )
    )
    a = int(np.argmax(q[robot, cell]))
    dr, dc = OFFSETS[a]
    ax.annotate(
        "",
        xy=(c + 0.5 + 0.42 * dc, r + 0.5 + 0.42 * dr),
        xytext=(c + 0.5 - 0.1 * dc, r + 0.5 - 0.1 * dr),
        arrowprops=dict(
            arrowstyle="-|>", color="black", lw=1.8, mutation_scale=14, shrinkA=0, shrinkB=0
        ),
        zorder=6,
    )
    ax.text(
        c + 0.5 - 0.25 * (dc or 1),
        r + 0.5 - 0.25 * (dr or 1),
        f"R{robot + 1}",
        ha="center",
        va="center",
        color=ROBOT_COLORS[robot],
        fontsize=size * 0.8,
        fontweight="bold",
        zorder=7,
    )
    g = domain.goals[robot]
    gr, gc = domain.coords[g]
    ax.text(
        gc + 0.5,
        gr + 0.5,
        f"G{robot + 1}",
        ha="center",
        va="center",
        color=ROBOT_COLORS[robot],
        fontsize=size,
        zorder=7,
    )


def plot_q_relation(
    domain: Domain,
    q: np.ndarray,
    qc: np.ndarray,
    present: np.ndarray,
    robot: int,
    cells: Sequence[int],
    width: float = 7.5,
) -> Figure:
    """Fig. 3 from a learned IDL run: one :func:`draw_q_relation` panel per cell in ``cells``,
    titled "(a) R1 at (2, 1)" etc., with a legend of the action colours."""
    k = len(cells)
    fig, axes = new_figure(width, width / k * domain.height / domain.width + 0.9, 1, k)
    for i, (ax, s) in enumerate(zip(axes[0], cells)):
        r, c = domain.coords[s]
        draw_q_relation(
            ax,
            domain,
            q,
            qc,
            present,
            robot,
            s,
            title=f"({chr(ord('a') + i)}) R{robot + 1} at ({r}, {c})",
        )
    handles: list[Artist] = [
        Rectangle((0, 0), 1, 1, facecolor=col, edgecolor=GRID_COLOR, label=f"Q_c greedy {a}")
        for a, col in zip(ACTIONS, ACTION_COLORS)
    ]
    handles.append(
        Rectangle((0, 0), 1, 1, facecolor=TIE_COLOR, edgecolor=GRID_COLOR, label="Q_c tie")
    )
    handles.append(Line2D([], [], color="black", lw=1.8, marker=">", label="Q_i greedy"))
    fig.legend(handles=handles, loc="outside lower center", ncol=3, frameon=False)
    return fig


__all__ += ["ACTION_COLORS", "draw_q_relation", "plot_q_relation", "q_relation_frame"]


def mark_robot_cells(ax: Axes, domain: Domain, label_size: float | None = None) -> None:
    """Mark the robots' start and goal cells without covering a cell's centre (where a heat
    map writes its value): a frame in the robot's colour (dashed for a goal) and a small
    label in the cell's top-left corner (R1, R2; G1, G2, or G when the goal is shared)."""
    size = 0.75 * (label_size if label_size is not None else _cell_label_size(ax, domain))
    marks = _robot_marks(domain)
    for s, items in marks.items():
        r, c = domain.coords[s]
        for i, (text, color, style) in enumerate(items):
            inset = 0.06 + 0.08 * i
            ax.add_patch(
                Rectangle(
                    (c + inset, r + inset),
                    1 - 2 * inset,
                    1 - 2 * inset,
                    fill=False,
                    edgecolor=color,
                    linestyle=style,
                    linewidth=1.6,
                    zorder=7,
                )
            )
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
