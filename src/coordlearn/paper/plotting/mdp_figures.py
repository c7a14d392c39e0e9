"""The figures of chapters 2 and 4: the company MDP as a state-transition drawing and the
numerical check of Lemma 1.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyArrowPatch

from coordlearn.paper.plotting.style import ROBOT_COLORS, new_figure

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
    """A state-transition drawing of a small MDP (:class:`coordlearn.paper.mdp.MDP`).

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
    [nu, mu]; panel (b) scatters the random instances of :func:`coordlearn.paper.lemma.check_many`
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
