"""The multiverse's grid files for the noise re-run and the plausible set
(coordlearn.experiment.plausible)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from coordlearn.experiment import multiverse as mv
from coordlearn.experiment import plausible as pl
from coordlearn.experiment.grid_file import load_grid
from coordlearn.experiment.manifest import write_manifest
from coordlearn.experiment.readings import get_reading
from coordlearn.experiment.reporting import paper_tables
from coordlearn.experiment.run_keys import reading_id
from coordlearn.learners import approach_names

PAPER = paper_tables()
NAMED = ("screen-identified", "screen-literal")  # committed complete


def table(**scores: list[float]) -> pd.DataFrame:
    t = pd.DataFrame({"reading_id": list("abcdef"), "name": list("abcdef"), **scores})
    for key in scores:
        t[f"rank_{key}"] = t[key].rank(method="min").astype(int)
    return t


SCORES = table(
    mean_z=[1.0, 1.2, 5.0, 1.1, 9.0, 3.0],
    pooled_z=[2.0, 2.1, 2.2, 9.0, 9.5, 2.05],
    worst_row=[10.0, 11.0, 10.5, 12.0, 40.0, 30.0],
)


def test_the_best_readings_are_the_union_of_each_objectives_top():
    # top 2: mean_z a, d; pooled_z a, f; worst_row a, c.  Worst ranks: a 1, and c, d, f all
    # 5 (c: 5, 4, 2; d: 2, 5, 4; f: 4, 2, 5), their ties broken by mean_z (d 1.1, f 3, c 5)
    assert pl.best_readings(SCORES, top=2) == ["a", "d", "f", "c"]


def test_the_plausible_set_is_within_the_noise_under_every_objective_and_filled_up():
    noise = {"mean_z": 0.25, "pooled_z": 0.15, "worst_row": 1.0}
    ids, strict = pl.plausible_ids(SCORES, noise, minimum=1)
    assert (ids, strict) == (["a", "b"], 2)  # b: 0.2, 0.1, 1.0 from the best
    ids, strict = pl.plausible_ids(SCORES, noise, minimum=4)
    assert strict == 2 and ids[:2] == ["a", "b"] and len(ids) == 4
    assert set(ids[2:]) <= set("cdef")


def test_the_noise_grid_lists_the_best_screened_readings_under_seed_1(tmp_path):
    text = pl.noise_grid(screens=NAMED, top=3)
    path = tmp_path / "noise.toml"
    path.write_text(text)
    grid = load_grid(path)
    assert grid.mode == "list" and grid.seed == pl.NOISE_SEED and grid.approaches == ("IL", "JSAL")
    readings, summary = pl.pooled(NAMED)
    expected = pl.best_readings(pl.scored(readings, summary), top=3)
    assert [reading_id(r) for r in grid.readings()] == expected
    assert 3 <= len(expected) <= 9 and text.startswith("# The multiverse's noise sweep")


def test_a_missing_screen_is_one_line_and_status_2(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("COORDLEARN_DATA", str(tmp_path))
    assert pl.main(["noise"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is not complete (no summary.csv)" in err
    assert "coordlearn sweep data/sweep/screen-identified.toml" in err
    assert not (tmp_path / "sweep" / "noise.toml").exists()


# ....................................................................... a constructed data folder


def _baseline(rid: str, shift: float) -> pd.DataFrame:
    """The paper's IL and JSAL rows moved by ``shift`` of each (floored) interval."""
    t = PAPER[PAPER["approach"].isin(mv.BASELINES)].drop(columns=["table"]).copy()
    for col in mv.COLUMNS:
        t[col] = t[col] + shift * np.maximum(t[mv.CI[col]], mv.FLOORS[col])
        t[mv.CI[col]] = 0.0
    t.insert(0, "reading_id", rid)
    return t


LONG = "x" * 41  # longer than LABEL_WIDTH (40): a sample's name


def _write(folder, rows: list[tuple[str, str, int, float]]) -> None:
    """A screen's readings and summary; the summary names its screen (so that the same
    reading's rows in two screens differ in that column only)."""
    folder.mkdir(parents=True, exist_ok=True)
    fields = get_reading("literal").fields()
    pd.DataFrame(
        [
            {"reading_id": rid, "name": name, **fields, "environment.step_cap": cap}
            for rid, name, cap, _ in rows
        ]
    ).to_csv(folder / "readings.csv", index=False)
    summary = pd.concat([_baseline(rid, shift) for rid, _, _, shift in rows])
    summary.assign(screen=folder.name).to_csv(folder / "summary.csv", index=False)
    write_manifest(folder)  # a sweep's folder proves what it holds (readers verify it)


@pytest.fixture
def data(tmp_path, monkeypatch):
    """The three screens (b in two of them) and a noise re-run of a and b, in a data folder
    of their own."""
    sweep = tmp_path / "data" / "sweep"
    _write(sweep / "screen-identified", [("a", "NA", 1000, 0.0), ("b", "b", 250, 0.5)])
    _write(sweep / "screen-literal", [("b", "b", 250, 0.5), ("d", "d", 400, 1.0)])
    _write(sweep / "screen-sample", [("c", LONG, 300, 3.0)])
    _write(sweep / "noise", [("a", "NA", 1000, 0.2), ("b", "b", 250, 0.4)])
    monkeypatch.setenv("COORDLEARN_DATA", str(tmp_path / "data"))
    return sweep


def test_pooled_screens_hold_each_reading_once_with_a_short_label(data):
    assert pl.sweep_folder("noise") == data / "noise"
    readings, summary = pl.pooled()
    assert readings["reading_id"].tolist() == ["a", "b", "d", "c"]
    assert readings["label"].tolist() == ["NA", "b", "d", "sample-001"]  # NA: a name, kept
    assert readings.index.tolist() == [0, 1, 2, 3]
    assert len(summary) == 4 * 18 and summary.index.tolist() == list(range(72))
    assert summary["reading_id"].value_counts().to_dict() == {"a": 18, "b": 18, "d": 18, "c": 18}
    table = pl.scored(readings, summary)
    assert table["reading_id"].tolist() == ["a", "b", "d", "c"]
    assert table[["name", "label"]].iloc[3].tolist() == [LONG, "sample-001"]
    assert table.index.tolist() == [0, 1, 2, 3]
    plain = pl.scored(readings.drop(columns="label"), summary)
    assert "label" not in plain and plain["name"].tolist() == ["NA", "b", "d", LONG]
    # a screen's readings with names of 40 characters are their own labels
    one, _ = pl.pooled(("screen-sample",))
    assert one["label"].tolist() == ["sample-001"]
    short = data / "screen-short"
    _write(short, [("e", "y" * 40, 1000, 0.0)])
    assert pl.pooled(("screen-short",))[0]["label"].tolist() == ["y" * 40]


def test_the_noise_of_the_scores_from_the_noise_sweep(data):
    noise, changes = pl.noise_of()
    # a moved by 0.2 of an interval, b by 0.1: nine changes in ten lie within 0.19
    assert noise == pytest.approx({"mean_z": 0.19, "pooled_z": 0.19, "worst_row": 0.19})
    assert changes.set_index("reading_id")["mean_z_change"].to_dict() == pytest.approx(
        {"a": 0.2, "b": 0.1}
    )


def test_the_plausible_grid_is_filled_up_by_worst_rank_and_says_so(data, tmp_path):
    assert pl.main(["set"]) == 0
    text = (data / "plausible.toml").read_text()
    assert text == pl.plausible_grid()
    comment = [line.removeprefix("# ") for line in text.splitlines() if line.startswith("#")]
    assert comment == [
        "The multiverse's plausible set on all 45 cells: 1 of the 4 screened",
        "readings lie within the noise of the best under every objective "
        "(mean_z 0.19, pooled_z 0.19, worst_row 0.19);",
        "the next 3 by worst rank fill it to 30 (a rule of this reproduction).",
        "Written by: python -m coordlearn.experiment.plausible set",
        "  coordlearn sweep data/sweep/plausible.toml --out data/sweep/plausible --jobs 2",
    ]
    grid = load_grid(data / "plausible.toml")
    assert grid.mode == "list" and grid.seed == 0 and grid.base == "literal"
    assert grid.approaches == tuple(approach_names()) and len(grid.domains) == 9
    assert (grid.runs, grid.episodes, grid.window) == (25, 10_000, 2_000)
    assert list(grid.reuse) == [data / name for name in (*pl.SCREENS, *pl.TABLES)]
    caps = [r.fields()["environment.step_cap"] for r in grid.readings()]
    assert caps == [1000, 250, 400, 300]  # a, b, d, c: by worst rank


def test_a_plausible_set_large_enough_is_not_filled(data):
    _write(data / "noise", [("a", "NA", 1000, 5.0), ("b", "b", 250, 0.4)])
    # changes 5.0 and 0.1: the noise 0.1 + 0.9 * 4.9 = 4.51 covers every reading
    text = pl.plausible_grid()
    comment = [line.removeprefix("# ") for line in text.splitlines() if line.startswith("#")]
    assert comment[:3] == [
        "The multiverse's plausible set on all 45 cells: 4 of the 4 screened",
        "readings lie within the noise of the best under every objective "
        "(mean_z 4.51, pooled_z 4.51, worst_row 4.51).",
        "Written by: python -m coordlearn.experiment.plausible set",
    ]


def test_the_noise_grid_and_its_command(data):
    text = pl.noise_grid(top=1)
    comment = [line.removeprefix("# ") for line in text.splitlines() if line.startswith("#")]
    assert comment == [
        "The multiverse's noise sweep: the 1 readings among the 1 best under",
        "each objective of the 4 readings of the screens (screen-identified, screen-literal,"
        " screen-sample),",
        "on the 18 IL and JSAL cells under a second master seed (1).",
        "Written by: python -m coordlearn.experiment.plausible noise",
        "  coordlearn sweep data/sweep/noise.toml --out data/sweep/noise --jobs 2",
    ]
    path = data / "one.toml"
    path.write_text(text)
    grid = load_grid(path)
    assert (grid.runs, grid.episodes, grid.window, grid.seed) == (25, 10_000, 2_000, 1)
    assert len(grid.domains) == 9 and not grid.reuse and grid.base == "literal"
    assert [r.fields()["environment.step_cap"] for r in grid.readings()] == [1000]
    assert pl.main(["noise"]) == 0  # the ten best under each objective: all four
    grid = load_grid(data / "noise.toml")
    assert [r.fields()["environment.step_cap"] for r in grid.readings()] == [1000, 250, 400, 300]


def test_the_worst_rank_is_the_largest_rank_over_the_objectives():
    assert pl.worst_rank(SCORES).tolist() == [1, 3, 5, 5, 6, 5]
    ids, strict = pl.plausible_ids(SCORES, {"mean_z": 0.0, "pooled_z": 0.0, "worst_row": 0.0})
    # a alone is plausible; the default fills up to 30, so every reading is listed once,
    # by worst rank and then mean_z: a 1, b 3, d 5 (1.1), f 5 (3.0), c 5 (5.0), e 6
    assert strict == 1 and ids == ["a", "b", "d", "f", "c", "e"]
    assert pl.best_readings(SCORES) == ["a", "b", "d", "f", "c", "e"]  # the top 10: all


def test_a_reading_in_two_screens_keeps_its_first_label_and_rows(data):
    _write(data / "screen-literal", [("b", "b", 250, 0.5), ("c", LONG, 300, 3.0)])
    readings, summary = pl.pooled()
    assert readings["reading_id"].tolist() == ["a", "b", "c"]
    assert readings["label"].tolist() == ["NA", "b", "literal-002"]  # not sample-001 too
    assert "index" not in readings and "index" not in summary
    assert len(summary) == 3 * 18
    assert set(summary.loc[summary["reading_id"] == "b", "screen"]) == {"screen-identified"}
    table = pl.scored(readings, summary)
    assert "index" not in table and table.index.tolist() == [0, 1, 2]


def test_the_command_line_of_the_grid_files(data, capsys):
    assert pl.main(["noise"]) == 0
    assert capsys.readouterr().out == f"wrote {data / 'noise.toml'}\n"
    with pytest.raises(SystemExit) as stop:
        pl.main(["bogus"])
    assert stop.value.code == 2
    with pytest.raises(SystemExit):
        pl.main(["--help"])
    out = capsys.readouterr().out
    assert out.startswith("usage: python -m coordlearn.experiment.plausible [-h] {noise,set}")
    assert "write the grid file of the noise sweep or of the plausible set" in out
