"""The registry of approaches: one file (here, this test) adds an approach that the protocol,
the command line and the figures then know, with no other list of names to edit."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from coordlearn.cli import main
from coordlearn.env.dynamics import advance_pair, step_pair
from coordlearn.experiment.protocol import run_experiment
from coordlearn.learners import (
    Approach,
    Context,
    RunResult,
    approach_names,
    get_approach,
    get_spec,
    register,
    unregister,
)
from coordlearn.paper.figures import approach_color
from coordlearn.params import Parameters

WINDOW_10 = Parameters(averaged_episodes=10)


class ShortestPath(Approach):
    """No learning: each robot takes the first action (in the reading's action order) that
    brings it one move closer to its goal, so every episode is the same."""

    name = "SHORTEST"

    def _run(self, ctx: Context) -> RunResult:
        dist = ctx.domain.distances
        log, k, moves = ctx.log, ctx.kernel, ctx.moves
        for ep in range(ctx.params.episodes):
            p0, p1, on0, on1 = int(ctx.starts[0]), int(ctx.starts[1]), True, True
            t = 0
            while t < k.step_cap:
                a0, a1 = (
                    int(np.argmax(dist[moves[p, :], g] < dist[p, g]))
                    for p, g in ((p0, ctx.goals[0]), (p1, ctx.goals[1]))
                )
                n0, n1, r0, r1, g0, g1, hit = step_pair(
                    moves, ctx.goals, p0, p1, a0, a1, on0, on1, k, ctx.stream
                )
                log.returns[ep] += (r0 if on0 else 0.0, r1 if on1 else 0.0)
                for i, (on, g) in enumerate(((on0, g0), (on1, g1))):
                    if on and g:
                        log.arrival_step[ep, i] = t + 1
                log.collided[ep] |= hit
                t += 1
                p0, p1, on0, on1, done = advance_pair(
                    p0, p1, on0, on1, n0, n1, g0, g1, hit, ctx.starts, k
                )
                if done:
                    break
            log.steps[ep] = t
        n = ctx.domain.n_cells
        return RunResult(log, states=n, actions=4, q_values=0.0)


@pytest.fixture
def shortest():
    spec = register(
        "shortest",
        lambda _: ShortestPath(),
        order=60,
        color="#000000",
        description="shortest paths, no learning (a test approach)",
    )
    yield spec
    unregister("SHORTEST")


def test_a_registered_approach_is_known_everywhere(shortest):
    assert approach_names()[-1] == "SHORTEST"  # order 60: after JSAL
    assert "SHORTEST" not in approach_names(paper_only=True)
    assert isinstance(get_approach("Shortest"), ShortestPath)
    assert get_spec("shortest") is shortest
    assert approach_color("SHORTEST") == "#000000"


def test_a_registered_approach_runs_through_the_protocol(shortest):
    result = run_experiment(
        "TTG",
        "shortest",
        runs=2,
        episodes=30,
        reading="first-identified",  # no failing moves: every episode repeats the first
        params=WINDOW_10,
        curve_bin=10,
    )
    (row,) = result.summary
    assert row["approach"] == "SHORTEST" and row["domain"] == "TTG"
    # TTG: both robots head for the shared goal G along their shortest paths; without
    # learning every episode repeats the first, so the two runs agree exactly
    a, b = (r.reward for r in result.runs)
    assert a == b and row["reward_ci95"] == 0.0


def test_a_registered_approach_runs_from_the_command_line(shortest, tmp_path):
    out = tmp_path / "o"
    code = main(
        [
            "run",
            "--domain",
            "TTG",
            "--approach",
            "shortest",
            "--runs",
            "2",
            "--episodes",
            "30",
            "--window",
            "10",
            "--curve-bin",
            "10",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    summary = pd.read_csv(out / "summary.csv")
    assert summary["approach"].tolist() == ["SHORTEST"]
    direct = run_experiment(
        "TTG", "SHORTEST", runs=2, episodes=30, curve_bin=10, params=WINDOW_10
    ).summary[0]
    assert summary["reward"].iloc[0] == pytest.approx(direct["reward"], abs=1e-6)


def test_an_unregistered_name_is_refused_with_the_choices(capsys):
    assert main(["run", "--domain", "HG", "--approach", "shortest", "--out", "x"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "unknown approach 'shortest'" in err and "JSAL" in err
