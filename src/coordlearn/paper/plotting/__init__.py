"""The book's figures, by subject: :mod:`.style` (colours, the matplotlib style and the figure
factory), :mod:`.maps` (grid maps), :mod:`.mdp_figures` (the company MDP and Lemma 1) and
:mod:`.q_relation` (Fig. 3).  Markdown tables are :func:`coordlearn.paper.tables.md_table`.

Every function draws on a matplotlib ``Axes`` or returns a ``matplotlib.figure.Figure`` built
without pyplot, so a notebook cell shows exactly the figure it returns (no global pyplot state,
no figure drawn twice).  Importing changes no matplotlib setting; :func:`setup` fixes the
backend (Agg) and the style once per notebook.  A chapter imports this package
(``from coordlearn.paper import plotting``) and calls ``plotting.draw_domain`` and so on.
"""

from __future__ import annotations

from coordlearn.paper.plotting.maps import (
    Heat,
    draw_domain,
    draw_domains,
    mark_robot_cells,
    thin_walls,
)
from coordlearn.paper.plotting.mdp_figures import draw_mdp, plot_lemma_check
from coordlearn.paper.plotting.q_relation import (
    ACTION_COLORS,
    draw_q_relation,
    plot_q_relation,
    q_relation_frame,
)
from coordlearn.paper.plotting.style import (
    APPROACH_LINESTYLES,
    READING_COLORS,
    ROBOT_COLORS,
    STYLE,
    approach_line,
    new_figure,
    reading_color,
    setup,
)

__all__ = [
    "ACTION_COLORS",
    "APPROACH_LINESTYLES",
    "READING_COLORS",
    "ROBOT_COLORS",
    "STYLE",
    "Heat",
    "approach_line",
    "draw_domain",
    "draw_domains",
    "draw_mdp",
    "draw_q_relation",
    "mark_robot_cells",
    "new_figure",
    "plot_lemma_check",
    "plot_q_relation",
    "q_relation_frame",
    "reading_color",
    "setup",
    "thin_walls",
]
