"""The chapter "More than two robots" reads committed results that the code computes now.

``data/results/future-teams``, ``future-delayed`` and ``future-cq`` are written by
``python -m coordlearn.experiment.future_work all --jobs 2`` (about three minutes on two
cores).  These tests hold them to two things:

* their two-robot cells are the book's Tables II and III (``data/results/identified``), run
  again under the same reading and seeds, digit for digit: the chapter's reading is the
  book's, and at n = 2 the team learners are the two-robot learners;
* a few cells of each part, run again at the full protocol, give the committed rows, so a
  change of the code that moves the chapter's numbers fails here until they are run again.

And the chapter's interval (Welch's) is checked against SciPy's own.
"""

from __future__ import annotations

import io

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from coordlearn.experiment import future_work as fw
from coordlearn.experiment.readings import IDENTIFIED
from coordlearn.paper import future_work as fwp
from coordlearn.paper.compare import results_dir

COLUMNS = ["states", "q_values", "reward", "reward_ci95", "collision_fraction", "steps"]


def committed(part: str) -> pd.DataFrame:
    return pd.read_csv(fw.folder(part) / "summary.csv")


def books_rows() -> pd.DataFrame:
    return pd.read_csv(results_dir("identified") / "summary.csv").set_index(["domain", "approach"])


def test_the_chapters_reading_is_the_books():
    base, params, seed = fw.base_reading(fw.grid_path())
    assert base.dynamics == IDENTIFIED.dynamics and base.robot_cells == IDENTIFIED.robot_cells
    assert (params.runs, params.episodes, params.averaged_episodes, seed) == (25, 10_000, 2_000, 0)


def test_the_cq_parts_paper_rows_are_the_books_tables():
    cq = committed("cq").set_index(["domain", "approach"])
    ours = cq.drop(index="CQ", level="approach")
    assert len(ours) == 45  # nine maps, five approaches
    pd.testing.assert_frame_equal(ours[COLUMNS], books_rows().loc[ours.index, COLUMNS])


def test_the_delayed_rule_at_k_1_is_the_books_idl():
    delayed = committed("delayed")
    k1 = delayed[delayed["xi_window"] == 1].set_index(["domain", "approach"])
    assert len(k1) == 9
    pd.testing.assert_frame_equal(k1[COLUMNS], books_rows().loc[k1.index, COLUMNS])
    # and a longer window does move IDL (the option is not ignored)
    k100 = delayed[delayed["xi_window"] == 100].set_index(["domain", "approach"])
    assert (k100["joint_states"] != k1.loc[k100.index, "joint_states"]).all()


def test_two_robot_teams_are_the_books_cells():
    teams = committed("teams")
    two = teams[teams["robots"] == 2].copy()
    assert len(two) == len(fw.TEAM_MAPS) * len(fw.TEAM_APPROACHES)
    two["approach"] = two["approach"].replace({"IDL-PAIRWISE": "IDL", "IDL-POOLED": "IDL"})
    book = books_rows()
    for _, row in two.iterrows():
        expected = book.loc[(row["domain"], row["approach"])]
        assert [row[c] for c in COLUMNS] == [expected[c] for c in COLUMNS], row["domain"]


def _as_committed(frame: pd.DataFrame) -> pd.DataFrame:
    # the committed files carry six significant digits
    buf = io.StringIO()
    frame.to_csv(buf, index=False, float_format="%.6g")
    buf.seek(0)
    return pd.read_csv(buf)


@pytest.mark.parametrize(
    ("part", "labels", "domain", "approach"),
    [
        ("teams", {"robots": 3}, "TR", "IDL-POOLED"),
        ("teams", {"robots": 4}, "HG", "IDL-PAIRWISE"),
        ("teams", {"robots": 3}, "HG", "JSAL"),
        ("delayed", {"xi_window": 100}, "TTG", "IDL"),
        ("cq", {}, "TR", "CQ"),
    ],
)
def test_committed_cells_are_reproduced(part, labels, domain, approach):
    base, params, seed = fw.base_reading(fw.grid_path())
    cells = [
        c
        for c in fw.part_cells(part, base)
        if c.labels == labels and (c.domain, c.approach) == (domain, approach)
    ]
    assert len(cells) == 1
    one = fw.Part(part, cells, params, seed)
    fw.run_part(one, jobs=1, progress=False)
    ours = _as_committed(fw.frames(one)["summary.csv"])
    keys = [*labels, "domain", "approach"]
    mine = committed(part).set_index(keys).loc[[tuple(ours[k].iloc[0] for k in keys)]]
    cols = [c for c in mine.columns if c in ours.columns and c not in keys]
    pd.testing.assert_frame_equal(
        ours.set_index(keys)[cols], mine[cols], check_exact=False, rtol=1e-9, check_dtype=False
    )


def test_welch_is_scipys_interval():
    rng = np.random.default_rng(3)
    a, b = rng.normal(1.0, 2.0, 25), rng.normal(0.0, 0.5, 19)
    diff, half = fwp.welch(a, b)
    ci = stats.ttest_ind(a, b, equal_var=False).confidence_interval(0.95)
    assert diff == pytest.approx(a.mean() - b.mean())
    assert (diff - half, diff + half) == pytest.approx((ci.low, ci.high))


def test_the_chapters_loader_refuses_a_changed_or_unsealed_folder(tmp_path):
    import shutil

    from coordlearn.experiment.manifest import MANIFEST_FILE, ManifestError

    copy = tmp_path / "future-delayed"
    shutil.copytree(fw.folder("delayed"), copy)
    assert len(fwp.load("delayed", tmp_path)["summary"]) == 27
    summary = copy / "summary.csv"
    summary.write_text(summary.read_text().replace("13.4191", "13.4192", 1))
    with pytest.raises(
        ManifestError, match="summary.csv does not match its manifest.*future_work delayed"
    ):
        fwp.load("delayed", tmp_path)
    (copy / MANIFEST_FILE).unlink()
    with pytest.raises(ManifestError, match="no MANIFEST.csv proves what it holds"):
        fwp.load("delayed", tmp_path)


def test_the_chapters_tables_show_every_cell_and_mark_what_did_not_run():
    teams = fwp.load("teams")["summary"]
    shown = fwp.teams_table(teams)
    assert len(shown) == len(teams) == 72
    not_run = shown[teams["status"] != "ran"]
    assert len(not_run) == 6 and set(not_run["reward"]) == {"–"}
    assert fwp.plus_minus(13.419, 0.5612) == "13.42 ± 0.56"
    conj = fwp.conjecture_table(fwp.conjecture(fwp.load("teams")["runs"]))
    assert list(conj.columns[:2]) == ["n", "map"] and len(conj) == 12
    assert set(conj["performance"]) <= {"pairwise better", "pooled better", "no difference"}
    cq = fwp.cq_table(fwp.load("cq")["summary"])
    assert (cq["approach"] == "CQ (reference)").sum() == 9
