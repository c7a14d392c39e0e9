"""Fig. 3 helpers of coordlearn.paper.plotting: q_relation_frame, draw_q_relation and
plot_q_relation."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from coordlearn.env.domains import load_domain
from coordlearn.paper import plotting


@pytest.fixture(scope="module")
def tables():
    """Hand-made IDL tables on HG: robot 1 at (2, 1) holds two joint states."""
    hg = load_domain("HG")
    n = hg.n_cells
    q = np.zeros((2, n, 4))
    qc = np.zeros((2, n * n, 4))
    present = np.zeros((2, n * n), dtype=bool)
    s = hg.cell(2, 1)
    q[0, s] = [1.0, 3.0, 2.0, 0.0]  # greedy E, into the doorway
    q[0, hg.cell(2, 2)] = [0.0, 10.0, 0.0, 0.0]
    q[0, hg.cell(3, 1)] = [4.0, 0.0, 0.0, 0.0]
    door = hg.cell(2, 2)
    qc[0, s * n + door] = [0.0, -5.0, 3.5, 0.0]  # other robot in the doorway: step aside (S)
    present[0, s * n + door] = True
    far = hg.cell(0, 4)
    qc[0, s * n + far] = [2.0, 2.0, 1.0, 0.0]  # a tie between N and E
    present[0, s * n + far] = True
    return hg, q, qc, present, s


def test_frame_rows_and_greedy(tables):
    hg, q, qc, present, s = tables
    frame = plotting.q_relation_frame(hg, q, qc, present, 0, [s])
    assert list(frame["table"]) == ["Q_i", "Q_c", "Q_c"]
    assert list(frame["other robot at"]) == ["", "(0, 4)", "(2, 2)"]  # cell order
    assert list(frame["greedy"]) == ["E", "N/E", "S"]
    assert frame.loc[0, "E"] == 3.0 and frame.loc[2, "S"] == 3.5
    assert "γ max Q_i(s')" not in frame.columns


def test_frame_bootstrap_column(tables):
    hg, q, qc, present, s = tables
    frame = plotting.q_relation_frame(hg, q, qc, present, 0, [s], gamma=0.5)
    col = frame["γ max Q_i(s')"]
    assert col[0] == pytest.approx(0.5 * 10.0)  # E from (2, 1) enters the doorway
    assert col[2] == pytest.approx(0.5 * 4.0)  # S from (2, 1) goes to (3, 1)
    assert col[1] == pytest.approx(0.5 * 0.0)  # tie N/E: the first, N, goes to (1, 1)


def test_frame_other_robot_ignored(tables):
    hg, q, qc, present, s = tables
    frame = plotting.q_relation_frame(hg, q, qc, present, 1, [s])
    assert list(frame["table"]) == ["Q_i"]


def test_figure(tables):
    hg, q, qc, present, s = tables
    plotting.setup()
    fig = plotting.plot_q_relation(hg, q, qc, present, 0, [s, hg.cell(2, 3)])
    assert isinstance(fig, Figure)
    axes = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in axes] == ["(a) R1 at (2, 1)", "(b) R1 at (2, 3)"]
    texts = [t.get_text() for t in axes[0].texts]
    assert {"S", "N/E", "R1", "G1"} <= set(texts)
    fig.canvas.draw()  # renders without error
