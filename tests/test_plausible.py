"""The multiverse's grid files for the noise re-run and the plausible set
(coordlearn.experiment.plausible)."""

from __future__ import annotations

import pandas as pd

from coordlearn.experiment import plausible as pl
from coordlearn.experiment.grid_file import load_grid
from coordlearn.experiment.run_keys import reading_id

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
