"""IDL: independent-degree learning (Section IV, Algorithms 2 and 3).

Each robot i keeps a local table Q_i(s_i, a_i), a sparse joint-state table Q_c(js_i, a_i)
over js_i = (s_i, s_j) and an independent degree xi_i(s) per cell.  In cell s_i it tries to
coordinate with probability 1 - xi_i(s_i) (Algorithm 2, line 5); it acts on Q_c only when it
also perceives the other robot within the perception distance R (line 6), and otherwise acts
on Q_i.  Every robot-robot collision diffuses a "necessity of coordination" psi over the map
through eligibility traces of the episode's trajectory and a Gaussian of the Euclidean cell
distance (Algorithm 3, equations (11)-(14)); xi = 1 - psi / max psi.

The open points (the reproduction notes, ``book/notes.md``, section 2) are the fields of
:class:`IDLOptions`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np

from coordlearn.compiled import helper, loop
from coordlearn.env import rng
from coordlearn.env.domains import Domain
from coordlearn.env.dynamics import StepArrays, advance, env_step, record_step, start_episode
from coordlearn.learners.base import Approach, Context, RunResult
from coordlearn.learners.registry import register
from coordlearn.learners.rules import NO_UPDATE, bootstrap_cell, epsilon_greedy, row_max, td_target
from coordlearn.open_points import check_closed, code, open_point

DECAYS = ("gamma_pow_lambda", "gamma_times_lambda")
NORMALISES = ("collision", "episode")
VISION_METRICS = ("euclidean", "manhattan", "chebyshev", "path", "squared", "neighbours")
QC_INITS = ("initial", "copy", "zero")
#: The codes of ``IDLSetup.qc_init`` in the loop (indices among QC_INITS, :func:`code`).
QC_COPY, QC_ZERO = (QC_INITS.index(rule) for rule in ("copy", "zero"))
TRAJECTORY_RESETS = ("episode", "never")
CONFLICT_CELLS = ("current", "next")


@dataclass(frozen=True)
class IDLOptions:
    """The points Algorithms 2 and 3 leave open, with the text's reading as defaults.

    Attributes:
        decay: the trace decay of equation (12) and Algorithm 3, line 6: ``gamma_pow_lambda``
            (gamma ** lambda = 0.960, as printed) or ``gamma_times_lambda`` (0.76, TD(lambda)).
        normalise: when xi = 1 - psi / max psi is recomputed (Algorithm 3, lines 8-10):
            ``collision`` (at every collision, as Algorithm 3 does) or ``episode`` (psi
            accumulates at collisions and is normalised at the episode's end, as the text says).
        vision_metric: the distance of "agent j is in vision" (Algorithm 2, line 6):
            ``euclidean``, ``manhattan``, ``chebyshev`` (of the cells' (row, col)), ``path``
            (shortest path in moves on the map, grid steps), ``squared`` (the squared
            Euclidean distance that Algorithm 3 calls "the Euclidean distance", compared with
            R) or ``neighbours`` (the other robot is in one of the 8 surrounding cells,
            whatever R is).
        qc_init: a new Q_c row (Algorithm 2, line 8) starts at the dynamics' ``initial_q``
            (``initial``), as a copy of Q_i(s_i) (``copy``) or at 0 (``zero``).
        trajectory_reset: trajectory_list is emptied at every episode start (``episode``) or
            only once, at the start of the run (``never``, Algorithm 2, line 1 read literally).
        conflict_cell: the conflicting state s_i(t) the diffusion centres on: the cell the
            robot acted from (``current``) or the cell it moved into (``next``).
        xi_window: K, the delayed updating rule that Section VII leaves for future research
            (an invented rule): with K > 1, psi still accumulates at every conflict
            (equation (14)), but xi = G(psi) is recomputed only after every K-th episode,
            so that xi is adjusted from the conflicts of a window of K episodes; K = 1 (the
            default) is the paper's immediate rule, as ``normalise`` says.
    """

    decay: str = open_point(
        "gamma_pow_lambda",
        group="idl",
        section="2",
        point="trace decay of eq. (12)",
        wording="IDL's traces decay by {}",
        values=DECAYS,
        closed=True,
        labels={"gamma_pow_lambda": "gamma ** lambda", "gamma_times_lambda": "gamma * lambda"},
        evidence="[paper] printed gamma^lambda = 0.960; gamma lambda = 0.76 is the option",
    )
    normalise: str = open_point(
        "collision",
        group="idl",
        section="2",
        point="normalising psi",
        wording="IDL normalises psi {}",
        values=NORMALISES,
        closed=True,
        labels={"collision": "at every collision", "episode": "at the end of each episode"},
        evidence="[paper] Algorithm 3 at every collision; the text says after each episode",
    )
    vision_metric: str = open_point(
        "euclidean",
        group="idl",
        section="2",
        point="'agent j is in vision' metric",
        wording="IDL's robots see each other within R by the {} distance",
        values=VISION_METRICS,
        closed=True,
        evidence="[choice] the diffusion uses Euclidean distance",
    )
    qc_init: str = open_point(
        "initial",
        group="idl",
        section="2",
        point="a new Q_c row starts at",
        wording="a new Q_c row starts {}",
        values=QC_INITS,
        closed=True,
        labels={
            "initial": "at the initial Q value",
            "copy": "as a copy of Q_i(s_i)",
            "zero": "at 0",
        },
        evidence="[paper] added at the first perception (Alg. 2, line 8); its value is a choice",
    )
    trajectory_reset: str = open_point(
        "episode",
        group="idl",
        section="2",
        point="trajectory_list",
        wording="IDL's trajectory_list is emptied {}",
        values=TRAJECTORY_RESETS,
        closed=True,
        labels={"episode": "at every episode start", "never": "never (once, at the start)"},
        evidence="[choice] 'the state trajectory that causes an event'",
    )
    conflict_cell: str = open_point(
        "current",
        group="idl",
        section="2",
        point="conflicting state of the diffusion",
        wording="IDL's diffusion centres on {}",
        values=CONFLICT_CELLS,
        closed=True,
        labels={"current": "the cell acted from", "next": "the cell moved into"},
        evidence="[choice] s_i(t), the cell acted from",
    )
    xi_window: int = open_point(
        1,
        group="idl",
        section="2",
        point="delayed update of xi (Section VII)",
        wording="IDL recomputes xi once every {} episodes, from the conflicts of that window "
        "(a delayed updating rule)",
        values=(1, 10, 100),
        evidence="[paper] Section VII: xi is adjusted immediately; a delayed rule is left "
        "for future research",
        invented=True,
    )

    def __post_init__(self) -> None:
        if not isinstance(self.xi_window, (int, np.integer)) or self.xi_window < 1:
            raise ValueError(f"xi_window must be a whole number >= 1, got {self.xi_window!r}")
        check_closed(self)

    def replace(self, **changes: Any) -> IDLOptions:
        return replace(self, **changes)


class IDLTables(NamedTuple):
    """What one IDL run learnt, per robot (first axis).

    ``q`` (2, N, 4) the local tables Q_i; ``qc`` (2, N * N, 4) the joint-state tables Q_c,
    row s_i * N + s_j, meaningful only where ``present`` (2, N * N) is set; ``xi``, ``trace``
    and ``psi`` (2, N) the independent degrees, eligibility traces and psi of equation (14).
    """

    q: np.ndarray
    qc: np.ndarray
    present: np.ndarray
    xi: np.ndarray
    trace: np.ndarray
    psi: np.ndarray

    @property
    def joint_states(self) -> np.ndarray:
        """The number of joint states each robot's Q_c holds."""
        return self.present.sum(axis=1)


class IDLSetup(NamedTuple):
    """The per-run constants of :func:`idl_loop`: the geometry and the options."""

    vision: np.ndarray  # (N, N) the distances that Algorithm 2, line 6 compares with radius
    radius: float  # R, the perception distance
    diffusion: np.ndarray  # (N, N) equation (11), :func:`diffusion_matrix`
    decay: float  # the trace decay of equation (12)
    normalise_episode: bool  # IDLOptions.normalise == "episode"
    qc_init: int  # code(IDLOptions.qc_init): the initial Q value, QC_COPY of Q_i(s_i), QC_ZERO
    reset_trajectory: bool  # IDLOptions.trajectory_reset == "episode"
    conflict_next: bool  # IDLOptions.conflict_cell == "next"
    xi_window: int  # IDLOptions.xi_window: xi recomputed after every K-th episode (K > 1)


class IDLScratch(NamedTuple):
    """Scratch space of :func:`idl_loop` (a compiled loop cannot allocate)."""

    step: StepArrays
    perceived: np.ndarray  # (2,) whether robot i acts on Q_c in this step
    js: np.ndarray  # (2,) robot i's joint state s_i * N + s_j
    in_traj: np.ndarray  # (2, N) trajectory_list as membership flags

    @classmethod
    def allocate(cls, n_cells: int) -> IDLScratch:
        return cls(
            StepArrays.allocate(),
            np.zeros(2, np.bool_),
            np.zeros(2, np.int64),
            np.zeros((2, n_cells), np.bool_),
        )


def vision_distances(domain: Domain, metric: str) -> np.ndarray:
    """``(N, N)`` distances between cells under ``metric`` (unreachable pairs are infinite)."""
    if metric == "path":
        d = domain.distances.astype(np.float64)
        d[d < 0] = np.inf
        return d
    diff = np.abs(domain.coords[:, None, :] - domain.coords[None, :, :]).astype(np.float64)
    if metric == "euclidean":
        return np.sqrt((diff**2).sum(axis=2))
    if metric == "manhattan":
        return diff.sum(axis=2)
    if metric == "chebyshev":
        return diff.max(axis=2)
    if metric == "squared":
        return (diff**2).sum(axis=2)
    if metric == "neighbours":  # seen in the 8 surrounding cells (and its own), whatever R is
        return np.where(diff.max(axis=2) <= 1, 0.0, np.inf)
    raise ValueError(f"vision_metric must be one of {', '.join(VISION_METRICS)}, got {metric!r}")


def diffusion_matrix(domain: Domain) -> np.ndarray:
    """``f[u, k]``, equation (11) with the squared Euclidean cell distance of Algorithm 3,
    line 7: the share of a conflict in cell u diffused to cell k."""
    d2 = ((domain.coords[:, None, :] - domain.coords[None, :, :]) ** 2).sum(axis=2)
    return np.exp(-0.5 * d2) / np.sqrt(2.0 * np.pi)


@helper
def normalise_xi(psi, xi):
    """Equation (13) as Algorithm 3, lines 8-10, gives G: xi = 1 - psi / max psi."""
    top = 0.0
    for c in range(psi.shape[0]):
        if psi[c] > top:
            top = psi[c]
    if top > 0.0:  # psi is all zero only before the first collision, where xi stays 1
        for c in range(psi.shape[0]):
            xi[c] = 1.0 - psi[c] / top


@helper
def adjust_degrees(conflict, in_traj, trace, psi, xi, diffusion, decay, normalise_now):
    """Algorithm 3 for one robot after a collision in cell ``conflict``: the eligibility
    traces of equation (12) (lines 5-6), psi of equation (14) (line 7), and, when
    ``normalise_now``, the new xi (lines 8-10)."""
    for c in range(trace.shape[0]):
        trace[c] = decay * trace[c] + (1.0 if in_traj[c] else 0.0)
        psi[c] += trace[c] * diffusion[conflict, c]
    if normalise_now:
        normalise_xi(psi, xi)


@loop
def idl_loop(world, k, stream, episodes, log, tables, setup, counts, scratch):
    """Learn ``episodes`` episodes of Algorithm 2 for both robots into ``log``
    (:class:`~coordlearn.env.dynamics.LogArrays`).

    ``tables`` (:class:`IDLTables`) are learnt in place; ``setup`` (:class:`IDLSetup`) holds
    the geometry and the options; ``counts[i]`` collects robot i's (actions taken, actions
    taken from Q_c); ``scratch`` is :class:`IDLScratch`.
    """
    moves, starts, goals = world
    q, qc, present, xi, trace, psi = tables
    (
        vision,
        radius,
        diffusion,
        decay,
        normalise_episode,
        qc_init,
        reset_trajectory,
        conflict_next,
        xi_window,
    ) = setup
    s_arrays, perceived, js, in_traj = scratch
    pos, active, act, nxt, rew, reached = s_arrays
    n = moves.shape[0]
    in_traj[:, :] = False
    for ep in range(episodes):
        start_episode(log, ep, starts, s_arrays)
        if reset_trajectory:
            in_traj[:, :] = False
        t = 0
        while t < k.step_cap:
            for i in range(2):
                perceived[i] = False
                if not active[i]:
                    continue
                j = 1 - i
                tau = rng.random(stream)  # line 4
                s = pos[i]
                # lines 5-6: coordinate with probability 1 - xi, but only an active robot
                # within the perception distance can be seen
                if xi[i, s] <= tau and active[j] and vision[s, pos[j]] <= radius:
                    perceived[i] = True
                    js[i] = s * n + pos[j]
                    if not present[i, js[i]]:  # lines 8-9
                        present[i, js[i]] = True
                        if qc_init == QC_COPY:  # element by element: a row copy would allocate
                            for a in range(4):
                                qc[i, js[i], a] = q[i, s, a]
                        elif qc_init == QC_ZERO:
                            qc[i, js[i]] = 0.0
                        else:
                            qc[i, js[i]] = k.initial_q
                    act[i] = epsilon_greedy(
                        qc[i, js[i]], k.epsilon, k.tie_random, stream
                    )  # line 10
                    counts[i, 1] += 1
                else:
                    act[i] = epsilon_greedy(q[i, s], k.epsilon, k.tie_random, stream)  # lines 11-12
                counts[i, 0] += 1
                in_traj[i, s] = True  # line 13: only membership is ever asked of the list
            collided = env_step(world, k, s_arrays, stream)
            for i in range(2):
                if not active[i]:
                    continue
                b = bootstrap_cell(i, collided, s_arrays, starts, k)
                if b != NO_UPDATE:
                    # lines 14-17 (15 for Q_c, 17 for Q_i): both targets bootstrap from
                    # the local table Q_i(s_i')
                    nmax = row_max(q[i, b]) if b >= 0 else 0.0
                    target = td_target(rew[i], b, nmax, k)
                    if perceived[i]:
                        qc[i, js[i], act[i]] += k.alpha * (target - qc[i, js[i], act[i]])
                    else:
                        q[i, pos[i], act[i]] += k.alpha * (target - q[i, pos[i], act[i]])
            if collided:  # line 18: Algorithm 3 acts only on a robot-robot collision
                for i in range(2):
                    conflict = nxt[i] if conflict_next else pos[i]
                    adjust_degrees(
                        conflict,
                        in_traj[i],
                        trace[i],
                        psi[i],
                        xi[i],
                        diffusion,
                        decay,
                        not normalise_episode and xi_window == 1,
                    )
            record_step(log, ep, t, s_arrays)
            if collided:
                log.collided[ep] = True
            t += 1
            if advance(s_arrays, collided, starts, k):
                break
        log.steps[ep] = t
        if (normalise_episode and xi_window == 1) or (xi_window > 1 and (ep + 1) % xi_window == 0):
            for i in range(2):
                normalise_xi(psi[i], xi[i])


class IDL(Approach):
    """Independent-degree learning: States = N + |Q_c|, Actions = 4, Q values = 4 States.

    The run's result holds what it learnt (:class:`IDLTables`) as ``tables``.
    """

    name = "IDL"

    def __init__(self, options: IDLOptions | None = None) -> None:
        self.options = options or IDLOptions()

    def _run(self, ctx: Context) -> RunResult:
        o = self.options
        n = ctx.domain.n_cells
        lam = ctx.params.trace_decay
        gamma = ctx.params.gamma
        decay = gamma**lam if o.decay == "gamma_pow_lambda" else gamma * lam
        tables = IDLTables(
            q=np.full((2, n, 4), ctx.kernel.initial_q),
            qc=np.full((2, n * n, 4), ctx.kernel.initial_q),
            present=np.zeros((2, n * n), dtype=np.bool_),
            xi=np.ones((2, n)),
            trace=np.zeros((2, n)),
            psi=np.zeros((2, n)),
        )
        counts = np.zeros((2, 2), dtype=np.int64)
        log = ctx.log
        setup = IDLSetup(
            vision_distances(ctx.domain, o.vision_metric),
            float(ctx.params.perception_distance),
            diffusion_matrix(ctx.domain),
            float(decay),
            o.normalise == "episode",
            code(o, "qc_init"),
            o.trajectory_reset == "episode",
            o.conflict_cell == "next",
            int(o.xi_window),
        )
        idl_loop(
            ctx.world,
            ctx.kernel,
            ctx.stream,
            ctx.params.episodes,
            log.arrays,
            tables,
            setup,
            counts,
            IDLScratch.allocate(n),
        )
        joint = float(tables.joint_states.mean())
        states = n + joint
        coordinated = float(counts[:, 1].sum() / max(int(counts[:, 0].sum()), 1))
        return RunResult(
            log,
            states=states,
            actions=4,
            q_values=4 * states,
            independent_degree=tables.xi.copy(),
            extras={"joint_states": joint, "coordinated_fraction": coordinated},
            tables=tables,
        )


register(
    "IDL",
    IDL,
    options="idl",
    default_options=IDLOptions(),
    # Q_c (4 per joint state) and its flags, the vision and diffusion matrices
    memory=lambda n: 90.0 * n * n,
    order=40,
    color="#2ca02c",
    in_paper=True,
    description="independent-degree learning (Section IV, Algorithms 2, 3)",
)
