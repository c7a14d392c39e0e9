"""Plain-Python oracles of IL with Q(lambda), JSAL, CL and IDL, written from the paper's text
(Sections IV and V-A: Algorithms 2 and 3, equations (11) to (14), the JSAL and IL descriptions)
and from the rules the package's docstrings state for the points the paper leaves open
(``DynamicsConfig``, ``IDLOptions``, ``CLOptions``, :mod:`coordlearn.learners.traces` and the
CL module's reconstruction), not from the compiled loops.

The dynamics of one step (``step``, ``advance``, ``bootstrap``, ``target``) are those of
:mod:`oracle`, which is itself checked against the compiled dynamics.  Everything here is
ordinary Python on lists, dicts and tuples: slow and easy to read against the paper.

**The random stream.**  To be compared number for number with a compiled run, an oracle must
draw the same random numbers for the same decisions.  :class:`Stream` is NumPy's legacy
``RandomState(seed)``: MT19937 seeded by ``init_genrand(seed)``, ``random()`` the 53-bit
double of two words, ``randint(n)`` the masked rejection of one word, which is what the
package's own stream (:mod:`coordlearn.env.rng`) documents that it reproduces (it never
reads the package's stream).  How the decisions consume it is the package's stated
convention, written out once here:

* epsilon-greedy (Section V-A, fixed epsilon): one uniform u; if u < epsilon the action is
  ``int(u / epsilon * n)`` ("reuse the draw: u / epsilon is uniform on [0, 1) given u <
  epsilon", :func:`coordlearn.learners.rules.epsilon_greedy`); else the greedy action;
* a greedy choice with random ties is reservoir sampling over the row in order: each entry
  equal to the best so far is one more tie, and replaces the choice when a fresh uniform
  times the number of ties is below 1 (:func:`coordlearn.learners.rules.greedy`);
* a uniform joint action of JSAL and CL (and a robot's own exploring part of one) is
  ``randint(16)`` (``randint(4)``) after the uniform that decided to explore;
* the robots decide in order, robot 1 first; IDL draws its tau (Algorithm 2, line 4)
  just before the robot's action.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from oracle import NO_UPDATE, TERMINAL, Step, advance, bootstrap, move_table, step, target

TRACE_FLOOR = 1e-4  # traces.py: "Traces below 1e-4 are dropped"


class Stream:
    """NumPy's ``RandomState(seed)`` with the two draws the learners use."""

    def __init__(self, seed: int) -> None:
        self._rs = np.random.RandomState(seed % 2**32)

    def random(self) -> float:
        return float(self._rs.random_sample())

    def randint(self, n: int) -> int:
        return int(self._rs.randint(n))


def greedy(row, tie_random: bool, rng) -> int:
    """A maximal entry of ``row``: the first, or (``tie_random``) a uniform one among the
    tied, by reservoir sampling (one draw per tie met)."""
    best, choice, ties = row[0], 0, 1
    for a in range(1, len(row)):
        if row[a] > best:
            best, choice, ties = row[a], a, 1
        elif row[a] == best and tie_random:
            ties += 1
            if rng.random() * ties < 1.0:
                choice = a
    return choice


def epsilon_greedy(row, epsilon: float, tie_random: bool, rng) -> int:
    """Section V-A's fixed epsilon-greedy policy, one uniform reused for the random action."""
    u = rng.random()
    if u < epsilon:
        return int(u / epsilon * len(row))
    return greedy(row, tie_random, rng)


@dataclass
class Log:
    """What every oracle records per episode (as the package's ``EpisodeLog``)."""

    returns: list = field(default_factory=list)  # (return of robot 1, of robot 2)
    collided: list = field(default_factory=list)
    steps: list = field(default_factory=list)
    arrival: list = field(default_factory=list)  # arrival step per robot, -1 if not

    @property
    def total_steps(self) -> int:
        return sum(self.steps)


class Episode:
    """The per-episode bookkeeping the four learners share: returns, arrivals, collision."""

    def __init__(self, domain) -> None:
        self.pos = list(domain.starts)
        self.active = [True, True]
        self.ret = [0.0, 0.0]
        self.arrival = [-1, -1]
        self.hit = False
        self.t = 0

    def record(self, s: Step) -> None:
        for i in (0, 1):
            if self.active[i]:
                self.ret[i] += s.rew[i]
                if s.reached[i]:
                    self.arrival[i] = self.t + 1
        self.hit = self.hit or s.collided
        self.t += 1

    def close(self, log: Log) -> None:
        log.returns.append(tuple(self.ret))
        log.collided.append(self.hit)
        log.steps.append(self.t)
        log.arrival.append(tuple(self.arrival))


# ------------------------------------------------------------------ Q(lambda) traces


class Traces:
    """Watkins's Q(lambda) with replacing traces (traces.py, Sutton & Barto 12.10): a visited
    (state, action) gets trace 1, each TD error moves every traced entry by alpha * delta *
    e, then every trace decays by gamma * lambda and one below 1e-4 is dropped; a non-greedy
    action cuts them all."""

    def __init__(self) -> None:
        self.e: dict = {}

    def clear(self) -> None:
        self.e = {}

    def visit(self, key) -> None:
        self.e[key] = 1.0

    def apply(self, table, step_size: float, decay: float) -> None:
        """``table[key]`` is a (row list, index) pair getter: key -> (row, a)."""
        kept = {}
        for key, e in self.e.items():
            row, a = table(key)
            row[a] += step_size * e
            e *= decay
            if e >= TRACE_FLOOR:
                kept[key] = e
        self.e = kept


# ------------------------------------------------------------------ IL (Section V-A-1a)


@dataclass
class ILResult:
    q: list  # q[i][s][a]
    log: Log


def own_target(i: int, s: Step, table, domain, cfg, params) -> float | None:
    """Robot i's one-step target from its own table (``table[cell][action]``, eq. 2), after
    step ``s``; None when the step teaches it nothing (``NO_UPDATE``)."""
    b = bootstrap(i, s, domain.starts, cfg)
    if b == NO_UPDATE:
        return None
    return target(s.rew[i], b, max(table[b]) if b >= 0 else 0.0, cfg, params)


def il(domain, params, cfg, episodes: int, seed: int) -> ILResult:
    """Two independent Q-learners on their own cells (equation (2)), or with
    ``cfg.baseline_trace`` two Watkins Q(lambda) learners (lambda of Table I)."""
    rng = Stream(seed)
    moves = move_table(domain, cfg.action_order)
    q = [[[cfg.initial_q] * 4 for _ in range(domain.n_cells)] for _ in (0, 1)]
    traces = [Traces(), Traces()]
    decay = params.gamma * params.trace_decay
    tie_random = cfg.tie_break == "random"
    log = Log()
    for _ in range(episodes):
        ep = Episode(domain)
        for tr in traces:
            tr.clear()
        while ep.t < cfg.step_cap:
            act = [0, 0]
            for i in (0, 1):
                if not ep.active[i]:
                    continue
                row = q[i][ep.pos[i]]
                act[i] = epsilon_greedy(row, params.epsilon, tie_random, rng)
                if cfg.baseline_trace:
                    if row[act[i]] != max(row):  # an exploratory action cuts the traces
                        traces[i].clear()
                    traces[i].visit((ep.pos[i], act[i]))
            s = step(moves, domain.goals, ep.pos, ep.active, act, cfg, params, rng)
            for i in (0, 1):
                if not ep.active[i]:
                    continue
                y = own_target(i, s, q[i], domain, cfg, params)
                if y is None:
                    continue
                delta = params.alpha * (y - q[i][ep.pos[i]][act[i]])
                if cfg.baseline_trace:
                    traces[i].apply(lambda key, i=i: (q[i][key[0]], key[1]), delta, decay)
                else:
                    q[i][ep.pos[i]][act[i]] += delta
            ep.record(s)
            ep.pos, ep.active, done = advance(ep.pos, ep.active, s, domain.starts, cfg)
            if done:
                break
        ep.close(log)
    return ILResult(q, log)


# ------------------------------------------------------------------ JSAL (Section V-A-1b)


@dataclass
class JSALResult:
    q: list  # q[s1 * N + s2][a1 * 4 + a2]
    log: Log


def jsal_choices(active, cfg) -> list[int]:
    """The joint actions JSAL's greedy policy ranges over (``DynamicsConfig.jsal_arrived``):
    all 16, or with ``fixed`` and one robot arrived the four with the arrived robot's part
    at the first action."""
    if cfg.jsal_arrived == "free" or (active[0] and active[1]):
        return list(range(16))
    if active[0]:
        return [a0 * 4 for a0 in range(4)]  # robot 2 arrived: its part is action 0
    return list(range(4))  # robot 1 arrived


def jsal(domain, params, cfg, episodes: int, seed: int) -> JSALResult:
    """One learner over the joint state (s1, s2) and the 16 joint actions (a1, a2), learning
    from the sum of both robots' rewards (one move cost per active robot); each robot
    executes its part.  ``jsal_exploration``: ``joint`` (with probability epsilon the whole
    joint action is uniform) or ``per_robot`` (each active robot's part is uniform with
    probability epsilon, robot 1 first)."""
    rng = Stream(seed)
    n = domain.n_cells
    moves = move_table(domain, cfg.action_order)
    q = [[cfg.initial_q] * 16 for _ in range(n * n)]
    trace = Traces()
    decay = params.gamma * params.trace_decay
    tie_random = cfg.tie_break == "random"
    log = Log()
    for _ in range(episodes):
        ep = Episode(domain)
        trace.clear()
        while ep.t < cfg.step_cap:
            js = ep.pos[0] * n + ep.pos[1]
            allowed = jsal_choices(ep.active, cfg)
            row = [q[js][a] for a in allowed]
            if cfg.jsal_exploration == "joint":
                if rng.random() < params.epsilon:
                    ja = rng.randint(16)
                    # an arrived robot's part is held at the first action under ``fixed``
                    a0, a1 = divmod(ja, 4)
                    if cfg.jsal_arrived == "fixed":
                        a0 = a0 if ep.active[0] else 0
                        a1 = a1 if ep.active[1] else 0
                    ja = a0 * 4 + a1
                else:
                    ja = allowed[greedy(row, tie_random, rng)]
            else:
                ja = allowed[greedy(row, tie_random, rng)]
                a0, a1 = divmod(ja, 4)
                if ep.active[0] and rng.random() < params.epsilon:
                    a0 = rng.randint(4)
                if ep.active[1] and rng.random() < params.epsilon:
                    a1 = rng.randint(4)
                ja = a0 * 4 + a1
            if cfg.baseline_trace:
                if q[js][ja] != max(row):  # not a greedy joint action: cut
                    trace.clear()
                trace.visit((js, ja))
            s = step(moves, domain.goals, ep.pos, ep.active, divmod(ja, 4), cfg, params, rng)
            # the joint state the update bootstraps from
            if s.collided:
                boot = {
                    "terminal": TERMINAL,
                    "bootstrap_start": domain.starts[0] * n + domain.starts[1],
                    "bootstrap_next": s.nxt[0] * n + s.nxt[1],
                    "none": NO_UPDATE,
                }[cfg.collision_update]
                next_active = [True, True]
            else:
                next_active = [ep.active[i] and not s.reached[i] for i in (0, 1)]
                boot = s.nxt[0] * n + s.nxt[1] if any(next_active) else TERMINAL
            if boot != NO_UPDATE:
                reward = sum(s.rew[i] for i in (0, 1) if ep.active[i])
                n_active = sum(ep.active)
                nmax = 0.0
                if boot >= 0:
                    nmax = max(q[boot][a] for a in jsal_choices(next_active, cfg))
                y = target(reward, boot, nmax, cfg, params) - (n_active - 1) * cfg.move_cost
                delta = params.alpha * (y - q[js][ja])
                if cfg.baseline_trace:
                    trace.apply(lambda key: (q[key[0]], key[1]), delta, decay)
                else:
                    q[js][ja] += delta
            ep.record(s)
            ep.pos, ep.active, done = advance(ep.pos, ep.active, s, domain.starts, cfg)
            if done:
                break
        ep.close(log)
    return JSALResult(q, log)


# ------------------------------------------------------------------ CL (Section V-A-1c)


def bfs_distances(domain, moves) -> list[list[int]]:
    """Shortest paths in moves between every two cells (-1: unreachable)."""
    n = domain.n_cells
    out = []
    for source in range(n):
        dist = [-1] * n
        dist[source] = 0
        todo = deque([source])
        while todo:
            s = todo.popleft()
            for nxt in moves[s]:
                if dist[nxt] < 0:
                    dist[nxt] = dist[s] + 1
                    todo.append(nxt)
        out.append(dist)
    return out


def centres_of(counts, delta: float, rule: str, dist, radius: int) -> list[int]:
    """The centres of coordinated states from the off-line collision counts, by the rules of
    ``CLOptions.centre_rule`` with threshold delta (in exact fractions: delta as written,
    counts in halves).  Ties go to the lower cell index; no collision gives no centre."""
    d = Fraction(str(delta))
    c = [Fraction(x) for x in counts]  # whole and half collisions: exact
    total, top = sum(c), max(c)
    n = len(c)
    if total == 0:
        return []

    def region(centres) -> set[int]:
        return {
            s for s in range(n) for z in centres if 0 <= dist[s][z] and 2 * dist[s][z] <= radius
        }

    if rule in ("peak", "share_total", "share_max"):
        threshold = {"peak": d * top, "share_total": (1 - d) * total, "share_max": (1 - d) * top}
        return [s for s in range(n) if c[s] > 0 and c[s] >= threshold[rule]]
    if rule == "mass":  # the fewest cells holding delta of the collisions, most-hit first
        order = sorted(range(n), key=lambda s: (-c[s], s))
        chosen, acc = [], Fraction(0)
        for s in order:
            if acc >= d * total:
                break
            chosen.append(s)
            acc += c[s]
        return sorted(chosen)
    assert rule == "cover"  # add the centre whose region adds most until delta is covered
    chosen: list[int] = []
    covered = Fraction(0)
    while covered < d * total:
        gains = []
        for z in range(n):
            if z in chosen:
                continue
            mass = sum(c[s] for s in region([*chosen, z]))
            gains.append((mass, -z))
        mass, neg_z = max(gains)
        if mass <= covered:
            break
        chosen.append(-neg_z)
        covered = mass
    return sorted(chosen)


@dataclass
class CLResult:
    q: list  # q[i][s][a], the local tables
    joint: dict  # (s1, s2) -> the 16 entries of a created joint state
    counts: list  # off-line collisions per cell
    centres: list
    region: list  # the cells of C, in index order
    log: Log


def cl(domain, params, cfg, episodes: int, seed: int, variant: int = 1, options=None) -> CLResult:
    """CL as the CL module's docstring reconstructs it (steps 1 to 5):

    1. episodes 1..N_off: independent Q-learning, counting collisions per cell (the cell both
       robots moved into; a swap puts half a collision in each of the two cells);
    2. then the centres (``centre_rule``, threshold delta) and the region C, every cell within
       R/2 grid steps of a centre;
    3. both robots in C observing each other (within R grid steps with ``scan_check``, else
       the partner in C): one joint table over (s1, s2) and 16 joint actions, greedy joint
       action, each robot exploring its own part (``per_robot``) or the whole joint action
       random (``joint``); a joint state's 16 entries are created on first use (acted in or
       bootstrapped from) at Q_1(s1, a1) + Q_2(s2, a2);
    4. a robot in C that does not observe its active partner acts on the optimistic estimate
       est(a_i) = max over the partner's cells of C (not its own) and its actions of the
       created joint entries (its own Q_i when none is created yet); observing the partner
       outside C (or ``seen_outside = optimistic``), outside C, or alone: its own Q_i;
    5. updates by the four cases independent / coordinated -> independent / coordinated.
    """
    from coordlearn.learners.cl import CLOptions

    o = options or CLOptions()
    rng = Stream(seed)
    n = domain.n_cells
    moves = move_table(domain, cfg.action_order)
    dist = bfs_distances(domain, moves)
    radius = int(params.scanning_distance_cl1 if variant == 1 else params.scanning_distance_cl2)
    n_off = params.offline_episodes
    tie_random = cfg.tie_break == "random"
    eps, alpha, gamma = params.epsilon, params.alpha, params.gamma
    q = [[[cfg.initial_q] * 4 for _ in range(n)] for _ in (0, 1)]
    joint: dict[tuple[int, int], list[float]] = {}
    counts = [0.0] * n
    centres: list[int] = []
    region: set[int] = set()
    log = Log()

    def sees(si: int, sj: int) -> bool:  # robot in si (in C) observes its partner in sj
        if o.scan_check:
            return 0 <= dist[si][sj] <= radius
        return sj in region

    def coordinated(s0: int, s1: int) -> bool:
        return s0 in region and s1 in region and sees(s0, s1)

    def joint_row(s0: int, s1: int) -> list[float]:  # created on first use
        if (s0, s1) not in joint:
            joint[(s0, s1)] = [q[0][s0][a0] + q[1][s1][a1] for a0 in range(4) for a1 in range(4)]
        return joint[(s0, s1)]

    def on_estimate(i: int, si: int, sj: int) -> bool:  # robot i in si, partner present in sj
        if si not in region:
            return False
        return o.seen_outside == "optimistic" or not sees(si, sj)

    def estimate(i: int, si: int) -> list[float] | None:
        best = [-math.inf] * 4
        found = False
        for z in sorted(region):
            if z == si:
                continue
            key = (si, z) if i == 0 else (z, si)
            if key not in joint:
                continue
            found = True
            for ja, v in enumerate(joint[key]):
                mine = divmod(ja, 4)[i]
                best[mine] = max(best[mine], v)
        return best if found else None

    def independent_value(i: int, b: int, b_other: int) -> float:
        if o.optimistic_bootstrap and b_other >= 0 and on_estimate(i, b, b_other):
            est = estimate(i, b)
            if est is not None:
                return 0.5 * max(est)
        return max(q[i][b])

    def robot_boot(i: int, s: Step) -> int:
        return bootstrap(i, s, domain.starts, cfg)

    for e in range(episodes):
        if e == n_off:  # the end of the off-line phase
            centres = centres_of(counts, params.delta, o.centre_rule, dist, radius)
            region = {s for s in range(n) for z in centres if 0 <= 2 * dist[s][z] <= radius}
        ep = Episode(domain)
        while ep.t < cfg.step_cap:
            p0, p1 = ep.pos
            coord = ep.active[0] and ep.active[1] and coordinated(p0, p1)
            act = [0, 0]
            if coord:
                row = joint_row(p0, p1)
                if o.joint_exploration == "joint" and rng.random() < eps:
                    ja = rng.randint(16)
                else:
                    ja = greedy(row, tie_random, rng)
                    if o.joint_exploration == "per_robot":
                        parts = list(divmod(ja, 4))
                        for i in (0, 1):
                            if rng.random() < eps:
                                parts[i] = rng.randint(4)
                        ja = parts[0] * 4 + parts[1]
                act = list(divmod(ja, 4))
            else:
                for i in (0, 1):
                    if not ep.active[i]:
                        continue
                    own, other = ep.pos[i], ep.pos[1 - i]
                    est = None
                    if ep.active[1 - i] and on_estimate(i, own, other):
                        est = estimate(i, own)
                    row = est if est is not None else q[i][own]
                    act[i] = epsilon_greedy(row, eps, tie_random, rng)
            s = step(moves, domain.goals, ep.pos, ep.active, act, cfg, params, rng)
            if s.collided and e < n_off:
                if s.nxt[0] == s.nxt[1]:
                    counts[s.nxt[0]] += 1.0
                else:  # a swap
                    counts[s.nxt[0]] += 0.5
                    counts[s.nxt[1]] += 0.5
            bcell = [robot_boot(i, s) if ep.active[i] else NO_UPDATE for i in (0, 1)]
            next_coord = bcell[0] >= 0 and bcell[1] >= 0 and coordinated(bcell[0], bcell[1])
            if coord and not (s.collided and cfg.collision_update == "none"):
                # the joint entry learns from both robots' rewards
                if next_coord:  # coordinated -> coordinated (both next cells non-terminal)
                    nmax = max(joint_row(bcell[0], bcell[1]))
                    y = s.rew[0] + s.rew[1] - 2 * cfg.move_cost + gamma * nmax
                else:  # coordinated -> independent: the sum of each robot's own target
                    y = 0.0
                    for i in (0, 1):
                        v = independent_value(i, bcell[i], bcell[1 - i]) if bcell[i] >= 0 else 0
                        y += target(s.rew[i], bcell[i], v, cfg, params)
                row = joint[(p0, p1)]
                row[ja] += alpha * (y - row[ja])
            elif not coord:
                for i in (0, 1):
                    if not ep.active[i] or bcell[i] == NO_UPDATE:
                        continue
                    if next_coord:  # independent -> coordinated: half the joint value
                        v = 0.5 * max(joint_row(bcell[0], bcell[1]))
                    elif bcell[i] >= 0:  # independent -> independent
                        v = independent_value(i, bcell[i], bcell[1 - i])
                    else:
                        v = 0.0
                    y = target(s.rew[i], bcell[i], v, cfg, params)
                    cell = q[i][ep.pos[i]]
                    cell[act[i]] += alpha * (y - cell[act[i]])
            ep.record(s)
            ep.pos, ep.active, done = advance(ep.pos, ep.active, s, domain.starts, cfg)
            if done:
                break
        ep.close(log)
    if episodes <= n_off:  # the off-line phase never ended inside the run
        centres = centres_of(counts, params.delta, o.centre_rule, dist, radius)
        region = {s for s in range(n) for z in centres if 0 <= 2 * dist[s][z] <= radius}
    return CLResult(q, joint, counts, centres, sorted(region), log)


# ------------------------------------------------------------------ IDL (Section IV)


def vision(domain, metric: str, moves) -> list[list[float]]:
    """The distance of "agent j is in vision" (Algorithm 2, line 6; ``IDLOptions.vision_metric``)
    between every two cells, from the cells' (row, column) or (``path``) in moves."""
    coords = [(int(r), int(c)) for r, c in domain.coords]
    path = bfs_distances(domain, moves) if metric == "path" else None
    out = []
    for k, (r1, c1) in enumerate(coords):
        row = []
        for u, (r2, c2) in enumerate(coords):
            dr, dc = abs(r1 - r2), abs(c1 - c2)
            if metric == "euclidean":
                d = math.sqrt(dr * dr + dc * dc)
            elif metric == "manhattan":
                d = float(dr + dc)
            elif metric == "chebyshev":
                d = float(max(dr, dc))
            elif metric == "squared":  # what Algorithm 3 calls "the Euclidean distance"
                d = float(dr * dr + dc * dc)
            elif metric == "neighbours":  # the 8 surrounding cells, whatever R is
                d = 0.0 if max(dr, dc) <= 1 else math.inf
            else:
                assert metric == "path" and path is not None
                d = float(path[k][u]) if path[k][u] >= 0 else math.inf
            row.append(d)
        out.append(row)
    return out


def diffusion(domain, u: int, k: int) -> float:
    """Equation (11) at cell k for a conflict in cell u, with Algorithm 3's (line 7) squared
    distance of the coordinates: exp(-((x_k - x_u)^2 + (y_k - y_u)^2) / 2) / sqrt(2 pi)."""
    (xk, yk), (xu, yu) = domain.coords[k], domain.coords[u]
    d2 = float((xk - xu) ** 2 + (yk - yu) ** 2)
    return math.exp(-0.5 * d2) / math.sqrt(2.0 * math.pi)


def algorithm3(
    domain,
    conflict: int,
    trajectory: set,
    trace: list,
    psi: list,
    xi: list,
    decay: float,
    normalise: bool,
) -> None:
    """Algorithm 3 for one robot after a collision in cell ``conflict``.

    Lines 4-7, for every cell k: its eligibility trace decays by ``decay`` (gamma ** lambda as
    printed) and gains 1 when k is in trajectory_list (equation (12)); then psi_k gains the
    *new* trace times the diffusion of the conflict to k (line 7; equation (14) writes the
    old trace, epsilon(t), which would give no credit at all at the first collision).
    Lines 8-10: xi_k = 1 - psi_k / max psi (G of equation (13)), when ``normalise``.
    """
    for k in range(len(trace)):
        trace[k] = decay * trace[k] + (1.0 if k in trajectory else 0.0)
        psi[k] = psi[k] + trace[k] * diffusion(domain, conflict, k)
    if normalise:
        normalise_xi(psi, xi)


def normalise_xi(psi: list, xi: list) -> None:
    """G of equation (13) as Algorithm 3, lines 8-10: max_temp = the largest psi,
    xi = 1 - psi / max_temp (left at 1 while every psi is 0, before any collision)."""
    top = max(psi)
    if top > 0.0:
        for k in range(len(psi)):
            xi[k] = 1.0 - psi[k] / top


@dataclass
class IDLResult:
    q: list  # q[i][s][a], the local tables Q_i
    qc: list  # qc[i]: js -> the 4 entries of Q_c(js, .), js = s_i * N + s_j
    xi: list
    trace: list
    psi: list
    taken: list  # per robot, (actions taken, actions taken from Q_c)
    log: Log


def idl(domain, params, cfg, episodes: int, seed: int, options=None) -> IDLResult:
    """Algorithm 2 for both robots, Algorithm 3 at every robot-robot collision.

    Per step, robot 1 then robot 2 (an arrived robot no longer acts):
    line 4 draw tau; line 5 coordinate when xi(s_i) <= tau; line 6 the other robot is in
    vision when it is still on the grid (active) and within R by the vision metric; lines
    7-10 then js = (s_i, s_j), a new Q_c row (``qc_init``) and the action from Q_c(js, .);
    lines 11-12 otherwise the action from Q_i(s_i, .); line 13 s_i joins trajectory_list.
    After the joint move: lines 14-17, the Q_c entry when the action came from Q_c, else the
    Q_i entry, towards r + gamma max_a Q_i(s_i', a) (both from Q_i); line 18 Algorithm 3
    for each robot at a collision (centred on the cell it acted from, or ``conflict_cell =
    next``: moved into).  trajectory_list is emptied at each episode start (``episode``);
    with ``normalise = episode`` xi is recomputed at each episode's end instead.
    """
    from coordlearn.learners.idl import IDLOptions

    o = options or IDLOptions()
    rng = Stream(seed)
    n = domain.n_cells
    moves = move_table(domain, cfg.action_order)
    seen = vision(domain, o.vision_metric, moves)
    radius = params.perception_distance
    lam, gamma = params.trace_decay, params.gamma
    decay = gamma**lam if o.decay == "gamma_pow_lambda" else gamma * lam
    tie_random = cfg.tie_break == "random"
    q = [[[cfg.initial_q] * 4 for _ in range(n)] for _ in (0, 1)]
    qc: list[dict[int, list[float]]] = [{}, {}]
    xi = [[1.0] * n for _ in (0, 1)]
    trace = [[0.0] * n for _ in (0, 1)]
    psi = [[0.0] * n for _ in (0, 1)]
    taken = [[0, 0], [0, 0]]
    trajectory: list[set[int]] = [set(), set()]
    log = Log()
    for _ in range(episodes):
        ep = Episode(domain)
        if o.trajectory_reset == "episode":
            trajectory = [set(), set()]
        while ep.t < cfg.step_cap:
            act, from_qc, js = [0, 0], [False, False], [0, 0]
            for i in (0, 1):
                if not ep.active[i]:
                    continue
                j = 1 - i
                si = ep.pos[i]
                tau = rng.random()  # line 4
                if xi[i][si] <= tau and ep.active[j] and seen[si][ep.pos[j]] <= radius:
                    js[i] = si * n + ep.pos[j]  # line 7
                    if js[i] not in qc[i]:  # line 8
                        qc[i][js[i]] = {
                            "initial": [cfg.initial_q] * 4,
                            "copy": list(q[i][si]),
                            "zero": [0.0] * 4,
                        }[o.qc_init]
                    act[i] = epsilon_greedy(qc[i][js[i]], params.epsilon, tie_random, rng)
                    from_qc[i] = True
                    taken[i][1] += 1
                else:  # lines 11-12
                    act[i] = epsilon_greedy(q[i][si], params.epsilon, tie_random, rng)
                taken[i][0] += 1
                trajectory[i].add(si)  # line 13
            s = step(moves, domain.goals, ep.pos, ep.active, act, cfg, params, rng)
            for i in (0, 1):
                if not ep.active[i]:
                    continue
                y = own_target(i, s, q[i], domain, cfg, params)
                if y is None:
                    continue
                row = qc[i][js[i]] if from_qc[i] else q[i][ep.pos[i]]  # line 15 or 16
                row[act[i]] += params.alpha * (y - row[act[i]])
            if s.collided:  # line 18: Algorithm 3 at a robot-robot collision
                for i in (0, 1):
                    conflict = s.nxt[i] if o.conflict_cell == "next" else ep.pos[i]
                    algorithm3(
                        domain,
                        conflict,
                        trajectory[i],
                        trace[i],
                        psi[i],
                        xi[i],
                        decay,
                        o.normalise == "collision",
                    )
            ep.record(s)
            ep.pos, ep.active, done = advance(ep.pos, ep.active, s, domain.starts, cfg)
            if done:
                break
        ep.close(log)
        if o.normalise == "episode":
            for i in (0, 1):
                normalise_xi(psi[i], xi[i])
    return IDLResult(q, qc, xi, trace, psi, taken, log)
