"""``coordlearn run --robots N`` (beyond the paper): a team cell runs through the command
line; a placement that does not exist, an approach without a team version and a table that
does not fit are each one line and exit status 2, before any work."""

from __future__ import annotations

import pandas as pd
import pytest

from coordlearn.cli import main
from coordlearn.experiment.protocol import run_experiment
from coordlearn.experiment.readings import IDENTIFIED
from coordlearn.experiment.teams import team_memory_needed, team_reading
from coordlearn.learners import approach_names
from coordlearn.params import Parameters

SMALL = ["--runs", "2", "--episodes", "40", "--window", "10", "--curve-bin", "10"]


def test_a_team_cell_runs_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "tr3"
    code = main(
        ["run", "--domain", "TR", "--robots", "3", "--approach", "IDL-pairwise", *SMALL]
        + ["--out", str(out)]
    )
    assert code == 0
    assert "3 robots" in capsys.readouterr().err
    summary = pd.read_csv(out / "summary.csv")
    assert summary[["domain", "approach"]].values.tolist() == [["TR", "IDL-PAIRWISE"]]
    direct = run_experiment(
        "TR",
        "IDL-PAIRWISE",
        runs=2,
        episodes=40,
        reading=team_reading(IDENTIFIED, 3),
        params=Parameters(averaged_episodes=10),
        curve_bin=10,
    ).summary[0]
    # summary.csv holds the project's 6 significant digits (reporting.csv_text)
    assert summary["reward"].iloc[0] == float(f"{direct['reward']:.6g}")
    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) == 2


def test_il_names_its_team_version(tmp_path):
    out = tmp_path / "hg4"
    assert (
        main(
            ["run", "--domain", "HG", "--robots", "4", "--approach", "IL", *SMALL]
            + ["--out", str(out)]
        )
        == 0
    )
    assert pd.read_csv(out / "summary.csv")["approach"].tolist() == ["IL"]


@pytest.mark.parametrize(
    "args,message",
    [
        (["--domain", "MIT", "--robots", "3", "--approach", "IL"], "no standard placement of 3"),
        (["--domain", "TR", "--robots", "5", "--approach", "IL"], "no standard placement of 5"),
        (["--domain", "TR", "--robots", "1", "--approach", "IL"], "--robots must be at least 2"),
        (["--domain", "TR", "--robots", "3", "--approach", "IDL"], "IDL learns for two robots"),
        (["--domain", "TR", "--robots", "3", "--approach", "CQ"], "CQ learns for two robots"),
        (["--domain", "CMU", "--robots", "4", "--approach", "JSAL"], "does not fit"),
    ],
)
def test_bad_team_cells_are_one_line(args, message, tmp_path, capsys):
    assert main(["run", *args, *SMALL, "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and message in err and err.startswith("coordlearn: error:")
    assert not (tmp_path / "x").exists()


def test_the_memory_check_names_the_table():
    reading = team_reading(IDENTIFIED, 4)
    with pytest.raises(ValueError, match=r"JSAL for 4 robots on TR needs about .* GiB"):
        team_memory_needed([("TR", "JSAL")], reading, Parameters(), limit=2**30)
    peak, _ = team_memory_needed([("TR", "IDL-POOLED")], reading, Parameters(), limit=2**30)
    assert 0 < peak < 2**30


def test_the_extensions_stay_out_of_the_default_sets():
    # reproduce, the identification and the grid writers run the paper's approaches (and
    # those registered beside them) unless the extensions are named
    assert not {"IL-N", "JSAL-N", "IDL-PAIRWISE", "IDL-POOLED", "CQ"} & set(approach_names())
    assert {"IL-N", "IDL-POOLED", "CQ"} <= set(approach_names(extra=True))


@pytest.mark.parametrize(
    "args,message",
    [
        (["pairs"], "invalid choice: 'pairs'"),
        (["teams", "--episodes", "2075"], "--episodes must be a positive multiple of 50"),
        (["teams", "--episodes", "75"], "episodes (75) must be above the averaging window"),
        (["teams", "--runs", "1"], "--runs must be at least 2"),
        (["teams", "--jobs", "0"], "--jobs must be at least 1"),
        (["teams", "--episodes", "100", "--window", "100"], "above the averaging window (100)"),
        (["teams", "--grid", "no-such-grid.toml"], "no such grid file"),
    ],
)
def test_the_chapter_command_refuses_bad_input_in_one_line(args, message, tmp_path, capsys):
    # python -m coordlearn.experiment.future_work: checked before any run or file
    from coordlearn.experiment import future_work

    assert future_work.main([*args, "--out-root", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and message in err and err.startswith("future_work: error:")
    assert not (tmp_path / "r").exists()
