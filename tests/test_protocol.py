"""The protocol: seeding, determinism across worker counts, metrics and output files."""

from __future__ import annotations

import filecmp
import math

import numpy as np
import pytest

from coordlearn.env.dynamics import EpisodeLog
from coordlearn.experiment.metrics import mean_ci95, run_metrics
from coordlearn.experiment.protocol import SUMMARY_COLUMNS, run_experiment
from coordlearn.experiment.reporting import OUTPUT_FILES, paper_tables, write_results
from coordlearn.experiment.task import run_seeds


def test_run_seeds_are_spawned_independently_and_reproducibly():
    a = run_seeds(0, 5, 3000, 2000, 50)
    assert a == run_seeds(0, 5, 3000, 2000, 50)
    assert len({s for s, _ in a}) == 5
    assert a[:3] == run_seeds(0, 3, 3000, 2000, 50)  # run r's seed does not depend on runs
    for _, sampled in a:
        assert len(sampled) == 50 and min(sampled) >= 1000 and max(sampled) < 3000
        assert list(sampled) == sorted(set(sampled))
    assert run_seeds(1, 5, 3000, 2000, 50) != a


def test_mean_ci95_uses_the_t_distribution():
    v = np.array([1.0, 2.0, 3.0, 4.0])
    mean, half = mean_ci95(v)
    assert mean == 2.5
    # t(0.975, 3) = 3.18245, s = 1.29099
    assert half == pytest.approx(3.182446 * 1.290994 / 2.0, rel=1e-5)
    assert math.isnan(mean_ci95(np.array([np.nan, np.nan]))[0])


def test_run_metrics_step_counts_only_successful_episodes():
    log = EpisodeLog.allocate(4, 10, np.zeros(0, dtype=np.int64))
    log.returns[:] = [[20, 20], [-10, -10], [19, 20], [0, 20]]
    log.collided[:] = [False, True, False, False]
    log.arrival_step[:] = [[4, 6], [-1, -1], [5, 5], [-1, 7]]
    m = run_metrics(log, 4, "max")
    assert m.reward == pytest.approx((20 - 10 + 19.5 + 10) / 4)
    assert m.collision_fraction == 0.25
    assert m.steps == pytest.approx((6 + 5) / 2)
    assert m.arrived_fraction == 0.5
    assert run_metrics(log, 4, "mean").steps == pytest.approx((5 + 5) / 2)
    assert run_metrics(log, 2, "max").steps == 5  # only the last two episodes


def test_same_seed_same_files_for_one_and_two_jobs(tmp_path):
    kwargs = dict(runs=3, episodes=1200, seed=7, samples=5, curve_bin=100, params=None)
    outs = []
    for jobs in (1, 2):
        res = run_experiment(
            ["HG", "TTG"],
            ["IL", "JSAL", "IDL"],
            jobs=jobs,
            **{k: v for k, v in kwargs.items() if k != "params"},
            params=_short(),
        )
        out = tmp_path / f"jobs{jobs}"
        write_results(res, out, {"HG"})
        outs.append(out)
    for name in OUTPUT_FILES:
        assert filecmp.cmp(outs[0] / name, outs[1] / name, shallow=False), name


def test_summary_has_the_paper_columns_and_il_counts(tmp_path):
    res = run_experiment("HG", "IL", runs=2, episodes=1100, seed=0, params=_short(), samples=2)
    write_results(res, tmp_path)
    import pandas as pd

    summary = pd.read_csv(tmp_path / "summary.csv")
    expected = [c for c in paper_tables().columns if c != "table"]
    assert list(summary.columns) == expected == list(SUMMARY_COLUMNS)
    row = summary.iloc[0]
    assert (row.states, row.actions, row.q_values) == (21, 4, 84)
    runs = pd.read_csv(tmp_path / "runs.csv")
    assert len(runs) == 2 and set(runs["run"]) == {0, 1}
    traj = pd.read_csv(tmp_path / "trajectories.csv")
    assert set(traj.groupby(["run", "episode"]).size().index.get_level_values(0)) == {0, 1}
    first = traj[traj.t == 0].iloc[0]
    assert (first.robot1_cell, first.robot2_cell) == (0, 3)  # HG's start cells
    moves = pd.read_csv(tmp_path / "transitions.csv")
    on_grid = {r: (traj[f"robot{r}_cell"] >= 0) for r in (1, 2)}
    for r in (1, 2):  # every step of a robot on the grid but its episode's last is one move
        steps = traj[on_grid[r]].groupby(["run", "episode"]).size() - 1
        assert moves[moves.robot == r]["count"].sum() == steps.clip(lower=0).sum()
    hg = __import__("coordlearn.env.domains", fromlist=["load_domain"]).load_domain("HG")
    for row in moves.itertuples():  # each counted move is one the map allows
        assert row.to_cell in set(hg.moves[row.from_cell]) | {row.from_cell}


def test_an_interrupted_write_leaves_no_partial_file(tmp_path, monkeypatch):
    import pandas as pd

    from coordlearn.experiment import reporting

    res = run_experiment("HG", "IL", runs=2, episodes=1100, seed=0, params=_short(), samples=0)

    def boom(self, *a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(pd.DataFrame, "to_csv", boom)
    with pytest.raises(KeyboardInterrupt):
        reporting.write_results(res, tmp_path)
    assert list(tmp_path.iterdir()) == []


def _short():
    from coordlearn.params import Parameters

    return Parameters().replace(averaged_episodes=1000)
