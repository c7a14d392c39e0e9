"""A non-editable install works on its own: the maps and the paper's tables ship with the
package, and no path points back into the source checkout."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]


def test_a_non_editable_install_runs_one_cell(tmp_path):
    target = tmp_path / "site"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "-q",
            "--no-deps",
            "--no-compile",
            "--target",
            str(target),
            str(ROOT),
        ],
        check=True,
        capture_output=True,
    )
    env = {k: v for k, v in os.environ.items() if not k.startswith("COORDLEARN_")}
    env["PYTHONPATH"] = str(target)  # ahead of the editable install of the checkout
    where = subprocess.run(
        [sys.executable, "-c", "import coordlearn; print(coordlearn.__file__)"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    assert where.stdout.strip().startswith(str(target))
    out = tmp_path / "hg-il"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "coordlearn.cli",
            "run",
            "--domain",
            "HG",
            "--approach",
            "IL",
            "--runs",
            "2",
            "--episodes",
            "2100",
            "--out",
            str(out),
        ],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    summary = pd.read_csv(out / "summary.csv")
    assert summary[["domain", "approach", "states", "q_values"]].values.tolist() == [
        ["HG", "IL", 21.0, 84.0]
    ]
    show = subprocess.run(
        [sys.executable, "-m", "coordlearn.cli", "show", "cmu"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
    )
    assert show.returncode == 0 and "133 free cells" in show.stdout
