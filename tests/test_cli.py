"""The command line: output files, and one clear error line with exit status 2 on bad input."""

from __future__ import annotations

import subprocess
import sys

import pandas as pd
import pytest

from coordlearn.cli import main


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "coordlearn.cli", *args], capture_output=True, text=True
    )


def test_show_prints_map_and_provenance(capsys):
    assert main(["show", "hg"]) == 0
    out = capsys.readouterr().out
    assert "21 free cells" in out and "1 . # . 2" in out and "source:" in out


def test_run_writes_the_five_files(tmp_path, capsys):
    out = tmp_path / "o"
    code = main(
        [
            "run",
            "--domain",
            "TTG",
            "--approach",
            "il",
            "--runs",
            "2",
            "--episodes",
            "300",
            "--window",
            "100",
            "--curve-bin",
            "50",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [
            "summary.csv",
            "runs.csv",
            "curves.csv",
            "independent_degrees.csv",
            "trajectories.csv",
            "transitions.csv",
            "MANIFEST.csv",
        ]
    )
    summary = pd.read_csv(out / "summary.csv")
    assert summary[["domain", "approach"]].values.tolist() == [["TTG", "IL"]]
    assert len(pd.read_csv(out / "curves.csv")) == 300 // 50
    err = capsys.readouterr().err
    assert str(out) in err  # says where it writes


@pytest.mark.parametrize(
    "args, message",
    [
        (["run", "--domain", "XYZ", "--approach", "IL"], "unknown domain 'XYZ'"),
        (["run", "--domain", "HG", "--approach", "QL"], "unknown approach 'QL'"),
        (["run", "--domain", "HG", "--approach", "IL", "--runs", "1"], "runs must be at least 2"),
        (
            ["run", "--domain", "HG", "--approach", "IL", "--episodes", "2000"],
            "--window must lie in [1, --episodes), got 2000 with --episodes 2000",
        ),
        (["run", "--domain", "HG", "--approach", "IL", "--alpha", "0"], "alpha must lie in (0, 1]"),
        (
            ["run", "--domain", "HG", "--approach", "IL", "--alpha", "1.5"],
            "alpha must lie in (0, 1]",
        ),
        (["run", "--domain", "HG", "--approach", "IL", "--jobs", "0"], "--jobs must be at least 1"),
        (["reproduce", "--domains", "HG,XX"], "unknown domain 'XX'"),
        (["run", "--domain", "HG"], "the following arguments are required"),
        (["run", "--domain", "HG", "--approach", "IL", "--runs", "x"], "invalid int value"),
    ],
)
def test_bad_arguments_give_one_line_and_status_2(args, message, tmp_path):
    if "--out" not in args and args[0] in ("run", "reproduce") and "required" not in message:
        args = args + ["--out", str(tmp_path / "o")]
    res = run_cli(*args)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("coordlearn: error: "), res.stderr
    assert message in lines[0]
    assert "Traceback" not in res.stderr


def test_unwritable_output_folder(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    res = run_cli(
        "run",
        "--domain",
        "HG",
        "--approach",
        "IL",
        "--runs",
        "2",
        "--episodes",
        "300",
        "--window",
        "100",
        "--out",
        str(blocker / "sub"),
    )
    assert res.returncode == 2
    assert res.stderr.strip().startswith(f"coordlearn: error: cannot write to {blocker / 'sub'}")
    assert len(res.stderr.strip().splitlines()) == 1


def test_malformed_map_is_one_line(tmp_path, monkeypatch):
    bad = tmp_path / "hg.txt"
    bad.write_text(
        "name: HG\ntitle: t\nfigure: f\ncells: 3\ngoals: marked\nsource: s\n"
        "confidence: c\n\n+-+-+\n|1 2|\n+-+-+\n"
    )
    res = subprocess.run(
        [sys.executable, "-m", "coordlearn.cli", "show", "HG"],
        capture_output=True,
        text=True,
        env={**__import__("os").environ, "COORDLEARN_MAPS": str(tmp_path)},
    )
    assert res.returncode == 2
    line = res.stderr.strip()
    assert line.startswith("coordlearn: error: ") and "hg.txt:" in line and "cells" in line
