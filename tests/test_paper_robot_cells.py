"""The robot-cell study as the book shows it (``coordlearn.paper.robot_cells``) and the
before/after table of chapter 10 (``robustness.before_after``), on the committed sweeps."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from coordlearn.experiment import multiverse as mv  # noqa: E402
from coordlearn.experiment import robot_cells as rc  # noqa: E402
from coordlearn.experiment.readings import IDENTIFIED  # noqa: E402
from coordlearn.experiment.reporting import paper_tables  # noqa: E402
from coordlearn.paper import robot_cells as prc  # noqa: E402
from coordlearn.paper import robust_claims, robustness  # noqa: E402


def test_the_plausible_table_is_the_paper_then_each_plausible_pair_at_25_runs():
    table = prc.plausible_table("PTG")
    paper = paper_tables().set_index(["domain", "approach"])
    first = table.iloc[0]
    assert first["base"] == "paper" and first["IL reward"] == paper.loc[("PTG", "IL"), "reward"]
    cells = rc.plausible_cells()
    mine = cells[cells["domain"] == "PTG"]
    assert len(table) == 1 + len(mine)
    # a row is the re-run (seed 0) of that pair's reading
    summary = pd.read_csv(rc.complete_folder(rc.RERUN) / "summary.csv", dtype={"reading_id": str})
    one = mine.iloc[0]
    row = summary[
        (summary["reading_id"] == one["reading_id"])
        & (summary["domain"] == "PTG")
        & (summary["approach"] == "JSAL")
    ]
    assert table.iloc[1]["JSAL step"] == pytest.approx(float(row["steps"].iloc[0]))
    assert table.iloc[1]["base"] == prc.BASE_LABELS[one["base"]]


def test_held_out_compares_cl_and_idl_rows_in_the_papers_half_widths():
    paper = paper_tables()
    rows = paper[paper["domain"].isin(rc.MAPS)].copy()
    assert prc.held_out(rows)["inside"].all()  # the paper against itself: z = 0 everywhere
    cell = (rows["domain"] == "PTG") & (rows["approach"] == "IDL")
    half = max(float(rows.loc[cell, "reward_ci95"].iloc[0]), mv.FLOORS["reward"])
    rows.loc[cell, "reward"] += 1.5 * half
    out = prc.held_out(rows).set_index(["domain", "approach", "column"])
    got = out.loc[("PTG", "IDL", "reward")]
    assert got["z"] == pytest.approx(1.5) and not got["inside"] and got["within_two"]
    assert len(out) == len(rc.MAPS) * 3 * len(mv.COLUMNS)
    assert set(out.index.get_level_values("approach")) == {"CL1", "CL2", "IDL"}


def test_the_study_figure_has_a_panel_per_base_and_marks_the_chosen_pair():
    fig = prc.plot_study("MIT", chosen=IDENTIFIED.robot_cells["MIT"])
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in panels] == [
        f"MIT, base: {prc.BASE_LABELS[b]}" for b in rc.BASES
    ]
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels[-1] == "identified" and "old candidates" in labels


def test_before_after_gives_each_claims_share_and_verdict_on_both_sweeps():
    before = robustness.sweep_claims("plausible")
    after = robustness.sweep_claims(robustness.VERDICT_SWEEP)
    table = robustness.before_after(before, after).set_index("claim")
    assert list(table.index) == [c.key for c in robust_claims.CLAIMS]
    for side, judged in (("before", before), ("after", after)):
        shares = robust_claims.robust_shares(judged.verdicts).set_index("claim")["share"]
        assert table[f"share {side}"].tolist() == pytest.approx(shares.loc[table.index].tolist())
        robust = table[f"share {side}"] >= float(robustness.ROBUST)
        assert ((table[f"verdict {side}"] == "robust") == robust).all()
    assert len(after.evidence) == rc.ASSIGNMENTS * len(before.evidence)
