"""Fig. 3: how the coordinated Q-values Q_c relate to a robot's own Q_i, cell by cell."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from coordlearn.env.domains import ACTIONS, OFFSETS, Domain
from coordlearn.paper.plotting.maps import cell_label_size, draw_domain
from coordlearn.paper.plotting.style import GRID_COLOR, ROBOT_COLORS, new_figure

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
    (:class:`coordlearn.learners.idl.IDLTables`); Q_c row s_i * N + s_j is robot i's at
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
    size = cell_label_size(ax, domain)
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
