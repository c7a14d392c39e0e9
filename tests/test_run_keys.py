"""The code version: which modules make it, and what changes it (coordlearn.experiment.run_keys)."""

from __future__ import annotations

import shutil
from pathlib import Path

import coordlearn
from coordlearn.experiment import run_keys

SRC = Path(coordlearn.__file__).resolve().parent


def test_the_number_modules_are_the_protocol_and_what_it_imports():
    modules = set(run_keys.number_modules())
    # every approach (imported by the learners package through pkgutil), and what they use
    learners = {f"learners/{p.name}" for p in (SRC / "learners").glob("*.py")}
    assert learners <= modules
    env = {f"env/{p.name}" for p in (SRC / "env").glob("*.py")}
    assert env <= modules
    for name in ("experiment/task.py", "experiment/metrics.py", "experiment/readings.py"):
        assert name in modules
    for name in ("params.py", "compiled.py", "open_points.py"):
        assert name in modules
    # what only stores, shows or orchestrates the numbers is not part of it
    for name in (
        "experiment/sweep.py",
        "experiment/protocol.py",
        "experiment/executors.py",
        "experiment/run_keys.py",
        "experiment/run_store.py",
        "experiment/carry.py",
        "experiment/reporting.py",
        "cli.py",
    ):
        assert name not in modules
    assert not any(m.startswith(("paper/", "envs/")) for m in modules)
    assert list(run_keys.number_modules()) == sorted(modules)


def test_a_module_a_learner_imports_joins_by_itself(tmp_path, monkeypatch):
    # a copy of the package where IL imports a new helper module: the helper counts, with no
    # list to edit, and an unrelated new module does not
    copy = tmp_path / "coordlearn"
    shutil.copytree(SRC, copy, ignore=shutil.ignore_patterns("__pycache__", "data"))
    (copy / "learners" / "helper_x.py").write_text("X = 1\n")
    (copy / "experiment" / "unrelated.py").write_text("Y = 2\n")
    (copy / "env" / "new_rule.py").write_text("Z = 3\n")
    il = copy / "learners" / "il.py"
    il.write_text("from coordlearn.env import new_rule  # noqa\n" + il.read_text())
    monkeypatch.setattr(coordlearn, "__file__", str(copy / "__init__.py"))
    run_keys.number_modules.cache_clear()
    try:
        modules = run_keys.number_modules()
    finally:
        run_keys.number_modules.cache_clear()
    assert "learners/helper_x.py" in modules  # in the learners' folder, imported by pkgutil
    assert "env/new_rule.py" in modules  # imported by a learner
    assert "experiment/unrelated.py" not in modules


def test_docstrings_and_comments_keep_the_version_code_changes_it(tmp_path, monkeypatch):
    copy = tmp_path / "coordlearn"
    shutil.copytree(SRC, copy, ignore=shutil.ignore_patterns("__pycache__", "data"))
    monkeypatch.setattr(coordlearn, "__file__", str(copy / "__init__.py"))
    monkeypatch.delenv(run_keys.CODE_VERSION_ENV, raising=False)

    def version() -> str:
        run_keys.number_modules.cache_clear()
        run_keys._source_digest.cache_clear()
        return run_keys.code_version()

    try:
        base = version()
        metrics = copy / "experiment" / "metrics.py"
        text = metrics.read_text()
        metrics.write_text(text.replace('"""', '"""An edited docstring. ', 1) + "# a comment\n")
        assert version() == base
        metrics.write_text(text + "\nEXTRA = 1\n")
        assert version() != base
        metrics.write_text(text)
        (copy / "paper" / "compare.py").write_text("EXTRA = 1\n")  # not a number module
        assert version() == base
    finally:
        run_keys.number_modules.cache_clear()
        run_keys._source_digest.cache_clear()
