"""The book's one look: the colours of robots, readings and approaches, the matplotlib style,
and the figure factory every drawing starts from (a ``Figure`` without pyplot).
"""

from __future__ import annotations

from typing import Any

import matplotlib
import numpy as np
from matplotlib.figure import Figure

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
