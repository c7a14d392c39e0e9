"""A chapter downloaded on its own runs where the package is installed.

Each chapter's page offers its executed notebook for download (the twin in notebooks/ is the
same notebook).  Here one is copied into an empty folder and run there from top to bottom with
``jupyter nbconvert --execute``, as a reader who downloaded it would run it, with the
repository's committed results out of reach (``$COORDLEARN_DATA`` names an empty folder).  A
chapter that reads results must then say so in one line and compute a classroom-size version
of them (:mod:`coordlearn.paper.classroom`), and every table it shows must carry the
classroom label; a chapter that reads none must not mention them.

The classroom results are computed once for the module (the first chapter that needs them
pays, as a reader's first chapter would) into a temporary folder (``$COORDLEARN_CLASSROOM``).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")

from coordlearn.paper import classroom  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
#: The chapters run on their own, and whether each reads the committed results.
CHAPTERS = {"02_mdps": False, "04_independence": False, "06_small_domains": True}
TIMEOUT = 900  # seconds for one chapter, classroom results included


@pytest.fixture(scope="module")
def classroom_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("classroom")


def run_alone(chapter: str, folder: Path, classroom_folder: Path) -> nbformat.NotebookNode:
    """Copy the chapter's executed notebook into ``folder`` and execute it there."""
    notebook = folder / f"{chapter}.ipynb"
    shutil.copy2(NOTEBOOKS / notebook.name, notebook)
    env = dict(os.environ)
    env["COORDLEARN_DATA"] = str(folder / "no-results")  # the committed results: absent
    env["COORDLEARN_CLASSROOM"] = str(classroom_folder)
    run = subprocess.run(
        [sys.executable, "-m", "jupyter", "nbconvert", "--to", "notebook", "--execute"]
        + [f"--ExecutePreprocessor.timeout={TIMEOUT}", "--output", "ran.ipynb", notebook.name],
        cwd=folder,
        env=env,
        capture_output=True,
        text=True,
        timeout=TIMEOUT + 60,
    )
    assert run.returncode == 0, f"{chapter} did not run on its own:\n{run.stderr[-3000:]}"
    return nbformat.read(folder / "ran.ipynb", as_version=4)


def outputs(nb: nbformat.NotebookNode) -> list[tuple[str, str]]:
    """Every output of the notebook as (kind, text): printed text, or a Markdown display.

    A cell's printed text is joined into one, as Jupyter shows it: the kernel sends a
    ``print(..., end="", flush=True)`` and the rest of its line as separate stream outputs."""
    found = []
    for cell in nb.cells:
        printed = "".join(
            out.get("text", "")
            for out in cell.get("outputs", [])
            if out.get("output_type") == "stream" and out.get("name") == "stdout"
        )
        if printed:
            found.append(("text", printed))
        for out in cell.get("outputs", []):
            data = out.get("data")
            if data:
                if "text/markdown" in data:
                    found.append(("markdown", data["text/markdown"]))
                elif "text/plain" in data:
                    found.append(("text", data["text/plain"]))
    return found


@pytest.mark.parametrize("chapter", CHAPTERS)
def test_a_downloaded_chapter_runs_on_its_own(chapter, tmp_path, classroom_folder):
    assert not (tmp_path / "no-results").exists()
    nb = run_alone(chapter, tmp_path, classroom_folder)
    found = outputs(nb)
    lines = [line for kind, t in found if kind == "text" for line in t.splitlines()]
    notices = [line for line in lines if "computing a classroom" in line]
    tables = [t for kind, t in found if kind == "markdown" and "|---|" in t]
    if CHAPTERS[chapter]:
        # one line per reading whose classroom results this run computed (none when an
        # earlier chapter of the module computed them already), naming the size and the time
        assert len(notices) <= 2, notices
        assert all(classroom.CLASSROOM.words() in line for line in notices), notices
        assert all(line.rstrip().endswith(" s") for line in notices), notices
        assert tables, f"{chapter} showed no table"
        unlabelled = [t.splitlines()[0] for t in tables if classroom.label() not in t]
        assert not unlabelled, f"tables without the classroom label: {unlabelled}"
        assert list(classroom_folder.glob("*/summary.csv")), "no classroom results were written"
    else:
        assert not notices
        assert not any(classroom.label() in t for t in tables)
