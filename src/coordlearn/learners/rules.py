"""The learners' shared rules on top of a step (:mod:`coordlearn.env.dynamics`): what an
update bootstraps from after a collision or an arrival (``collision_update``), greedy and
epsilon-greedy choice with random or first ties, a row's maximum, and the one-step target of
equation (2), for one robot's table and for a joint table.  Compiled helpers, inlined into
every learner's loop.
"""

from __future__ import annotations

from coordlearn.compiled import helper
from coordlearn.env import rng
from coordlearn.env.config import COLLISION_UPDATES

#: The codes the compiled loops compare ``Kernel.collision_update`` with: each rule's index
#: among the declared values, as :func:`coordlearn.open_points.code` hands it to them.
UPDATE_TERMINAL, UPDATE_START, UPDATE_NEXT = (
    COLLISION_UPDATES.index(rule) for rule in ("terminal", "bootstrap_start", "bootstrap_next")
)


#: Bootstrap codes returned by :func:`bootstrap_cell`.
TERMINAL = -1
NO_UPDATE = -2


@helper
def bootstrap(collided, reached, nxt, start, k):
    """The cell whose value a robot's update bootstraps from after a step.

    Returns a cell index, :data:`TERMINAL` (target is the reward alone) or
    :data:`NO_UPDATE` (skip the update), following ``collision_update`` after a collision.
    """
    if collided:
        mode = k.collision_update
        if mode == UPDATE_TERMINAL:
            return TERMINAL
        if mode == UPDATE_START:
            return start
        if mode == UPDATE_NEXT:
            return nxt
        return NO_UPDATE
    if reached:
        return TERMINAL
    return nxt


@helper
def bootstrap_cell(i, collided, s, starts, k):
    """:func:`bootstrap` for robot i on the
    :class:`~coordlearn.env.dynamics.StepArrays` ``s``."""
    return bootstrap(collided, s.reached[i], s.nxt[i], starts[i], k)


@helper
def greedy(q_row, tie_random, stream):
    """argmax of a Q row; ties broken uniformly at random (reservoir sampling, drawing from
    the :mod:`~coordlearn.env.rng` ``stream``) or to the first."""
    best = q_row[0]
    idx = 0
    count = 1
    for a in range(1, q_row.shape[0]):
        v = q_row[a]
        if v > best:
            best = v
            idx = a
            count = 1
        elif v == best and tie_random:
            count += 1
            if rng.random(stream) * count < 1.0:
                idx = a
    return idx


@helper
def epsilon_greedy(q_row, epsilon, tie_random, stream):
    """The fixed epsilon-greedy policy of Section V-A."""
    u = rng.random(stream)
    if u < epsilon:
        # reuse the draw: u / epsilon is uniform on [0, 1) given u < epsilon
        return int(u / epsilon * q_row.shape[0])
    return greedy(q_row, tie_random, stream)


@helper
def row_max(q_row):
    best = q_row[0]
    for a in range(1, q_row.shape[0]):
        if q_row[a] > best:
            best = q_row[a]
    return best


@helper
def td_target(reward, boot, next_max, k):
    """The one-step Q-learning target of equation (2), r + gamma max_a' Q(s', a').

    ``reward`` is the environment reward; the learning-only ``move_cost`` is taken off here.
    ``next_max`` is ignored when ``boot`` (what :func:`bootstrap` returned) is
    :data:`TERMINAL`.
    """
    target = reward - k.move_cost
    if boot >= 0:
        target += k.gamma * next_max
    return target


@helper
def joint_bootstrap_pair(collided, g0, g1, on0, on1, n0, n1, starts, n_cells, k):
    """Like :func:`bootstrap` for a learner over the joint state s1 * N + s2."""
    if collided:
        mode = k.collision_update
        if mode == UPDATE_TERMINAL:
            return TERMINAL
        if mode == UPDATE_START:
            return starts[0] * n_cells + starts[1]
        if mode == UPDATE_NEXT:
            return n0 * n_cells + n1
        return NO_UPDATE
    if (g0 or not on0) and (g1 or not on1):
        return TERMINAL
    return n0 * n_cells + n1


@helper
def joint_bootstrap(collided, s, starts, n_cells, k):
    """:func:`joint_bootstrap_pair` on the :class:`~coordlearn.env.dynamics.StepArrays` ``s``."""
    return joint_bootstrap_pair(
        collided,
        s.reached[0],
        s.reached[1],
        s.active[0],
        s.active[1],
        s.nxt[0],
        s.nxt[1],
        starts,
        n_cells,
        k,
    )
