"""coordlearn.warm fills Numba's cache by running every approach briefly under both readings."""

from __future__ import annotations

from coordlearn import warm
from coordlearn.experiment.readings import READINGS
from coordlearn.learners import approach_names


def test_warm_runs_every_approach_under_every_reading():
    done = warm.warm(episodes=4)
    expected = {f"{r} {a}" for r in READINGS for a in approach_names(paper_only=True)}
    assert expected <= set(done)


def test_warm_main_reports_and_succeeds(capsys, monkeypatch):
    monkeypatch.setattr(warm, "warm", lambda: ["identified IL"])
    assert warm.main() == 0
    assert "compiled 1 runs" in capsys.readouterr().out
