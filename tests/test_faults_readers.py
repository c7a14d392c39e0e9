"""The last readers and their refusals (issue 18, items 4 and 2).

``plausible`` and ``identify`` refuse bad numbers, missing columns, empty files and
unwritable targets with one line, ``coordlearn: error: ...`` and exit 2 (never a traceback,
and never a grid built from a column the paper's side of a merge silently filled in); the
identification study's folder has a manifest, written in the same atomic step as its tables,
and its readers (a resumed study, ``load_identification``) verify it; the book's readers of
result and sweep folders verify their manifests.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pandas as pd
import pytest

from coordlearn import cli, paths
from coordlearn.experiment import identify
from coordlearn.experiment import plausible as pl
from coordlearn.experiment.manifest import ManifestError, verify, write_manifest
from test_plausible import LONG, _write

#: the committed results ($COORDLEARN_DATA where it is set: a mutation run works in a copy)
DATA = paths.data_dir()


def one_error(capsys) -> str:
    err = capsys.readouterr().err
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("coordlearn: error: "), err
    assert "Traceback" not in err
    return lines[0]


# ------------------------------------------------------------------ plausible


@pytest.fixture
def screens(tmp_path, monkeypatch):
    sweep = tmp_path / "data" / "sweep"
    _write(sweep / "screen-identified", [("a", "NA", 1000, 0.0), ("b", "b", 250, 0.5)])
    _write(sweep / "screen-literal", [("b", "b", 250, 0.5), ("d", "d", 400, 1.0)])
    _write(sweep / "screen-sample", [("c", LONG, 300, 3.0)])
    _write(sweep / "noise", [("a", "NA", 1000, 0.2), ("b", "b", 250, 0.4)])
    monkeypatch.setenv("COORDLEARN_DATA", str(tmp_path / "data"))
    return sweep


def _drop(col):
    return lambda p: pd.read_csv(p).drop(columns=col).to_csv(p, index=False)


def _set(col, value, row=0):
    def damage(p):
        t = pd.read_csv(p)
        t[col] = t[col].astype(object)
        t.loc[row, col] = value
        t.to_csv(p, index=False)

    return damage


def _header_only(p):
    p.write_text(p.read_text().splitlines()[0] + "\n")


def _short(p):
    t = pd.read_csv(p)
    t.iloc[:-1].to_csv(p, index=False)  # one baseline row of a reading gone


def _twice(p):
    t = pd.read_csv(p)
    pd.concat([t, t.iloc[:1]]).to_csv(p, index=False)


DAMAGE = {
    "summary empty": ("summary.csv", lambda p: p.write_text(""), "empty"),
    "summary header only": ("summary.csv", _header_only, "no rows"),
    "summary no reward": ("summary.csv", _drop("reward"), "no column reward"),
    "summary no steps_ci95": ("summary.csv", _drop("steps_ci95"), "no column steps_ci95"),
    "summary no domain": ("summary.csv", _drop("domain"), "no column domain"),
    "summary reward text": ("summary.csv", _set("reward", "abc"), "reward is 'abc'"),
    "summary reward inf": ("summary.csv", _set("reward", "inf"), "reward is 'inf'"),
    "summary reward blank": ("summary.csv", _set("reward", None), "reward is blank"),
    "summary steps -inf": ("summary.csv", _set("steps", "-inf"), "steps is '-inf'"),
    "summary a row short": ("summary.csv", _short, "of the 18 baseline rows"),
    "summary a row twice": ("summary.csv", _twice, "(some twice)"),
    "summary not text": ("summary.csv", lambda p: p.write_bytes(b"\xff\xfe\x00x"), "summary.csv"),
    "readings empty": ("readings.csv", lambda p: p.write_text(""), "empty"),
    "readings no name": ("readings.csv", _drop("name"), "no column name"),
    "readings bad value": (
        "readings.csv",
        _set("environment.step_cap", "abc"),
        "readings.csv, line 2",
    ),
}


@pytest.mark.parametrize("step", ["noise", "set"])
@pytest.mark.parametrize("case", sorted(DAMAGE))
def test_plausible_refuses_damaged_screens_with_one_line(screens, capsys, case, step):
    name, damage, words = DAMAGE[case]
    path = screens / "screen-identified" / name
    damage(path)
    write_manifest(path.parent)  # re-sealed: the rows themselves must be checked on read
    assert pl.main([step]) == 2
    line = one_error(capsys)
    assert words in line and "screen-identified" in line
    assert not (screens / f"{'noise' if step == 'noise' else 'plausible'}.toml").exists()


def test_plausible_refuses_a_damaged_noise_sweep(screens, capsys):
    _drop("reward")(screens / "noise" / "summary.csv")
    write_manifest(screens / "noise")
    assert pl.main(["set"]) == 2
    assert "noise/summary.csv: no column reward" in one_error(capsys)


def test_plausible_messages_say_error(screens, capsys):
    shutil.rmtree(screens / "screen-literal")
    assert pl.main(["noise"]) == 2
    assert "is not complete (no summary.csv)" in one_error(capsys)
    _set("reward", 3.0)(screens / "screen-identified" / "summary.csv")  # not re-sealed
    assert pl.main(["noise"]) == 2
    assert "does not match its manifest" in one_error(capsys)


@pytest.mark.parametrize("step", ["noise", "set"])
def test_plausible_refuses_an_unwritable_grid_file(screens, capsys, step):
    (screens / f"{'noise' if step == 'noise' else 'plausible'}.toml").mkdir()
    assert pl.main([step]) == 2
    assert "it is not a regular file" in one_error(capsys)


def test_plausible_still_writes_an_intact_grid(screens, capsys):
    assert pl.main(["noise"]) == 0
    assert (screens / "noise.toml").read_text() == pl.noise_grid()


# ------------------------------------------------------------------ identify


IDENTIFY = ["identify", "--runs", "2", "--episodes", "2001"]


def _study(tmp_path, files: dict[str, str], seal: bool = True) -> Path:
    out = tmp_path / "study"
    out.mkdir()
    for name, text in files.items():
        (out / name).write_text(text)
    if seal:
        write_manifest(out)
    return out


@pytest.mark.parametrize(
    ("files", "stage", "words"),
    [
        ({"runs.csv": ""}, "all", "runs.csv: empty"),
        ({"runs.csv": "key,candidate\n"}, "all", "runs.csv: no column domain"),
        ({"rows.csv": "a\n1\n"}, "cells", "readings.csv: no such file"),
        ({"readings.csv": "candidate,score\n"}, "cells", "readings.csv: no candidates"),
        ({"readings.csv": "name\nx\n"}, "cells", "readings.csv: no column candidate, score"),
    ],
)
def test_identify_refuses_damaged_tables_with_one_line(tmp_path, capsys, files, stage, words):
    out = _study(tmp_path, files)
    assert cli.main([*IDENTIFY, "--stage", stage, "--out", str(out)]) == 2
    line = one_error(capsys)
    assert words in line and str(out) in line


def test_identify_refuses_tables_its_manifest_does_not_prove(tmp_path, capsys):
    runs = identify.load_identification("runs")
    out = _study(tmp_path, {"runs.csv": runs.head(40).to_csv(index=False)})
    (out / "runs.csv").write_text((out / "runs.csv").read_text() + "x,y\n")  # after the seal
    assert cli.main([*IDENTIFY, "--out", str(out)]) == 2
    assert "runs.csv does not match its manifest" in one_error(capsys)
    unsealed = tmp_path / "unsealed"
    unsealed.mkdir()
    (unsealed / "runs.csv").write_text(runs.head(40).to_csv(index=False))
    assert cli.main([*IDENTIFY, "--out", str(unsealed)]) == 2
    assert "no MANIFEST.csv proves what it holds" in one_error(capsys)


@pytest.mark.parametrize("episodes", ["2", "2000"])
def test_identify_names_the_flag_of_too_few_episodes(tmp_path, capsys, episodes):
    out = tmp_path / "study"
    assert cli.main(["identify", "--runs", "2", "--episodes", episodes, "--out", str(out)]) == 2
    assert "--episodes must be above 2000" in one_error(capsys)
    assert not out.exists()


def test_identify_pool_refuses_an_unwritable_out(capsys):
    assert cli.main(["identify", "--stage", "pool", "--out", "/proc/coordlearn-nowhere/x"]) == 2
    assert "cannot write to /proc/coordlearn-nowhere/x" in one_error(capsys)


# ------------------------------------------------------------------ the study's manifest


def test_the_committed_identification_is_sealed_and_read_verified(tmp_path):
    assert verify(DATA / "identification")  # its manifest proves every table
    copy = tmp_path / "identification"
    shutil.copytree(DATA / "identification", copy)
    for table in ("readings", "rows", "cells", "runs", "identified"):
        assert identify.load_identification(table, copy).equals(identify.load_identification(table))
    rows = (copy / "rows.csv").read_text().splitlines(keepends=True)
    (copy / "rows.csv").write_text("".join([*rows, rows[-1]]))  # a duplicated line
    with pytest.raises(ManifestError, match="rows.csv does not match its manifest"):
        identify.load_identification("readings", copy)


def test_the_study_writes_its_tables_with_their_manifest(tmp_path):
    from coordlearn.params import Parameters

    params = Parameters(runs=2, episodes=300, averaged_episodes=100)
    study = identify.Study(tmp_path / "s", params, seed=0, jobs=1)
    study.score(identify.Candidate("literal", identify.LITERAL.dynamics), ("HG",))
    assert sorted(p.name for p in (tmp_path / "s").iterdir()) == ["MANIFEST.csv", "runs.csv"]
    assert verify(tmp_path / "s")
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no swap left
    again = identify.Study(tmp_path / "s", params, seed=0, jobs=1)  # resumes from it
    assert len(again.runs) == 4
    with open(tmp_path / "s" / "runs.csv", "a") as fh:
        fh.write("x\n")
    with pytest.raises(ManifestError, match="runs.csv does not match"):
        identify.Study(tmp_path / "s", params, seed=0, jobs=1)


# ------------------------------------------------------------------ the book's readers


def test_the_books_readers_verify_result_folders(tmp_path):
    from coordlearn.paper import compare, figures

    copy = tmp_path / "literal"
    shutil.copytree(DATA / "results" / "literal", copy)
    assert compare.load_summary("literal", copy).equals(compare.load_summary("literal"))
    assert len(figures.load_transitions("literal", copy)) > 0
    text = (copy / "summary.csv").read_text()
    (copy / "summary.csv").write_text(text.replace("HG,IL,", "HG,IL,", 1)[:-1] + "9\n")
    for read in (
        compare.load_summary,
        compare.load_degrees,
        figures.load_curves,
        figures.load_transitions,
    ):
        with pytest.raises(ManifestError, match="summary.csv does not match its manifest"):
            read("literal", copy)


def test_the_books_readers_verify_sweep_folders(tmp_path):
    from coordlearn.paper import robust_claims, robustness

    copy = tmp_path / "screen-literal"
    shutil.copytree(DATA / "sweep" / "screen-literal", copy)
    assert len(robustness.screen_scores("screen-literal", copy)) > 0
    lines = (copy / "readings.csv").read_text().splitlines(keepends=True)
    (copy / "readings.csv").write_text("".join(lines[:-1]))  # a reading gone
    with pytest.raises(ManifestError, match="readings.csv does not match its manifest"):
        robustness.screen_scores("screen-literal", copy)
    with pytest.raises(ManifestError, match="readings.csv does not match its manifest"):
        robustness.worst_rows("screen-literal", "literal", folder=copy)
    with pytest.raises(ManifestError, match="readings.csv does not match its manifest"):
        robust_claims.load_sweep(copy)
