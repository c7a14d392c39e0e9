"""Results for a chapter run without the repository (coordlearn.paper.classroom)."""

import pandas as pd
import pytest

from coordlearn import paths
from coordlearn.paper import classroom, compare, tables


@pytest.fixture
def no_results(tmp_path, monkeypatch):
    """No committed results, a fresh classroom folder and a tiny classroom size."""
    monkeypatch.setenv("COORDLEARN_DATA", str(tmp_path / "absent"))
    monkeypatch.setenv("COORDLEARN_CLASSROOM", str(tmp_path / "classroom"))
    monkeypatch.setattr(classroom, "CLASSROOM", classroom.Size(2, 60, 20, 20))
    monkeypatch.setattr(classroom, "_ACTIVE", set())
    return tmp_path


def test_committed_results_are_used_when_they_are_there(monkeypatch):
    monkeypatch.setattr(classroom, "_ACTIVE", set())
    if not classroom.committed("identified"):
        pytest.skip("no committed results")
    assert classroom.results_dir("identified") == paths.results_dir("identified")
    assert not classroom.active()
    assert classroom.size_of("identified") == classroom.PAPER
    assert "Classroom" not in tables.md_table(pd.DataFrame({"a": [1]})).data


def test_absent_results_are_computed_once_and_labelled(no_results, capsys):
    folder = classroom.results_dir("identified")
    said = capsys.readouterr().out.strip().splitlines()
    assert len(said) == 1 and "2 runs × 60 episodes, the last 20 averaged" in said[0]
    assert folder.parent == no_results / "classroom"
    summary = compare.load_summary("identified")
    assert len(summary) == 45  # every cell of Tables II and III
    runs = pd.read_csv(folder / "runs.csv")
    assert runs.groupby(["domain", "approach"]).size().eq(2).all()
    assert (folder / "transitions.csv").is_file() and (folder / "curves.csv").is_file()
    # a second chapter finds them: no second computation
    assert classroom.results_dir("identified") == folder
    assert capsys.readouterr().out == ""
    assert classroom.active() and classroom.size_of("identified") == classroom.CLASSROOM
    assert classroom.size_of("literal") == classroom.PAPER  # not shown yet
    table = tables.md_table(pd.DataFrame({"a": [1.0]})).data
    assert table.rstrip().endswith(f"*{classroom.label()}*")


def test_a_missing_study_is_named_in_one_line(tmp_path, capsys):
    assert classroom.have(tmp_path, "This folder")
    assert not classroom.have(tmp_path / "nothing.csv", "The study")
    said = capsys.readouterr().out.strip().splitlines()
    assert len(said) == 1 and said[0].startswith("The study is not in ")
