"""The tables behind Figs. 5 to 7 (coordlearn.paper.figures), on the committed results."""

import numpy as np
import pandas as pd
import pytest

from coordlearn.env.domains import SMALL_DOMAINS, load_domain
from coordlearn.experiment.reporting import transitions_frame
from coordlearn.paper import figures
from coordlearn.paper.compare import load_summary, results_dir

READINGS = [r for r in ("literal", "identified") if (results_dir(r) / "summary.csv").exists()]
pytestmark = pytest.mark.skipif(not READINGS, reason="no committed results")


@pytest.fixture(scope="module")
def fig5_table():
    fig, table = figures.fig5(readings=READINGS)
    assert len(fig.axes) >= len(READINGS) * len(SMALL_DOMAINS)
    return table


def test_fig5_has_a_row_per_reading_domain_approach(fig5_table):
    assert len(fig5_table) == len(READINGS) * len(SMALL_DOMAINS) * len(figures.APPROACHES)
    assert {str(e) for e in figures.CHECKPOINTS} <= set(fig5_table.columns)
    assert fig5_table[[str(e) for e in figures.CHECKPOINTS]].notna().all().all()


def test_fig5_last_2000_matches_the_summary(fig5_table):
    # The summary's reward is the mean over the last 2,000 episodes, the mean of the last
    # 40 bins of 50 episodes.
    for reading in READINGS:
        summary = load_summary(reading).set_index(["domain", "approach"])
        t = fig5_table[fig5_table["reading"] == reading]
        for row in t.itertuples():
            want = summary.loc[(row.domain, row.approach), "reward"]
            assert row._9 == pytest.approx(want, abs=0.01)


def test_fig5_rewards_are_possible(fig5_table):
    vals = fig5_table[[str(e) for e in figures.CHECKPOINTS]].to_numpy()
    # Per-robot episode return: at most +20 and at least -10 plus bounded wall bumps.
    assert (vals <= 20.0).all()
    assert (vals > -1000.0).all()


def test_transition_counts_on_a_tiny_trajectory():
    dom = load_domain("HG")
    a, b, c = dom.cell(2, 1), dom.cell(2, 2), dom.cell(2, 3)
    traj = pd.DataFrame(
        {
            "domain": "HG",
            "approach": "IL",
            "run": [0, 0, 0, 0, 0, 0],
            "episode": [1, 1, 1, 2, 2, 2],
            "t": [0, 1, 2, 0, 1, 2],
            "robot1_cell": [a, b, b, a, b, b],
            "robot2_cell": [c, c, b, c, c, c],
        }
    )
    moves = transitions_frame(traj)
    assert (moves["episodes"] == 2).all()
    counts = figures.transition_counts(moves, np.array([a, b, c]))
    r1 = counts[counts["robot"] == 1]
    assert r1[["from_cell", "to_cell", "count"]].values.tolist() == [[a, b, 2]]
    r2 = counts[counts["robot"] == 2]
    assert r2[["from_cell", "to_cell", "count"]].values.tolist() == [[c, b, 1]]
    coll = counts[counts["robot"] == 0]
    assert coll[["from_cell", "count"]].values.tolist() == [[b, 1]]  # episode 1 ends on b


@pytest.mark.parametrize("reading", READINGS)
def test_fig6_transitions_are_single_moves_near_the_doorway(reading):
    _, table = figures.fig6(reading, top=5)
    dom = load_domain("HG")
    door = dom.cell(*figures.HG_DOORWAY)
    assert set(table["approach"]) == {"IL", "CL1", "IDL", "JSAL"}
    assert (table["episodes"] == 25 * 50).all()
    moves = table[table["robot"] != "both"]
    assert (moves.groupby(["approach", "robot"]).size() <= 5).all()
    for row in moves.itertuples():
        s = dom.cell(*map(int, row[3].strip("()").split(",")))
        u = dom.cell(*map(int, row.to.strip("()").split(",")))
        assert dom.distances[s, u] == 1
        assert dom.distances[door, s] <= 2 and dom.distances[door, u] <= 2
    assert np.allclose(table["per 100 episodes"], 100 * table["count"] / table["episodes"])
    # The collisions counted near the doorway cannot exceed the collisions of the summary.
    summary = load_summary(reading).set_index(["domain", "approach"])
    for a, g in table[table["robot"] == "both"].groupby("approach"):
        share = g["count"].sum() / g["episodes"].iloc[0]
        assert share <= summary.loc[("HG", a), "collision_fraction"] + 0.05


def test_fig6_il_collides_most_at_the_doorway():
    reading = "identified" if "identified" in READINGS else READINGS[0]
    _, table = figures.fig6(reading)
    coll = table[table["robot"] == "both"].groupby("approach")["count"].sum()
    assert coll.idxmax() == "IL"


def test_fig7_dependence_table():
    fig, table = figures.fig7(readings=READINGS)
    assert table["dependence"].between(0.0, 1.0).all()
    for reading in READINGS:
        for d in SMALL_DOMAINS:
            g = table[(table["reading"] == reading) & (table["domain"] == d)]
            assert sorted(g["cell"]) == list(range(load_domain(d).n_cells))
    top = figures.top_cells(table, k=3)
    assert len(top) == len(READINGS) * len(SMALL_DOMAINS)
    for row in top.itertuples():
        g = table[(table["reading"] == row.reading) & (table["domain"] == row.domain)]
        assert row[3] == pytest.approx(g["dependence"].mean())
        best = g["dependence"].max()
        assert f"{best:.2f}" in row[4].split(";")[0]


def test_fig8a_legend_names_both_readings_and_the_marks():
    from coordlearn.experiment import identify
    from coordlearn.experiment.readings import FIRST_IDENTIFIED

    readings = identify.load_identification("readings")
    fig = figures.fig8a(readings, identify.candidate_of(readings, FIRST_IDENTIFIED.dynamics))
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels[:2] == ["identified reading", "literal reading"]
    assert "second coordinate-descent step" in labels and "best score + 0.1" in labels


def test_fig7_marks_the_robots_start_and_goal_cells():
    from matplotlib.patches import Rectangle

    fig, _ = figures.fig7(readings=READINGS[:1], domains=("HG",))
    texts = {t.get_text() for t in fig.axes[0].texts}
    assert {"R1", "R2", "G1", "G2"} <= texts
    frames = [p for p in fig.axes[0].patches if isinstance(p, Rectangle) and not p.get_fill()]
    assert len(frames) == 4


def test_fig6_writes_counts_only_when_asked():
    fig, table = figures.fig6(READINGS[0])
    assert not any(t.get_text().isdigit() for ax in fig.axes for t in ax.texts)
    fig, table = figures.fig6(READINGS[0], labels=True)
    counts = {str(n) for n in table[table["robot"] != "both"]["count"]}
    assert counts <= {t.get_text() for ax in fig.axes for t in ax.texts}
