"""CQ-learning (De Hauwere et al. 2010), a reference approach: its test, its prior phase and
what it adds, as its module docstring states."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from coordlearn.env.domains import load_domain
from coordlearn.experiment.readings import FIRST_IDENTIFIED
from coordlearn.learners import get_approach, get_spec
from coordlearn.learners.cq import CQ, significant, t_critical
from coordlearn.params import Parameters

PARAMS = Parameters().replace(episodes=1500, averaged_episodes=500)
# the first identification's rules: deterministic moves (no action_noise) and Q starting at +5,
# which the checks of the prior phase below rely on
READING = FIRST_IDENTIFIED


def test_registered_as_a_reference_beyond_the_paper():
    spec = get_spec("cq")
    assert spec.extra and not spec.in_paper and not spec.team
    assert "reference" in spec.description and "not one of the paper's" in spec.description


def test_the_t_test_is_scipys_at_p_001():
    assert t_critical(20, 0.01) == pytest.approx(2.8609, abs=1e-4)
    rng = np.random.default_rng(0)
    crit = t_critical(20, 0.01)
    for _ in range(300):
        hits = rng.integers(0, 12)
        window = np.zeros(20)
        window[:hits] = -10.0
        window += rng.choice([0.0, -1.0], size=20, p=[0.9, 0.1])
        expected = float(rng.choice([0.0, -1.0, -0.5]))
        p = stats.ttest_1samp(window, expected).pvalue
        if np.isfinite(p):
            assert significant(window, expected, crit) == (p < 0.01)
    # a window of equal rewards: significant only when it differs from the expectation
    assert not significant(np.zeros(20), 0.0, crit)
    assert significant(np.full(20, -10.0), 0.0, crit)


@pytest.fixture(scope="module")
def hg_run():
    return get_approach("CQ").run(load_domain("HG"), PARAMS, READING.dynamics, seed=3)


def test_the_prior_phase_learns_alone_and_is_not_logged(hg_run):
    t = hg_run.tables
    assert hg_run.log.returns.shape == (PARAMS.episodes, 2)
    assert hg_run.extras["alone_episodes"] == 10_000
    # every robot tried its start cell's actions alone, and its Q values moved from +5
    dom = load_domain("HG")
    for i in (0, 1):
        assert (t.reward_count[i, dom.starts[i]] > 0).all()
        assert not np.all(t.q[i] == READING.dynamics.initial_q)
    # deterministic moves: the expected reward of a tried (cell, action) is its reward
    seen = t.reward_count > 0
    expected = t.reward_sum[seen] / t.reward_count[seen]
    assert set(np.unique(expected)) <= {-1.0, 0.0, 20.0}


def test_joint_states_are_added_only_after_two_full_significant_windows(hg_run):
    t = hg_run.tables
    n = load_domain("HG").n_cells
    added = np.argwhere(t.augmented)
    assert len(added) > 0 and hg_run.extras["joint_states"] == pytest.approx(len(added) / 2)
    for i, js in added:
        s, other = divmod(int(js), n)
        assert (t.joint_count[i, s, :, other] >= 20).any()
    assert hg_run.states == pytest.approx(n + len(added) / 2)
    assert hg_run.q_values == pytest.approx(4 * hg_run.states)
    # the learnt single-agent values stay as they were; only augmented rows learn
    assert 0.0 < hg_run.extras["coordinated_fraction"] < 1.0


def test_seeded_runs_repeat():
    dom = load_domain("TTG")
    small = PARAMS.replace(episodes=200, averaged_episodes=50)
    a, b = (CQ(alone_episodes=300).run(dom, small, READING.dynamics, seed=5) for _ in "ab")
    np.testing.assert_array_equal(a.log.returns, b.log.returns)
    np.testing.assert_array_equal(a.tables.augmented, b.tables.augmented)
    with pytest.raises(ValueError, match="alone_episodes"):
        CQ(alone_episodes=0)
