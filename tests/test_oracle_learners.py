"""The compiled learners against plain-Python oracles written from the paper
(``tests/oracle_learners.py``): IL with Q(lambda), JSAL, CL (off-line and on-line phases) and
IDL (Algorithms 2 and 3), number for number.

Every case runs the compiled learner through its public ``run`` and the oracle from the same
seed: both draw from MT19937 seeded alike (the oracle from NumPy's ``RandomState``), so with
exploration (epsilon = 0.1) and random ties they take the same decisions and must produce the
same per-episode log (returns, collisions, episode lengths, arrival steps) and the same
tables.  The logs and the integer tables are compared exactly; the float tables to 1e-12
(the two sum a move cost in a different order), the independent degrees to a relative 1e-12
(NumPy's and Python's ``exp`` may differ in the last bit).  Each case must compare at least
:data:`MIN_STEPS` environment steps, so that none can pass vacuously; ``summary`` below
prints what the module compared (``pytest -s``): 1.95 million steps over 119 cases (IL 21
cases and 0.57 million steps, JSAL 18 and 0.28 million, CL 48 and 0.80 million, IDL 32 and
0.31 million), on HG, TTG... as parametrized below.

The readings compared: both named readings (literal, identified) and departures from them
chosen to reach every branch the oracles describe: first-index ties in the paper's action
order, collisions that restart the episode, arrived robots that stay as obstacles, swaps as
collisions, a learning-only move cost, failing moves, every collision update, JSAL's
exploration and arrived-robot rules, Q(lambda), and every option of IDL and CL.
"""

from __future__ import annotations

import numpy as np
import pytest

import oracle_learners as ol
from coordlearn.env import rng
from coordlearn.env.domains import load_domain
from coordlearn.experiment.readings import FIRST_IDENTIFIED, LITERAL
from coordlearn.learners.cl import CL, CLOptions
from coordlearn.learners.idl import IDL, IDLOptions
from coordlearn.learners.il import IL
from coordlearn.learners.jsal import JSAL
from coordlearn.params import Parameters

MIN_STEPS = 1_000
COMPARED: list[tuple[str, int]] = []  # (case, steps), for the summary

#: A departure from the identified reading through every rule of the dynamics at once.
MIXED = dict(
    move_cost=0.05,
    collision_ends_episode=False,
    arrived_leaves=False,
    swap_is_collision=True,
    collision_update="bootstrap_next",
    action_noise=0.05,
    step_cap=300,
)
DYNAMICS = {
    "literal": LITERAL.dynamics.replace(step_cap=300),
    "identified": FIRST_IDENTIFIED.dynamics.replace(step_cap=300),
    "first-ESWN": FIRST_IDENTIFIED.dynamics.replace(
        tie_break="first", action_order="ESWN", step_cap=300
    ),
    "mixed": FIRST_IDENTIFIED.dynamics.replace(**MIXED),
    "terminal-swap": FIRST_IDENTIFIED.dynamics.replace(
        collision_update="terminal", swap_is_collision=True, step_cap=300
    ),
    "no-update-stay": LITERAL.dynamics.replace(
        collision_update="none", arrived_leaves=False, initial_q=2.0, step_cap=300
    ),
}


def params(episodes: int, **changes) -> Parameters:
    return Parameters(episodes=episodes, averaged_episodes=1, **changes)


def same_log(log, ref: ol.Log, case: str) -> None:
    """The compiled run's per-episode log equals the oracle's, episode for episode."""
    assert log.steps.tolist() == ref.steps, case
    assert log.returns.tolist() == [list(r) for r in ref.returns], case
    assert log.collided.tolist() == ref.collided, case
    assert log.arrival_step.tolist() == [list(a) for a in ref.arrival], case
    assert ref.total_steps >= MIN_STEPS, f"{case}: only {ref.total_steps} steps compared"
    COMPARED.append((case, ref.total_steps))


def close(a, b) -> None:
    np.testing.assert_allclose(np.asarray(a, dtype=float), np.asarray(b, dtype=float), 0, 1e-12)


# ------------------------------------------------------------------ the stream


def test_the_oracles_stream_is_the_learners_stream():
    """The premise of every case below: NumPy's RandomState(seed) draws what the package's
    explicit stream draws, uniform for uniform and integer for integer."""
    plan = np.random.default_rng(1).choice(np.array([0, 0, 0, 1, 2, 4, 16, 1000]), size=3000)
    for seed in (0, 3, 2**32 - 1):
        state = rng.stream(seed)
        ours = [rng.random(state) if p == 0 else rng.randint(state, int(p)) for p in plan]
        s = ol.Stream(seed)
        theirs = [s.random() if p == 0 else s.randint(int(p)) for p in plan]
        assert ours == theirs


def test_the_oracles_decision_rules_on_small_rows():
    """Reservoir ties: with three tied maxima the choice is uniform (a draw per tie met);
    epsilon-greedy reuses its uniform for the random action."""

    class Fixed:
        def __init__(self, values):
            self.values = list(values)

        def random(self):
            return self.values.pop(0)

    # ties at 1, 2, 3: the 2nd tie replaces (0.4 * 2 < 1), the 3rd does not (0.5 * 3 >= 1)
    assert ol.greedy([0.0, 5.0, 5.0, 5.0], True, Fixed([0.4, 0.5])) == 2
    assert ol.greedy([0.0, 5.0, 5.0, 5.0], False, None) == 1
    # u = 0.05 < epsilon 0.1: the random action int(0.05 / 0.1 * 4) = 2
    assert ol.epsilon_greedy([9.0, 0.0, 0.0, 0.0], 0.1, False, Fixed([0.05])) == 2
    assert ol.epsilon_greedy([0.0, 9.0, 0.0, 0.0], 0.1, False, Fixed([0.5])) == 1


# ------------------------------------------------------------------ IL and Q(lambda)

IL_CASES = {
    "lambda-literal": DYNAMICS["literal"].replace(baseline_trace=True),
    "lambda-identified": DYNAMICS["identified"].replace(baseline_trace=True),
    "lambda-first-ESWN": DYNAMICS["first-ESWN"].replace(baseline_trace=True),
    "lambda-mixed": DYNAMICS["mixed"].replace(baseline_trace=True),
    "lambda-no-update-stay": DYNAMICS["no-update-stay"].replace(baseline_trace=True),
    "one-step-identified": DYNAMICS["identified"],
    "one-step-mixed": DYNAMICS["mixed"],
}


@pytest.mark.parametrize("name", ["HG", "ISR", "CMU"])
@pytest.mark.parametrize("case", list(IL_CASES))
def test_il_matches_its_oracle(name, case):
    """IL's two Q-learners (equation (2)) and, with ``baseline_trace``, Watkins's Q(lambda)
    with replacing traces (lambda = 0.8 of Table I; ``traces.py``)."""
    cfg = IL_CASES[case]
    episodes = 40 if cfg.initial_q == 0.0 else 300  # zero initial values wander to the cap
    if cfg.collision_update == "none":
        episodes *= 3  # robots that never learn from a collision keep colliding at once
    d = load_domain(name)
    p = params(episodes)
    result = IL().run(d, p, cfg, seed=11)
    ref = ol.il(d, p, cfg, episodes, 11)
    same_log(result.log, ref.log, f"IL {case} {name}")
    close(result.tables.q, ref.q)


# ------------------------------------------------------------------ JSAL

JSAL_CASES = {
    "literal": DYNAMICS["literal"],  # joint exploration, arrived part free
    "identified": DYNAMICS["identified"],  # per-robot exploration
    "fixed": DYNAMICS["identified"].replace(jsal_arrived="fixed"),
    "lambda": DYNAMICS["identified"].replace(baseline_trace=True),
    "lambda-literal": DYNAMICS["literal"].replace(baseline_trace=True),
    "first-ESWN": DYNAMICS["first-ESWN"],
    "mixed": DYNAMICS["mixed"],
    "terminal-swap-joint": DYNAMICS["terminal-swap"].replace(jsal_exploration="joint"),
    "no-update-stay": DYNAMICS["no-update-stay"],
}


@pytest.mark.parametrize("name", ["HG", "TR"])
@pytest.mark.parametrize("case", list(JSAL_CASES))
def test_jsal_matches_its_oracle(name, case):
    """JSAL: one Q-learner over the joint state and the 16 joint actions, learning from the
    sum of both robots' rewards (Section V-A-1b)."""
    cfg = JSAL_CASES[case]
    episodes = 80 if cfg.initial_q == 0.0 else 250
    d = load_domain(name)
    p = params(episodes)
    result = JSAL().run(d, p, cfg, seed=5)
    ref = ol.jsal(d, p, cfg, episodes, 5)
    same_log(result.log, ref.log, f"JSAL {case} {name}")
    close(result.tables.q, ref.q)


# The two cases in which the compiled JSAL once departed from its stated ``jsal_arrived =
# fixed`` rule ("the arrived robot's part is fixed to the first action"), found by this
# oracle and mended (the affected stored cells were run again): each must match.
JSAL_FIXED_ISSUES = {
    "fixed-joint": (
        DYNAMICS["identified"].replace(jsal_arrived="fixed", jsal_exploration="joint"),
        "joint exploration holds the arrived robot's part at 0 (it drew randint(16) and "
        "updated an entry the policy never reads)",
    ),
    "fixed-lambda": (
        DYNAMICS["identified"].replace(jsal_arrived="fixed", baseline_trace=True),
        "the Watkins cut compares with the maximum over the four joint actions the fixed "
        "policy chooses from (it compared with all 16, so greedy choices cut the traces)",
    ),
}


@pytest.mark.parametrize(
    "case",
    [pytest.param(case, id=case) for case in JSAL_FIXED_ISSUES],
)
def test_jsal_holds_the_arrived_robots_part_under_fixed(case):
    cfg = JSAL_FIXED_ISSUES[case][0]
    d = load_domain("HG")
    p = params(250)
    result = JSAL().run(d, p, cfg, seed=5)
    ref = ol.jsal(d, p, cfg, 250, 5)
    same_log(result.log, ref.log, f"JSAL {case} HG")
    close(result.tables.q, ref.q)


# ------------------------------------------------------------------ CL

CL_CASES = {
    "identified": (DYNAMICS["identified"], CLOptions()),
    "literal": (DYNAMICS["literal"], CLOptions()),
    "mixed": (DYNAMICS["mixed"], CLOptions()),
    "terminal-swap": (DYNAMICS["terminal-swap"], CLOptions()),
    "cover": (DYNAMICS["identified"], CLOptions(centre_rule="cover")),
    "mass": (DYNAMICS["identified"], CLOptions(centre_rule="mass")),
    "share_total": (DYNAMICS["identified"], CLOptions(centre_rule="share_total")),
    "share_max": (DYNAMICS["identified"], CLOptions(centre_rule="share_max")),
    "no-scan-check": (DYNAMICS["identified"], CLOptions(scan_check=False)),
    "seen-outside-optimistic": (DYNAMICS["identified"], CLOptions(seen_outside="optimistic")),
    "optimistic-bootstrap": (
        DYNAMICS["no-update-stay"].replace(collision_update="bootstrap_start", initial_q=5.0),
        CLOptions(optimistic_bootstrap=True, scan_check=False),
    ),
    "joint-exploration": (DYNAMICS["first-ESWN"], CLOptions(joint_exploration="joint")),
}


@pytest.mark.parametrize("variant", [1, 2])
@pytest.mark.parametrize("name", ["HG", "TR"])
@pytest.mark.parametrize("case", list(CL_CASES))
def test_cl_matches_its_oracle(case, name, variant):
    """CL as the CL module reconstructs it: N_off episodes of IL counting collisions, the
    centres and the region C, then the coordinated joint table, the optimistic estimate and
    the four update cases.  N_off is 100 here (1,000 in the paper) so that most of each run
    is the on-line phase."""
    cfg, options = CL_CASES[case]
    episodes = 150 if cfg.initial_q == 0.0 else 350
    d = load_domain(name)
    p = params(episodes, offline_episodes=100)
    result = CL(variant, options).run(d, p, cfg, seed=7)
    ref = ol.cl(d, p, cfg, episodes, 7, variant, options)
    t = result.tables
    tag = f"CL{variant} {case} {name}"
    same_log(result.log, ref.log, tag)
    assert t.collisions.tolist() == ref.counts, tag
    assert np.flatnonzero(t.centres).tolist() == ref.centres, tag
    assert np.flatnonzero(t.region).tolist() == ref.region, tag
    created = {(int(a), int(b)) for a, b in zip(*np.nonzero(t.created[:, :, 0]))}
    assert created == set(ref.joint), tag
    assert t.created.sum() == 16 * len(ref.joint)  # a joint state's 16 entries at once
    close([t.joint[k] for k in sorted(created)], [ref.joint[k] for k in sorted(created)])
    close(t.q, ref.q)
    if case in ("identified", "mixed") and name == "HG":
        assert ref.region and ref.joint, f"{tag}: the on-line phase never coordinated"


# ------------------------------------------------------------------ IDL

IDL_CASES = {
    "identified": (DYNAMICS["identified"], IDLOptions(), 2.0),
    "literal": (DYNAMICS["literal"], IDLOptions(), 2.0),
    "mixed": (DYNAMICS["mixed"], IDLOptions(), 2.0),
    "first-ESWN": (DYNAMICS["first-ESWN"], IDLOptions(), 2.0),
    "no-update-stay": (DYNAMICS["no-update-stay"], IDLOptions(), 2.0),
    "gamma-times-lambda": (DYNAMICS["identified"], IDLOptions(decay="gamma_times_lambda"), 2.0),
    "normalise-episode": (
        DYNAMICS["mixed"],  # collisions restart: normalising at the episode's end differs
        IDLOptions(normalise="episode"),
        2.0,
    ),
    "manhattan-R3": (DYNAMICS["identified"], IDLOptions(vision_metric="manhattan"), 3.0),
    "chebyshev-R1": (DYNAMICS["identified"], IDLOptions(vision_metric="chebyshev"), 1.0),
    "path": (DYNAMICS["identified"], IDLOptions(vision_metric="path"), 2.0),
    "squared": (DYNAMICS["identified"], IDLOptions(vision_metric="squared"), 2.0),
    "neighbours": (DYNAMICS["identified"], IDLOptions(vision_metric="neighbours"), 2.0),
    "copy": (DYNAMICS["identified"], IDLOptions(qc_init="copy"), 2.0),
    "zero": (DYNAMICS["identified"], IDLOptions(qc_init="zero"), 2.0),
    "never-reset": (DYNAMICS["mixed"], IDLOptions(trajectory_reset="never"), 2.0),
    "conflict-next": (DYNAMICS["identified"], IDLOptions(conflict_cell="next"), 2.0),
}


@pytest.mark.parametrize("name", ["HG", "TR"])
@pytest.mark.parametrize("case", list(IDL_CASES))
def test_idl_matches_its_oracle(case, name):
    """IDL: Algorithm 2 line by line for both robots, Algorithm 3 (traces, psi with the
    diffusion of equation (11), xi = 1 - psi / max psi) at every collision."""
    cfg, options, radius = IDL_CASES[case]
    episodes = 60 if cfg.initial_q == 0.0 else 250
    d = load_domain(name)
    p = params(episodes, perception_distance=radius)
    result = IDL(options).run(d, p, cfg, seed=9)
    ref = ol.idl(d, p, cfg, episodes, 9, options)
    t = result.tables
    tag = f"IDL {case} {name}"
    same_log(result.log, ref.log, tag)
    close(t.q, ref.q)
    for i in (0, 1):
        assert set(np.flatnonzero(t.present[i]).tolist()) == set(ref.qc[i]), tag
        rows = sorted(ref.qc[i])
        close(t.qc[i, rows], [ref.qc[i][js] for js in rows])
    np.testing.assert_allclose(t.trace, ref.trace, rtol=1e-12, atol=0)
    np.testing.assert_allclose(t.psi, ref.psi, rtol=1e-12, atol=0)
    np.testing.assert_allclose(t.xi, ref.xi, rtol=1e-12, atol=1e-15)
    taken = np.array(ref.taken)
    assert result.extras["coordinated_fraction"] == taken[:, 1].sum() / taken[:, 0].sum()
    assert result.states == d.n_cells + np.mean([len(ref.qc[0]), len(ref.qc[1])])
    if case == "identified":
        assert result.log.collided.any() and taken[:, 1].sum() > 0, f"{tag}: never coordinated"


def test_summary():
    """What the module compared (run last; ``pytest -s`` prints it)."""
    if not COMPARED:
        pytest.skip("no case ran before this one")
    by_learner: dict[str, list[int]] = {}
    for case, steps in COMPARED:
        by_learner.setdefault(case.split()[0].rstrip("12"), []).append(steps)
    for learner, steps in by_learner.items():
        print(f"{learner}: {len(steps)} cases, {sum(steps):,} steps compared")
