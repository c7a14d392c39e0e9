"""CL (a reconstruction of refs [36], [43]): off-line region, joint table, counts, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from coordlearn.env.domains import load_domain
from coordlearn.experiment.readings import FIRST_IDENTIFIED, LITERAL
from coordlearn.learners import get_approach
from coordlearn.learners.cl import CL, CLOptions, cl_counts
from coordlearn.learners.cl_regions import CENTRE_RULES, find_centres, mark_region
from coordlearn.learners.il import IL
from coordlearn.params import Parameters

# region detection needs only the off-line phase (N_off = 1,000 episodes)
PARAMS = Parameters().replace(episodes=1500, averaged_episodes=100)
SEEDS = (0, 1, 2, 3)


def run(
    domain_name,
    variant,
    seed,
    dynamics=FIRST_IDENTIFIED.dynamics,
    options=None,
    params=PARAMS,
    sampled=None,
):
    result = CL(variant, options).run(
        FIRST_IDENTIFIED.domain(domain_name), params, dynamics, seed, sampled=sampled
    )
    return result.tables, result


def within(domain, centres, radius):
    """Cells within radius / 2 grid steps of any of the (row, col) centres."""
    dist = domain.distances[:, [domain.cell(*c) for c in centres]].min(axis=1)
    return 2 * dist <= radius


def test_registered_named_and_options_validated():
    for name, variant in (("CL1", 1), ("cl2", 2)):
        approach = get_approach(name)
        assert isinstance(approach, CL) and approach.variant == variant
        assert approach.name == f"CL{variant}"
        assert approach.options == CLOptions()
    assert CL(2).scanning_distance(Parameters()) == Parameters().scanning_distance_cl2 == 4
    assert CL(1).scanning_distance(Parameters()) == Parameters().scanning_distance_cl1 == 2
    with pytest.raises(ValueError, match="variant"):
        CL(3)
    with pytest.raises(ValueError, match="centre_rule"):
        CLOptions(centre_rule="median")
    with pytest.raises(ValueError, match="joint_exploration"):
        CLOptions(joint_exploration="none")
    with pytest.raises(ValueError, match="seen_outside"):
        CLOptions(seen_outside="ignore")


@pytest.mark.parametrize("seed", SEEDS)
def test_hg_region_is_the_doorway_neighbourhood(seed):
    hg = load_domain("HG")
    for variant, radius, c in ((1, 2, 3), (2, 4, 9)):
        learnt, result = run("HG", variant, seed)
        tables = learnt
        assert result.extras["coordinated_cells"] == c == tables.region.sum()
        assert result.extras["centres"] == 1
        assert np.flatnonzero(tables.centres).tolist() == [hg.cell(2, 2)]
        np.testing.assert_array_equal(tables.region, within(hg, [(2, 2)], radius))
        n = hg.n_cells
        assert result.states == n - c + c * c / 2
        assert result.q_values == 4 * (n - c) + tables.created.sum() / 2
        assert result.actions == pytest.approx(result.q_values / result.states)
        np.testing.assert_array_equal(
            result.independent_degree, np.tile(np.where(tables.region, 0.0, 1.0), (2, 1))
        )


def test_hg_region_sizes_match_the_tables_for_the_paper_states_count():
    # Table II, HG: States 22.5 (CL1) and 52.5 (CL2)
    for variant, states in ((1, 22.5), (2, 52.5)):
        assert run("HG", variant, seed=5)[1].states == states


def test_tr_two_opposite_doorways_give_the_tables_region_sizes():
    # the structure behind TR's c = 6 / 16 (reproduction-notes.md, section 3)
    tr = load_domain("TR")
    dist = np.ascontiguousarray(tr.distances)
    for doors in (((2, 3), (4, 3)), ((3, 2), (3, 4))):
        centres = np.zeros(tr.n_cells, dtype=np.bool_)
        centres[[tr.cell(*d) for d in doors]] = True
        region = np.zeros(tr.n_cells, dtype=np.bool_)
        assert mark_region(centres, dist, 2, region) == 6
        assert mark_region(centres, dist, 4, region) == 16
        np.testing.assert_array_equal(region, within(tr, doors, 4))


@pytest.mark.xfail(
    strict=True,
    reason="on this TR map the off-line IL collisions cluster at "
    "one junction per run, so no centre rule finds two opposite doorways "
    "(c = 5 / 10 instead of the tables' 6 / 16); see the module docstring",
)
def test_tr_region_sizes_from_the_collision_statistics():
    for seed in SEEDS[:3]:
        sizes = tuple(run("TR", v, seed)[1].extras["coordinated_cells"] for v in (1, 2))
        assert sizes == (6, 16)


def test_tr_region_is_one_peak_neighbourhood():
    # what the statistics do give on TR: one centre, its R/2 neighbourhood
    tr = load_domain("TR")
    for seed in SEEDS[:3]:
        for variant, radius in ((1, 2), (2, 4)):
            learnt, result = run("TR", variant, seed)
            tables = learnt
            counts = tables.collisions
            assert np.flatnonzero(tables.centres).tolist() == [int(np.argmax(counts))]
            centre = tuple(tr.coords[np.argmax(counts)])
            np.testing.assert_array_equal(tables.region, within(tr, [centre], radius))
            c = tables.region.sum()
            assert result.states == tr.n_cells - c + c * c / 2


def test_offline_phase_is_il_and_counts_every_collision():
    hg = FIRST_IDENTIFIED.domain("HG")
    n_off = PARAMS.offline_episodes
    il = IL().run(hg, PARAMS, FIRST_IDENTIFIED.dynamics, seed=3)
    learnt, cl = run("HG", 1, seed=3)
    for name in ("returns", "collided", "steps", "arrival_step"):
        np.testing.assert_array_equal(getattr(cl.log, name)[:n_off], getattr(il.log, name)[:n_off])
    assert not np.array_equal(cl.log.returns[n_off:], il.log.returns[n_off:])
    # a collision ends the episode, so one collision per colliding off-line episode
    assert learnt.collisions.sum() == il.log.collided[:n_off].sum() > 0


def test_swap_collisions_are_split_between_the_two_cells():
    learnt, result = run("HG", 1, seed=0, dynamics=LITERAL.dynamics)
    counts = learnt.collisions
    assert LITERAL.dynamics.swap_is_collision
    assert counts.sum() == result.log.collided[: PARAMS.offline_episodes].sum()
    assert np.any(counts % 1 == 0.5)


def test_joint_entries_are_created_within_the_region_only():
    for variant in (1, 2):
        learnt, result = run("HG", variant, seed=2)
        t = learnt
        c = int(t.region.sum())
        created = t.created
        assert 0 < created.sum() <= c * c * 16
        # a joint state's 16 entries are created together, only on C x C
        assert np.all(created.all(axis=2) == created.any(axis=2))
        outside = ~np.outer(t.region, t.region)
        assert not created[outside].any()
        assert result.extras["joint_entries"] == created.sum()
        # never-created entries were never written
        assert np.all(t.joint[~created] == 0.0)


def test_no_offline_collision_means_no_region_and_il():
    # with an off-line phase too short to see a collision, C is empty and CL is IL
    hg = FIRST_IDENTIFIED.domain("HG")
    il = IL().run(hg, PARAMS, FIRST_IDENTIFIED.dynamics, seed=11)
    first = int(np.argmax(il.log.collided))
    assert first >= 1
    params = PARAMS.replace(offline_episodes=first)
    learnt, result = run("HG", 1, seed=11, params=params)
    assert result.extras["coordinated_cells"] == 0 and result.extras["centres"] == 0
    assert result.states == hg.n_cells and result.q_values == 4 * hg.n_cells
    np.testing.assert_array_equal(result.log.returns, il.log.returns)
    np.testing.assert_array_equal(result.independent_degree, 1.0)


def test_same_seed_is_bitwise_identical():
    sampled = np.arange(PARAMS.episodes - 20, PARAMS.episodes)
    a_learnt, a = run("HG", 2, seed=7, sampled=sampled)
    b_learnt, b = run("HG", 2, seed=7, sampled=sampled)
    for name in ("returns", "collided", "steps", "arrival_step", "trajectories"):
        np.testing.assert_array_equal(getattr(a.log, name), getattr(b.log, name))
    assert a_learnt.joint.tobytes() == b_learnt.joint.tobytes()
    assert a_learnt.q.tobytes() == b_learnt.q.tobytes()
    assert (a.states, a.actions, a.q_values) == (b.states, b.actions, b.q_values)
    _, c = run("HG", 2, seed=8)
    assert not np.array_equal(a.log.returns, c.log.returns)


@pytest.mark.parametrize(
    "options",
    [
        CLOptions(joint_exploration="joint"),
        CLOptions(seen_outside="optimistic"),
        CLOptions(optimistic_bootstrap=True),
        CLOptions(scan_check=False),
    ],
)
def test_options_run_and_keep_the_offline_phase(options):
    base_learnt, base = run("TR", 1, seed=4)
    learnt, other = run("TR", 1, seed=4, options=options)
    n_off = PARAMS.offline_episodes
    np.testing.assert_array_equal(base.log.returns[:n_off], other.log.returns[:n_off])
    np.testing.assert_array_equal(base_learnt.region, learnt.region)
    assert other.log.returns.shape == (PARAMS.episodes, 2)


def test_joint_exploration_changes_results():
    _, a = run("HG", 1, seed=6)
    _, b = run("HG", 1, seed=6, options=CLOptions(joint_exploration="joint"))
    assert not np.array_equal(a.log.returns, b.log.returns)


def test_centre_rules_on_synthetic_counts():
    # a path of 7 cells: the peak at 3, its neighbours 2 and 4 hit less, a second spot at 6
    n = 7
    idx = np.arange(n)
    dist = np.abs(idx[:, None] - idx[None, :]).astype(np.int64)
    counts = np.array([0.0, 0.0, 10.0, 70.0, 12.0, 0.0, 8.0])  # total 100
    expected = {
        "peak": [3],
        "mass": [2, 3, 4, 6],
        "share_total": [2, 3, 4, 6],
        "share_max": [2, 3, 4, 6],
        "cover": [3, 5],
    }  # 3 covers 92%; 5 and 6 both add the 8 (tie: lower index)
    for rule, cells in expected.items():
        centres = np.zeros(n, dtype=np.bool_)
        m = find_centres(counts, 0.95, CENTRE_RULES.index(rule), dist, 2, centres)
        assert m == len(cells) and sorted(np.flatnonzero(centres)) == sorted(cells), rule
    centres = np.zeros(n, dtype=np.bool_)
    assert find_centres(np.zeros(n), 0.95, 0, dist, 2, centres) == 0 and not centres.any()
    # peak keeps near-ties: within delta of the top count
    tied = np.array([0.0, 0.0, 96.0, 100.0, 0.0, 0.0, 0.0])
    assert find_centres(tied, 0.95, 0, dist, 2, centres) == 2


def test_cl_counts_formula():
    # Table II, TR CL1: N = 36, c = 6 -> States 48
    assert cl_counts(36, 6, 0)[0] == 48
    states, actions, q = cl_counts(21, 3, 113)
    assert (states, q) == (22.5, 4 * 18 + 56.5)
    assert actions == q / states
