"""The book's robustness tables and figures (coordlearn.paper.robustness) on small constructed
sweeps, with expectations worked out by hand: which reading, which rows, which words."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from matplotlib.colors import to_hex
from matplotlib.layout_engine import ConstrainedLayoutEngine

from coordlearn.experiment import multiverse as mv
from coordlearn.experiment.manifest import write_manifest
from coordlearn.experiment.reporting import paper_tables
from coordlearn.paper import robust_claims as rc
from coordlearn.paper import robustness as rb
from coordlearn.paper.claims import CLAIMS

PAPER = paper_tables()
BASE = PAPER[PAPER["approach"].isin(mv.BASELINES)].reset_index(drop=True)
KEYS = [c.key for c in CLAIMS]


def baseline(rid: str, shift: float = 0.0) -> pd.DataFrame:
    """The paper's IL and JSAL rows moved by ``shift`` of each (floored) interval, as one
    reading of a sweep's summary (our intervals zero)."""
    t = BASE.drop(columns=["table"]).copy()
    for col in mv.COLUMNS:
        unit = np.maximum(t[mv.CI[col]], mv.FLOORS[col])
        t[col] = t[col] + shift * unit
        t[mv.CI[col]] = 0.0
    t.insert(0, "reading_id", rid)
    return t


def write_screen(folder, summary: pd.DataFrame, names: dict[str, str]) -> None:
    summary.to_csv(folder / "summary.csv", index=False)
    pd.DataFrame({"reading_id": list(names), "name": list(names.values())}).to_csv(
        folder / "readings.csv", index=False
    )
    write_manifest(folder)  # a sweep's folder proves what it holds (readers verify it)


def verdict_table(holds: dict[str, list[bool]], ids: list[str]) -> pd.DataFrame:
    """A verdicts table: every claim under every reading, holding where ``holds`` says
    (a claim not named holds everywhere)."""
    rows = [
        {"reading_id": rid, "claim": k, "holds": holds.get(k, [True] * len(ids))[i], "numbers": ""}
        for k in KEYS
        for i, rid in enumerate(ids)
    ]
    return pd.DataFrame(rows)


def judged(
    names: list[str], holds: dict[str, list[bool]], summary: pd.DataFrame | None = None
) -> rb.SweepClaims:
    ids = [f"r{i}" for i in range(len(names))]
    readings = pd.DataFrame({"reading_id": ids, "name": names})
    return rb.SweepClaims(
        readings,
        pd.DataFrame() if summary is None else summary,
        {rid: None for rid in ids},  # type: ignore[misc]
        verdict_table(holds, ids),
        pd.DataFrame(),
    )


# ....................................................................... screens


def test_screen_scores_rank_the_readings_best_first_and_keep_their_names(tmp_path):
    summary = pd.concat([baseline("r1", 0.0), baseline("r2", 0.5), baseline("r3", 0.5)])
    # "NA" is a name, not a missing value; equal scores are ordered by name (a before b)
    write_screen(tmp_path, summary, {"r1": "NA", "r2": "b", "r3": "a"})
    table = rb.screen_scores("ignored", folder=tmp_path)
    assert table.columns.tolist() == [
        "reading_id",
        "mean_z",
        "pooled_z",
        "worst_row",
        "rank_mean_z",
        "rank_pooled_z",
        "rank_worst_row",
        "name",
    ]
    assert table["name"].tolist() == ["NA", "a", "b"]
    assert table["reading_id"].tolist() == ["r1", "r3", "r2"]
    assert table.index.tolist() == [0, 1, 2]
    assert table["mean_z"].tolist() == pytest.approx([0.0, 0.5, 0.5])
    assert table["rank_mean_z"].tolist() == [1, 2, 2]


def test_screen_scores_and_worst_rows_read_the_committed_folder_by_name(tmp_path, monkeypatch):
    folder = tmp_path / "sweep" / "tiny"
    folder.mkdir(parents=True)
    write_screen(folder, pd.concat([baseline("r1", 1.0), baseline("r2")]), {"r1": "x", "r2": "y"})
    monkeypatch.setenv("COORDLEARN_DATA", str(tmp_path))
    assert rb.sweep_dir("tiny") == folder
    assert rb.screen_scores("tiny")["name"].tolist() == ["y", "x"]
    assert rb.worst_rows("tiny", "x")["z"].tolist() == pytest.approx([1.0, 1.0, 1.0])


def test_worst_rows_are_the_readings_own_largest_misfits(tmp_path):
    one = baseline("r1")
    hg_il = (one["domain"] == "HG") & (one["approach"] == "IL")
    ttg_js = (one["domain"] == "TTG") & (one["approach"] == "JSAL")
    one.loc[hg_il, "reward"] += 3 * 0.19  # 3 of the paper's intervals (0.19)
    unit = max(float(BASE.loc[ttg_js.to_numpy(), "steps_ci95"].iloc[0]), 0.1)
    one.loc[ttg_js, "steps"] += 2 * unit  # 2 of the paper's intervals
    # another reading, further off everywhere, must not leak into r1's rows
    write_screen(tmp_path, pd.concat([one, baseline("r2", 9.0)]), {"r1": "NA", "r2": "far"})
    worst = rb.worst_rows("s", "NA", n=2, folder=tmp_path)
    assert worst.columns.tolist() == ["domain", "approach", "column", "ours", "paper", "z"]
    assert worst[["domain", "approach", "column"]].values.tolist() == [
        ["HG", "IL", "reward"],
        ["TTG", "JSAL", "steps"],
    ]
    assert worst["z"].tolist() == pytest.approx([3.0, 2.0])
    assert worst["paper"].iloc[0] == 0.16 and worst["ours"].iloc[0] == pytest.approx(0.73)
    assert worst.index.tolist() == [0, 1]
    assert len(rb.worst_rows("s", "NA", folder=tmp_path)) == 3  # three rows by default
    with pytest.raises(KeyError, match=r"^\"no reading named 'zz' in "):
        rb.worst_rows("s", "zz", folder=tmp_path)


def test_cross_validation_names_the_chosen_reading_and_keeps_six_columns():
    small_good = baseline("small_good")
    small_good.loc[small_good["domain"].isin(mv.LARGE_DOMAINS), "reward"] += 5.0
    summary = pd.concat([small_good, baseline("even", 1.0)])
    table = pd.DataFrame({"reading_id": ["small_good", "even"], "name": ["sg", "ev"]})
    cv = rb.cross_validation(summary, table)
    assert cv.columns.tolist() == ["objective", "on", "reading", "rank", "score", "best"]
    raw = mv.cross_validate(mv.misfits(summary))
    assert cv["objective"].tolist() == raw["objective"].tolist()
    assert cv["on"].tolist() == raw["chosen on"].tolist() == ["small"] * 3 + ["large"] * 3
    assert cv["rank"].tolist() == raw["rank there"].tolist()
    assert cv["score"].tolist() == raw["score there"].tolist()
    assert cv["best"].tolist() == raw["best there"].tolist()
    by = cv.set_index(["objective", "on"])
    assert by.loc[("mean_z", "small"), "reading"] == "sg"
    assert by.loc[("mean_z", "large"), "reading"] == "ev"
    # a table with labels (the pooled screens'): the label names the reading
    labelled = table.assign(label=["SG", "EV"])
    assert (
        rb.cross_validation(summary, labelled)
        .set_index(["objective", "on"])
        .loc[("mean_z", "small"), "reading"]
        == "SG"
    )
    # a reading the table does not name stays a row, without a name
    partial = rb.cross_validation(summary, table.iloc[:1]).set_index(["objective", "on"])
    assert len(partial) == 6 and pd.isna(partial.loc[("mean_z", "large"), "reading"])


def test_factor_effects_split_a_name_at_its_first_equals_sign():
    table = pd.DataFrame({"name": ["base", "a=1=2", "a=3", "b=x"], "mean_z": [5.0, 6.0, 5.5, 4.0]})
    effects = rb.factor_effects(table, "base")
    assert effects.columns.tolist() == [
        "open point",
        "best value",
        "best change",
        "worst value",
        "worst change",
    ]
    assert effects.values.tolist() == [["b", "x", -1.0, "x", -1.0], ["a", "3", 0.5, "1=2", 1.0]]
    assert effects.index.tolist() == [0, 1]


# ....................................................................... claims over a sweep


def test_margin_summary_and_the_claims_of_a_sweep(tmp_path, monkeypatch):
    from coordlearn.experiment.readings import get_reading
    from coordlearn.experiment.run_keys import reading_id
    from coordlearn.paper import compare

    folder = tmp_path / "sweep" / "two"
    folder.mkdir(parents=True)
    rows, sums = [], []
    for name in ("literal", "identified"):
        r = get_reading(name)
        rid = reading_id(r)
        rows.append({"reading_id": rid, "name": name, **r.fields()})
        sums.append(compare.load_summary(name).assign(reading_id=rid))
    pd.DataFrame(rows).to_csv(folder / "readings.csv", index=False)
    summary = pd.concat(sums)
    summary.to_csv(folder / "summary.csv", index=False)
    write_manifest(folder)
    monkeypatch.setenv("COORDLEARN_DATA", str(tmp_path))
    got = rb.sweep_claims("two")
    ids = [reading_id(get_reading(n)) for n in ("literal", "identified")]
    assert got.readings["reading_id"].tolist() == ids and len(got.summary) == 90
    assert list(got.evidence) == ids
    assert got.verdicts.equals(rc.verdicts(got.evidence))
    assert got.margins["name"].tolist() == ["literal"] * 3 + ["identified"] * 3
    assert got.margins["claim"].tolist() == [m.claim for m in rc.MARGINS] * 2
    same = rb.sweep_claims("other name", folder=folder)
    assert same.verdicts.equals(got.verdicts)
    # chapter 8's table gets the sweep's robust share of each claim, as text
    claims = pd.DataFrame({"claim": KEYS}, index=range(10, 23))
    column = rb.robust_share_column(claims, "two")
    shares = rc.robust_shares(got.verdicts)["share"]
    assert column.index.tolist() == list(range(10, 23))
    assert column.tolist() == [f"{s:.2f}" for s in shares]
    assert set(column) <= {"0.00", "0.50", "1.00"}
    with pytest.raises(ValueError, match=r"^expected one row per claim \(13\), got 12$"):
        rb.robust_share_column(claims.iloc[1:], "two")
    # the margins' range and share per headline claim
    m = rb.margin_summary(got)
    assert m.columns.tolist() == ["claim", "holds if", "lowest", "highest", "share"]
    for _, row in m.iterrows():
        g = got.margins[got.margins["claim"] == row["claim"]]
        assert (row["lowest"], row["highest"]) == (g["value"].min(), g["value"].max())
        assert row["share"] == g["holds"].mean()


def test_the_plausible_table_and_its_short_column_names():
    ids = [f"r{i}" for i in range(6)]
    claims = rb.SweepClaims(
        pd.DataFrame({"reading_id": ids, "name": ids, "environment.step_cap": [1] * 3 + [2] * 3}),
        pd.DataFrame(),
        {},
        verdict_table({"idl_beats_il": [True] * 3 + [False] * 3}, ids),
        pd.DataFrame(),
    )
    table = rb.plausible_table(claims).set_index("claim")  # values of 3 readings count
    assert table.columns.tolist() == ["share", "hinges on", "low", "high"]
    assert table.loc["idl_beats_il"].tolist() == [0.5, "step_cap", "0.00 (2)", "1.00 (1)"]
    assert table.loc["step_order"].tolist() == [1.0, "nothing", "", ""]
    # values held by fewer readings than min_readings are left out: then nothing is left
    few = rb.hinges(claims, min_readings=4)
    assert few.columns.tolist() == ["claim", "share"] and few["share"].iloc[0] == 0.5


def test_hinges_pick_the_factor_with_the_largest_swing_and_compact_levels():
    ids = [f"r{i}" for i in range(4)]
    claims = rb.SweepClaims(
        pd.DataFrame(
            {
                "reading_id": ids,
                "name": ["a", "b", "c", "d"],
                "environment.step_cap": [1, 1, 2, 2],  # idl_beats_il's share 1.0 vs 0.5
                "baselines.tie_break": ["x", "y", "x", "y"],  # 1.0 vs 0.5 too, listed later
                "environment.action_noise": [0, 0, 0, 0],  # one value: not a factor
                "robot_cells": ['{"SUNY": [[1, 2], [7, 2]]}', '{"SUNY": [[1, 2], [7, 2]]}']
                + ["", ""],
            }
        ),
        pd.DataFrame(),
        {},
        verdict_table({"idl_beats_il": [True, True, True, False]}, ids),
        pd.DataFrame(),
    )
    h = rb.hinges(claims, min_readings=2).set_index("claim")
    # step_cap and robot cells swing by 0.5 alike: the first in the table's order wins
    assert h.loc["idl_beats_il"].tolist() == [0.75, "step_cap", "0.50 (2)", "1.00 (1)"]
    cells = rb.SweepClaims(
        claims.readings.drop(columns=["environment.step_cap", "baselines.tie_break"]),
        pd.DataFrame(),
        {},
        verdict_table({"idl_beats_il": [False, True, True, True]}, ids),
        pd.DataFrame(),
    )
    h = rb.hinges(cells, min_readings=2).set_index("claim")
    assert h.loc["idl_beats_il", "hinges most on"] == "SUNY cells"
    assert h.loc["idl_beats_il", "lowest"] == "0.50 ([[1,2],[7,2]])"
    assert h.loc["idl_beats_il", "highest"] == "1.00 (map)"
    assert rb.factor_words("robot_cells.SUNY") == "SUNY cells"
    assert rb.factor_words("blocked_cells.MIT") == "MIT blocked cells"
    assert rb.factor_words("environment.step_cap") == "step_cap"
    assert rb.factor_words("step_cap") == "step_cap"


def test_factor_columns_split_the_map_fields_per_domain():
    readings = pd.DataFrame(
        {
            "reading_id": ["a", "b"],
            "robot_cells": ['{"SUNY": [[1, 2], [7, 2]], "CIT": [[0, 0], [1, 1]]}', ""],
            "blocked_cells": ["", '{"MIT": [[3, 4]]}'],
        }
    )
    out = rb.factor_columns(readings)
    assert out.columns.tolist() == [
        "reading_id",
        "robot_cells.CIT",
        "robot_cells.SUNY",
        "blocked_cells.MIT",
    ]
    assert out["robot_cells.CIT"].tolist() == ["[[0, 0], [1, 1]]", "map"]
    assert out["blocked_cells.MIT"].tolist() == ["map", "[[3, 4]]"]
    assert readings.columns.tolist() == ["reading_id", "robot_cells", "blocked_cells"]
    assert rb._map_cells(float("nan")) == {} and rb._map_cells("") == {}
    assert rb._map_cells('{"MIT": []}') == {"MIT": []}


def test_the_verdict_words_and_what_would_settle_them():
    n = 10
    holds = {
        "idl_beats_il": [True] * 9 + [False],  # 9 of 10: robust
        "step_order": [True] + [False] * 9,  # 1 of 10: fails throughout
        "idl_q_share": [True] * 5 + [False] * 5,  # hinges on a guess
    }
    names = [f"n{i}" for i in range(n)]
    claims = judged(names, holds)
    claims.readings["environment.step_cap"] = [1] * 5 + [2] * 5
    words = rb.conclusion(claims).set_index("claim")
    assert words.columns.tolist() == ["robust share", "verdict", "what would settle it"]
    assert words.loc["idl_beats_il"].tolist() == [
        0.9,
        "robust",
        "nothing more: it holds across the readings",
    ]
    assert words.loc["step_order"].tolist() == [
        0.1,
        "fails throughout",
        "not the open points we vary: the authors' code, or rules the text omits",
    ]
    assert words.loc["idl_q_share"].tolist() == [0.5, "hinges on a guess", rb._settle("step_cap")]
    assert rb._settle("nothing") == "the paper's rules for several open points together"
    assert rb._settle("SUNY cells") == "the robots' start cells on SUNY (not in the paper)"
    invented = "whether the paper's runs had any action_noise (an invented rule)"
    assert rb._settle("action_noise") == invented
    # the exact fractions: 27 and 3 of 30, 0 of 1, and no reading at all
    assert rb.robust_verdict(27, 30) == "robust"
    assert rb.robust_verdict(26, 30) == "hinges on a guess"
    assert rb.robust_verdict(3, 30) == "fails throughout"
    assert rb.robust_verdict(4, 30) == "hinges on a guess"
    assert rb.robust_verdict(0, 1) == "fails throughout" and rb.robust_verdict(1, 1) == "robust"
    with pytest.raises(ValueError, match="^a verdict needs at least one reading, got 0$"):
        rb.robust_verdict(0, 0)


def test_before_and_after_put_both_sweeps_shares_and_verdicts_side_by_side():
    before = judged([f"b{i}" for i in range(10)], {"idl_beats_il": [True] * 5 + [False] * 5})
    after = judged([f"a{i}" for i in range(4)], {"idl_beats_il": [False] * 4})
    table = rb.before_after(before, after)
    assert table.columns.tolist() == [
        "claim",
        "share before",
        "verdict before",
        "share after",
        "verdict after",
    ]
    assert table["claim"].tolist() == KEYS
    row = table.set_index("claim").loc["idl_beats_il"].tolist()
    assert row == [0.5, "hinges on a guess", 0.0, "fails throughout"]
    assert table.set_index("claim").loc["step_order"].tolist() == [1.0, "robust", 1.0, "robust"]


def test_the_claim_table_gives_each_screens_base_verdict_and_share():
    one = judged(["base", "x", "y", "z"], {"idl_beats_il": [True, False, False, True]})
    two = judged(["other", "base"], {"idl_beats_il": [True, False], "step_order": [False] * 2})
    table = rb.claim_table({"base": one, "other": two}).set_index("claim")
    assert table.columns.tolist() == ["base", "base share", "other", "other share"]
    assert table.loc["idl_beats_il"].tolist() == ["holds", 0.5, "holds", 0.5]
    assert table.loc["step_order"].tolist() == ["holds", 1.0, "fails", 0.0]
    assert table.index.tolist() == KEYS


def paper_as(rid: str, **moves: float) -> pd.DataFrame:
    """The paper's 45 rows as one reading of a sweep's summary, columns moved by ``moves``."""
    t = PAPER.drop(columns=["table"]).copy()
    for col, by in moves.items():
        t[col] = t[col] + by
    t.insert(0, "reading_id", rid)
    return t


def test_range_counts_count_the_papers_values_inside_our_range():
    exact = judged(["e"], {}, paper_as("r0"))
    moved = judged(["m"], {}, paper_as("r0", reward=100.0, states=0.5))
    counts = rb.range_counts({"exact": exact, "moved": moved})
    assert counts.columns.tolist() == ["column", "exact", "moved", "of"]
    assert counts["column"].tolist() == list(rc.TABLE_COLUMNS)
    assert counts["exact"].tolist() == [45] * 5
    # reward 100 off is outside every interval; States have no interval: 0.5 off is outside
    assert counts["moved"].tolist() == [0, 45, 45, 0, 45]
    assert counts["of"].tolist() == [45] * 5
    assert counts["of"].dtype == int and counts["moved"].dtype == int


def test_row_ranges_say_inside_by_the_papers_interval_or_no():
    low, high = paper_as("r0"), paper_as("r1")
    row = {
        (d, a): (PAPER["domain"] == d) & (PAPER["approach"] == a)
        for d, a in [("HG", "IL"), ("TTG", "IL"), ("TR", "IL"), ("TTG", "JSAL"), ("HG", "JSAL")]
    }
    low["reward"] -= 1.0
    high["reward"] += 1.0
    # TR IL: our lowest is the paper's value; TTG JSAL: our highest is
    low.loc[row[("TR", "IL")].to_numpy(), "reward"] += 1.0
    high.loc[row[("TTG", "JSAL")].to_numpy(), "reward"] -= 1.0
    # HG IL (0.16 +- 0.19): both 0.1 above it, within its half-width; TTG IL: 5 above
    for t in (low, high):
        t.loc[row[("HG", "IL")].to_numpy(), "reward"] = 0.26
    hg_il = PAPER.loc[row[("HG", "IL")], "reward"].iloc[0]
    ttg_il = PAPER.loc[row[("TTG", "IL")], "reward"].iloc[0]
    for t in (low, high):
        t.loc[row[("TTG", "IL")].to_numpy(), "reward"] = ttg_il + 5.0
    claims = judged(["a", "b"], {}, pd.concat([low, high]))
    out = rb.row_ranges(claims)
    assert out.columns.tolist() == ["domain", "approach", "paper", "low", "high", "inside"]
    assert len(out) == 45
    got = out.set_index(["domain", "approach"])["inside"]
    assert got[("HG", "IL")] == "by the paper's interval" and hg_il == 0.16
    assert got[("TTG", "IL")] == "no"
    assert got[("TR", "IL")] == "yes" and got[("TTG", "JSAL")] == "yes"
    assert got[("HG", "JSAL")] == "yes"
    assert (got == "yes").sum() == 43
    steps = rb.row_ranges(claims, "steps").set_index(["domain", "approach"])
    assert (steps["inside"] == "yes").all()  # our steps are the paper's under both readings
    assert steps.loc[("HG", "IL"), "low"] == 12.5


# ....................................................................... departures


MAPPED = pd.DataFrame(
    {
        "reading_id": ["o", "c", "d", "e", "f"],
        "name": ["base", "c", "d", "e", "f"],
        "environment.step_cap": [1000, 500, 1000, 1000, 1000],
        "robot_cells": ['{"CIT": [[0, 0], [1, 1]]}'] * 2
        + ['{"CIT": [[0, 0], [1, 1]]}', "", '{"CIT": [[0, 0], [1, 1]]}'],
        "blocked_cells": ['{"MIT": [[1, 1]]}', '{"MIT": [[1, 1]]}', '{"MIT": [[3, 4]]}']
        + ['{"MIT": [[1, 1]]}', ""],
    }
)


def test_changes_from_name_each_departure_from_a_named_reading_in_words():
    import json

    from coordlearn.experiment.readings import READINGS

    ident = READINGS["identified"].fields()
    cells = json.loads(ident["robot_cells"])
    assert ident["environment.step_cap"] == 500 and ident["blocked_cells"] == ""
    moved = json.dumps({**cells, "SUNY": [[1, 2], [7, 2]]})
    no_cit = json.dumps({d: c for d, c in cells.items() if d != "CIT"})
    readings = pd.DataFrame(
        {
            "reading_id": list("cdefg"),
            "name": list("cdefg"),
            "environment.step_cap": [1000, 500, 500, 500, 250],
            "robot_cells": [ident["robot_cells"], moved, no_cit, ident["robot_cells"], ""],
            "blocked_cells": ["", "", "", '{"MIT": [[3, 4]]}', '{"MIT": [[3, 4]]}'],
        }
    )
    assert rb.changes_from(readings, "c") == ["step_cap = 1000"]
    assert rb.changes_from(readings, "d", "identified") == ["SUNY cells = [[1, 2], [7, 2]]"]
    assert rb.changes_from(readings, "e") == ["CIT cells = the map file"]
    assert rb.changes_from(readings, "f") == ["MIT blocked cells = [[3, 4]]"]
    assert rb.changes_from(readings, "g") == [
        "step_cap = 250",
        "CIT cells = the map file",
        "MIT cells = the map file",
        "PTG cells = the map file",
        "SUNY cells = the map file",
        "MIT blocked cells = [[3, 4]]",
    ]
    assert rb.departures(MAPPED, "base") == {
        "o": [],
        "c": ["environment.step_cap"],
        "d": ["blocked_cells.MIT"],
        "e": ["robot_cells.CIT"],
        "f": ["blocked_cells.MIT"],
    }


# ....................................................................... figures


def scores_table() -> pd.DataFrame:
    return pd.DataFrame(
        {
            "name": ["a", "b", "c", "d"],
            "mean_z": [3.0, 1.0, 2.0, 4.0],
            "pooled_z": [1.0, 4.0, 3.0, 2.0],
            "worst_row": [5.0, 6.0, 7.0, 8.0],
        }
    )


def test_the_score_curve_sorts_each_objective_and_marks_the_named_readings():
    fig = rb.score_curve(scores_table(), {"b": "#ff0000", "zz": "#00ff00"}, width=6.0)
    assert tuple(fig.get_size_inches()) == (6.0, 2.6)
    axes = fig.axes
    assert [ax.get_title() for ax in axes] == ["mean_z", "pooled_z", "worst_row"]
    for ax, key, at in zip(axes, ("mean_z", "pooled_z", "worst_row"), (1, 4, 2)):
        every, mark = ax.get_lines()  # no line for "zz", which is not in the table
        assert every.get_xdata().tolist() == [1, 2, 3, 4]
        assert every.get_ydata().tolist() == sorted(scores_table()[key])
        assert mark.get_xdata().tolist() == [at]
        b = float(scores_table().set_index("name").loc["b", key])
        assert mark.get_ydata().tolist() == [b]
        assert to_hex(mark.get_color()) == "#ff0000" and mark.get_label() == "b"
        assert ax.get_yscale() == "log" and ax.get_xlabel() == "rank"
    assert axes[0].get_ylabel() == "misfit (log scale)" and axes[1].get_ylabel() == ""
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == ["b"]
    labelled = rb.score_curve(scores_table(), {"b": "red"}, labels={"b": "the best"})
    assert [t.get_text() for t in labelled.legends[0].get_texts()] == ["the best"]
    assert labelled.get_size_inches()[0] == 7.0


def spec_inputs():
    readings = MAPPED.copy()
    margins = []
    values = {"idl_near_jsal": [3.0, 0.5, 2.0, 0.5, 9.0], "idl_beats_cl": [1, -1, 2, 0, 3]}
    values["idl_q_share"] = [0.01, 0.2, 0.02, 0.03, 0.5]
    for m in rc.MARGINS:
        for rid, name, v in zip(readings["reading_id"], readings["name"], values[m.claim]):
            margins.append(
                {"reading_id": rid, "name": name, "claim": m.claim, "value": float(v)}
                | {"holds": m.holds(float(v))}
            )
    return pd.DataFrame(margins), readings


def test_a_specification_curve_draws_the_sorted_margins_and_the_departures():
    table, readings = spec_inputs()
    margin = rc.get_margin("idl_near_jsal")
    fig = rb.spec_curve(table, readings, margin, base="base", width=5.0)
    # one open point and two map fields: the lower panel has three rows of 0.19 inches
    used = ["environment.step_cap", "blocked_cells.MIT", "robot_cells.CIT"]
    assert fig.get_size_inches().tolist() == pytest.approx([5.0, 2.4 + 0.19 * 3])
    top, bottom = fig.axes
    assert isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine)
    assert top.get_shared_x_axes().joined(top, bottom)
    assert top.get_gridspec().get_height_ratios() == pytest.approx([2.4, 0.19 * 3])
    # sorted by margin, ties by name: c (0.5), e (0.5), d (2.0), base (3.0), f (9.0)
    dots = top.collections[0]
    assert dots.get_offsets().tolist() == [[0, 0.5], [1, 0.5], [2, 2.0], [3, 3.0], [4, 9.0]]
    colors = [to_hex(c) for c in dots.get_facecolors()]
    holds, fails = rb.HOLDS_COLOR, rb.FAILS_COLOR
    assert colors == [holds, holds, fails, fails, fails]
    assert top.collections[1].get_offsets().tolist() == [[3, 3.0]]
    assert [t.get_text() for t in top.get_legend().get_texts()] == ["base"]
    (line,) = top.get_lines()
    assert list(line.get_ydata()) == [margin.threshold] * 2
    assert top.get_title() == f"idl_near_jsal: {margin.label}" and top.get_ylabel() == "margin"
    assert [t.get_text() for t in bottom.get_yticklabels()] == ["step_cap", "MIT", "CIT"]
    assert bottom.get_ylim() == (len(used) - 0.5, -0.5)
    # which readings depart in each field, row by row (x: their places in the sorted order)
    rows = [c.get_offsets().tolist() for c in bottom.collections]
    assert rows == [[[0, 0]], [[2, 1], [4, 1]], [[1, 2]]]
    assert bottom.get_xlabel() == "readings, sorted by the margin (5)"
    # without the base reading among them: no mark, no legend
    other = rb.spec_curve(table, readings, margin, base="identified")
    assert len(other.axes[0].collections) == 1 and other.axes[0].get_legend() is None


def test_the_specification_curves_are_one_figure_with_a_panel_per_claim():
    table, readings = spec_inputs()
    fig = rb.spec_curves(table, readings, base="base", width=6.0)
    subs = fig.subfigs
    assert len(subs) == 3
    assert isinstance(fig.get_layout_engine(), ConstrainedLayoutEngine)
    assert [sub.axes[0].get_gridspec().get_height_ratios() for sub in subs] == [
        pytest.approx([2.4, 0.19 * 3])
    ] * 3
    assert all(sub.axes[0].get_shared_x_axes().joined(*sub.axes) for sub in subs)
    assert [sub.bbox_relative.height for sub in subs] == pytest.approx([1 / 3] * 3)
    titles = [sub.axes[0].get_title() for sub in subs]
    assert titles == [f"({k}) {m.claim}: {m.label}" for k, m in zip("abc", rc.MARGINS)]
    assert fig.get_size_inches().tolist() == pytest.approx([6.0, 3 * (2.4 + 0.35 + 0.19 * 3)])
    top = subs[1].axes[0]  # idl_beats_cl: -1 (c), 0 (e), 1 (base), 2 (d), 3 (f)
    assert top.collections[0].get_offsets()[:, 1].tolist() == [-1, 0, 1, 2, 3]
    assert top.collections[1].get_offsets().tolist() == [[2, 1.0]]
    assert [list(ln.get_ydata()) for ln in top.get_lines()] == [[0.0, 0.0]]
    one = rb.spec_curves(table, readings, base="base", margins=rc.MARGINS[2:])
    assert len(one.subfigs) == 1 and one.get_size_inches()[0] == 7.0
    assert one.subfigs[0].axes[0].get_title().startswith("(a) idl_q_share: ")
