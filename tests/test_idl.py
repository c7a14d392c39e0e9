"""IDL (Algorithms 2 and 3): independent degrees, joint-state table, counts, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from coordlearn.env.domains import load_domain
from coordlearn.experiment.readings import FIRST_IDENTIFIED, LITERAL
from coordlearn.learners import get_approach
from coordlearn.learners.idl import IDL, IDLOptions, vision_distances
from coordlearn.params import Parameters

PARAMS = Parameters().replace(episodes=3000, averaged_episodes=500)


@pytest.fixture(scope="module")
def hg():
    return load_domain("HG")


@pytest.fixture(scope="module")
def hg_run(hg):
    return IDL().run(hg, PARAMS, FIRST_IDENTIFIED.dynamics, seed=1)


def test_registered_and_options_validated():
    approach = get_approach("idl")
    assert isinstance(approach, IDL) and approach.name == "IDL"
    assert approach.options == IDLOptions()
    with pytest.raises(ValueError, match="decay"):
        IDLOptions(decay="lambda")
    with pytest.raises(ValueError, match="vision_metric"):
        IDLOptions(vision_metric="hamming")


def test_xi_bounded_and_one_where_no_trace(hg_run):
    result = hg_run
    tables = result.tables
    xi = result.independent_degree
    assert xi.shape == (2, 21)
    assert np.all((xi >= 0.0) & (xi <= 1.0))
    assert result.log.collided.any()
    # Algorithm 3 normalises by the maximum, so some cell of each robot reaches xi = 0
    assert np.all(xi.min(axis=1) == 0.0)
    # a cell never on a trajectory that ended in a collision has no trace, so no psi
    untouched = tables.trace == 0.0
    assert untouched.any()
    np.testing.assert_array_equal(xi[untouched], 1.0)


def test_xi_starts_at_one_before_the_first_collision(hg):
    # stopping a run just before its first collision replays the same random stream without
    # any collision; pick the first seed whose first collision comes late enough to do so
    for seed in range(50):
        full = IDL().run(
            hg, PARAMS.replace(episodes=50, averaged_episodes=1), LITERAL.dynamics, seed=seed
        )
        first = int(np.argmax(full.log.collided))
        if first >= 2:
            break
    assert full.log.collided[first] and first >= 2
    early = IDL().run(
        hg, PARAMS.replace(episodes=first, averaged_episodes=1), LITERAL.dynamics, seed=seed
    )
    assert not early.log.collided.any()
    np.testing.assert_array_equal(early.independent_degree, 1.0)
    # xi = 1 never passes line 5 (tau < 1), so no joint state was ever perceived
    assert early.tables.joint_states.sum() == 0
    np.testing.assert_array_equal(early.log.returns, full.log.returns[:first])


def test_dependence_is_highest_at_the_doorway(hg):
    # Fig. 7: 1 - xi of robot 1 peaks at the doorway (2, 2), where the two rooms' paths meet
    dist_to_door = hg.distances[hg.cell(2, 2)]
    gaps = []
    for seed in range(3):
        dependence = (
            1.0 - IDL().run(hg, PARAMS, FIRST_IDENTIFIED.dynamics, seed).independent_degree[0]
        )
        gaps.append(dependence[dist_to_door <= 1].mean() - dependence[dist_to_door > 2].mean())
    assert min(gaps) > 0.0
    assert np.mean(gaps) > 0.2


def test_same_seed_is_bitwise_identical(hg):
    a = IDL().run(hg, PARAMS, FIRST_IDENTIFIED.dynamics, seed=7)
    b = IDL().run(hg, PARAMS, FIRST_IDENTIFIED.dynamics, seed=7)
    for name in ("returns", "collided", "steps", "arrival_step"):
        np.testing.assert_array_equal(getattr(a.log, name), getattr(b.log, name))
    assert a.independent_degree.tobytes() == b.independent_degree.tobytes()
    assert a.states == b.states
    c = IDL().run(hg, PARAMS, FIRST_IDENTIFIED.dynamics, seed=8)
    assert not np.array_equal(a.log.returns, c.log.returns)


def test_counts(hg_run):
    result = hg_run
    n = 21
    assert result.actions == 4
    assert result.states >= n
    assert result.q_values == 4 * result.states
    joint = result.tables.joint_states
    assert result.states == n + joint.mean()
    assert result.extras["joint_states"] == joint.mean()
    assert 0 < joint.max() < n * n


@pytest.mark.parametrize(
    "metric, radius",
    [
        ("euclidean", 2.0),
        ("manhattan", 1.0),
        ("chebyshev", 1.0),
        ("path", 2.0),
        ("squared", 2.0),
        ("neighbours", 2.0),
    ],
)
def test_joint_states_lie_within_perception_distance(hg, metric, radius):
    tables = (
        IDL(IDLOptions(vision_metric=metric))
        .run(hg, PARAMS.replace(perception_distance=radius), FIRST_IDENTIFIED.dynamics, seed=2)
        .tables
    )
    dist = vision_distances(hg, metric)
    n = hg.n_cells
    for i in range(2):
        rows = np.flatnonzero(tables.present[i])
        assert rows.size > 0
        assert np.all(dist[rows // n, rows % n] <= radius)
    # rows never perceived keep their initial value
    np.testing.assert_array_equal(tables.qc[~tables.present], FIRST_IDENTIFIED.dynamics.initial_q)


def test_decay_option_changes_results(hg):
    base = IDL().run(hg, PARAMS, FIRST_IDENTIFIED.dynamics, seed=4)
    other = IDL(IDLOptions(decay="gamma_times_lambda")).run(
        hg, PARAMS, FIRST_IDENTIFIED.dynamics, seed=4
    )
    assert not np.array_equal(base.independent_degree, other.independent_degree)


def test_episode_normalisation_equals_collision_when_collisions_end_episodes(hg):
    # a collision is then the episode's last step, so normalising there or at the end agrees
    assert FIRST_IDENTIFIED.dynamics.collision_ends_episode
    a = IDL().run(hg, PARAMS, FIRST_IDENTIFIED.dynamics, seed=5)
    b = IDL(IDLOptions(normalise="episode")).run(hg, PARAMS, FIRST_IDENTIFIED.dynamics, seed=5)
    np.testing.assert_array_equal(a.independent_degree, b.independent_degree)
    np.testing.assert_array_equal(a.log.returns, b.log.returns)
    go_on = FIRST_IDENTIFIED.dynamics.replace(collision_ends_episode=False)
    c = IDL().run(hg, PARAMS, go_on, seed=5)
    d = IDL(IDLOptions(normalise="episode")).run(hg, PARAMS, go_on, seed=5)
    assert not np.array_equal(c.independent_degree, d.independent_degree)


def test_the_new_vision_metrics_mean_what_they_say(hg):
    """``squared``: (dr^2 + dc^2) <= R, as Algorithm 3 writes the distance; ``neighbours``:
    the 8 surrounding cells, whatever R is."""
    sq, nb = vision_distances(hg, "squared"), vision_distances(hg, "neighbours")
    a, diag, two = hg.cell(2, 1), hg.cell(1, 0), hg.cell(2, 3)
    assert (sq[a, diag], sq[a, two]) == (2.0, 4.0)  # diagonal seen at R = 2, two steps not
    assert nb[a, diag] == 0.0 and nb[a, two] == np.inf


def test_a_new_qc_row_can_start_at_zero(hg):
    """Most entries of a new Q_c row are never updated in a short run: they keep the value
    the row started at, 0 with ``zero`` and the dynamics' +5 with ``initial``."""
    short = PARAMS.replace(episodes=10, averaged_episodes=1)
    for init, start in (("zero", 0.0), ("initial", FIRST_IDENTIFIED.dynamics.initial_q)):
        tables = (
            IDL(IDLOptions(qc_init=init)).run(hg, short, FIRST_IDENTIFIED.dynamics, seed=2).tables
        )
        rows = tables.qc[tables.present]
        assert rows.size and (rows == start).mean() > 0.5, init
