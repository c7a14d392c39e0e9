"""Ours beside the paper's: Tables II and III side by side, and Section V's claims checked by code.

The committed results live in ``data/results/<reading>/`` (written by ``coordlearn
reproduce``; where they are absent, a classroom version, :mod:`coordlearn.paper.classroom`);
the paper's numbers in ``src/coordlearn/data/paper/reported_tables.csv``.
Every claim of Section V is one :class:`Claim` of :data:`CLAIMS`: its text, where the paper
makes it, its criterion, one number (its *margin*) computed from the :class:`Evidence` of a
summary table (and, for Fig. 7's claims, the independent degrees), the :class:`Threshold` the
margin must pass for the claim to hold, the numbers behind the verdict and an explanation of
it.  The threshold is written once per claim and read by everything that judges the claim:
chapter 8's verdicts, their explanations, and the multiverse's robust shares and
specification curves (:mod:`coordlearn.paper.robust_claims`).
The same criterion is applied to the paper's own table, where it can be, and to each of our
readings.  The identification study's tables are read by :mod:`coordlearn.experiment.identify`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from coordlearn.env.domains import LARGE_DOMAINS, SMALL_DOMAINS, load_domain
from coordlearn.experiment.manifest import verified
from coordlearn.experiment.readings import Reading, get_reading
from coordlearn.experiment.reporting import paper_tables
from coordlearn.paper.classroom import results_dir
from coordlearn.params import Parameters

READING_NAMES = ("literal", "identified")


def load_summary(reading: str, folder: str | Path | None = None) -> pd.DataFrame:
    """The ``summary.csv`` of a reading (by default the committed one)."""
    return pd.read_csv(verified(Path(folder or results_dir(reading))) / "summary.csv")


def load_degrees(reading: str, folder: str | Path | None = None) -> pd.DataFrame:
    return pd.read_csv(verified(Path(folder or results_dir(reading))) / "independent_degrees.csv")


def _pm(value: float, half: float, digits: int = 2) -> str:
    if not np.isfinite(value):
        return "n/a"
    if not np.isfinite(half):
        return f"{value:.{digits}f}"
    return f"{value:.{digits}f} ± {half:.{digits}f}"


def _count(value: float) -> str:
    """A count as printed in the tables: whole numbers as integers (``49``, ``283,024``),
    means over runs with two decimals."""
    if not np.isfinite(value):
        return "n/a"
    return f"{value:,.0f}" if float(value).is_integer() else f"{value:,.2f}"


def side_by_side(
    summaries: dict[str, pd.DataFrame], domains: tuple[str, ...], measure: str
) -> pd.DataFrame:
    """One row per (domain, approach): the paper's ``measure`` and ours under each reading.

    ``measure`` is ``reward``, ``collision_fraction``, ``steps`` or ``q_values`` (the counts
    have no interval).
    """
    ci = {
        "reward": "reward_ci95",
        "collision_fraction": "collision_ci95",
        "steps": "steps_ci95",
    }.get(measure)
    paper = paper_tables()
    paper = paper[paper["domain"].isin(domains)]
    rows = []
    for _, p in paper.iterrows():
        row = {"domain": p["domain"], "approach": p["approach"]}
        sources = {"paper": paper}
        sources.update(summaries)
        for name, table in sources.items():
            hit = table[(table["domain"] == p["domain"]) & (table["approach"] == p["approach"])]
            if hit.empty:
                row[name] = "n/a"
                continue
            h = hit.iloc[0]
            if ci is None:
                row[name] = _count(float(h[measure]))
            else:
                row[name] = _pm(float(h[measure]), float(h[ci]))
        rows.append(row)
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- claims


def cell_value(table: pd.DataFrame, domain: str, approach: str, col: str) -> float:
    """``col`` of the (first) row of ``domain`` and ``approach``, nan when there is none
    (on the columns' arrays: the claims read thousands of values per sweep)."""
    hit = (table["domain"].to_numpy() == domain) & (table["approach"].to_numpy() == approach)
    values = table[col].to_numpy()[hit]
    return float(values[0]) if len(values) else float("nan")


def conflict_cells(domain_name: str, reading: str | Reading = "identified") -> np.ndarray:
    """Cells that lie on a shortest path of robot 1 and on a shortest path of robot 2: where
    the two robots can meet when both take a shortest route (the doorway of HG, the tunnel
    of TTG, ...)."""
    setting = reading if isinstance(reading, Reading) else get_reading(reading)
    dom = setting.domain(domain_name)
    d = dom.distances
    on = []
    for i in (0, 1):
        s, g = dom.starts[i], dom.goals[i]
        on.append(d[s] + d[:, g] == d[s, g])
    return np.flatnonzero(on[0] & on[1])


@dataclass(frozen=True, eq=False)
class Evidence:
    """What a claim is judged on: a summary table shaped like Tables II and III, the learnt
    independent degrees (an empty frame where there are none) and the name of the reading
    both come from (``paper`` for the paper's own tables); ``setting`` is the reading itself
    where it is not one of the named ones (a reading of a sweep), for its robot cells."""

    table: pd.DataFrame
    degrees: pd.DataFrame
    reading: str
    setting: Reading | None = None

    @property
    def where(self) -> str | Reading:
        """The reading whose maps (robot cells) the evidence comes from."""
        return self.setting if self.setting is not None else self.reading


#: A margin within this much of its threshold (relative to the threshold, or absolute below
#: 1) is *at* the threshold: the tables' values are six-digit decimals, whose differences
#: and ratios are off by rounding in the last bits of a float (IDL's 352.8 Q values over
#: JSAL's 7,056 is 0.05 in decimals), so an equality in the numbers is an equality here.
TOLERANCE = 1e-9

#: The comparisons a :class:`Threshold` can make.
RULES = (">", ">=", "<", "<=")


@dataclass(frozen=True)
class Threshold:
    """Where a claim's margin must lie: ``rule`` (``>``, ``>=``, ``<``, ``<=``) ``value``.

    A margin within :data:`TOLERANCE` of ``value`` is at it: it holds for ``>=`` and ``<=``
    and fails for ``>`` and ``<``.  A margin that is not a number (a missing row) fails.
    """

    value: float
    rule: str

    def __post_init__(self) -> None:
        if self.rule not in RULES:
            raise ValueError(f"rule must be one of {', '.join(RULES)}, got {self.rule!r}")

    def at(self, margin: float) -> bool:
        """Whether ``margin`` is at the threshold (within :data:`TOLERANCE`)."""
        return abs(margin - self.value) <= TOLERANCE * max(1.0, abs(self.value))

    def holds(self, margin: float) -> bool:
        """Whether a claim whose margin is ``margin`` holds."""
        if np.isnan(margin):
            return False
        if self.at(margin):
            return self.rule in (">=", "<=")
        return margin > self.value if self.rule.startswith(">") else margin < self.value

    def __str__(self) -> str:
        return f"{self.rule} {self.value:g}"


@dataclass(frozen=True)
class Claim:
    """One statement of Section V: where it is made, the criterion that checks it, and the
    check itself as one number and one threshold: the claim holds when its ``margin`` on the
    evidence satisfies its :class:`Threshold` (the same threshold for chapter 8's verdicts,
    the explanation and the multiverse's robust shares and specification curves).  ``label``
    says what the margin is; ``numbers`` gives the numbers behind the verdict and ``explain``
    a short explanation of it, both computed from the same evidence."""

    key: str
    text: str
    where: str
    criterion: str
    label: str
    margin: Callable[[Evidence], float]
    threshold: Threshold
    numbers: Callable[[Evidence], str]
    explain: Callable[[Evidence], str]
    #: The claim rests on the independent degrees of Fig. 7, which the paper does not
    #: publish: it can be checked on our readings only.
    needs_degrees: bool = False

    def holds(self, e: Evidence) -> bool:
        """The verdict: the margin on ``e`` against the threshold."""
        return self.threshold.holds(float(self.margin(e)))

    def check(self, e: Evidence) -> tuple[bool, str]:
        """The verdict and the numbers behind it."""
        return self.holds(e), self.numbers(e)


# ..................................................................... thresholds

#: The threshold of each claim, by key: the one place a claim's threshold is written.
IDL_BEATS_IL = Threshold(0.0, ">")  # IDL's reward minus IL's, on every map but SUNY
NEAR = Threshold(1.0, "<=")  # |JSAL - IDL| reward, small maps
IDL_BEATS_CL = Threshold(0.0, ">")  # IDL's reward minus the better CL's, small maps
FEWER_COLLISIONS = Threshold(0.0, ">=")  # the least of IL's, CL1's, CL2's minus IDL's
CMU_GAP = Threshold(5.0, ">")  # IL's reward minus JSAL's on CMU
SIZE_TREND = Threshold(0.0, "<")  # Spearman's rho of JSAL's Q values and reward
Q_SHARE = Threshold(0.05, "<")  # IDL's Q values as a share of JSAL's
BELOW_CL = Threshold(0.0, ">")  # the smaller CL's Q values minus IDL's
STEP_ORDER = Threshold(0.0, ">")  # the smaller of IDL - IL and JSAL - IDL, Step
UNSTABLE = Threshold(0.0, ">")  # JSAL's Step interval minus the widest other
IL_GOOD = Threshold(15.0, ">")  # IL's reward on MIT, CIT, SUNY, CMU
AT_CONFLICTS = Threshold(0.0, ">")  # mean 1 - xi on the shared cells minus elsewhere
LOWER_TR = Threshold(0.0, ">")  # the smaller of HG's and TTG's mean 1 - xi minus TR's


def _lowest(values: list[float]) -> float:
    """The smallest value, or nan when one is missing (Python's ``min`` would depend on
    where the nan is)."""
    return float("nan") if any(np.isnan(v) for v in values) else float(min(values))


def _highest(values: list[float]) -> float:
    return float("nan") if any(np.isnan(v) for v in values) else float(max(values))


# ..................................................................... margins and numbers

#: The maps of the first claim: all but SUNY, where the paper says coordination is not needed.
NOT_SUNY = tuple(d for d in SMALL_DOMAINS + LARGE_DOMAINS if d != "SUNY")
#: The large maps where the paper says IL already does well.
IL_GOOD_MAPS = ("MIT", "CIT", "SUNY", "CMU")


#: Every map of Tables II and III: the maps of the claims that span both tables.
ALL_MAPS = SMALL_DOMAINS + LARGE_DOMAINS


def _idl_minus_il(e: Evidence, domains: tuple[str, ...] = ALL_MAPS) -> float:
    t = e.table
    doms = [d for d in domains if d in NOT_SUNY]
    return _lowest(
        [cell_value(t, d, "IDL", "reward") - cell_value(t, d, "IL", "reward") for d in doms]
    )


def _idl_beats_il(e: Evidence, domains: tuple[str, ...] = ALL_MAPS) -> str:
    t = e.table
    return "; ".join(
        f"{d} {cell_value(t, d, 'IDL', 'reward'):.2f} vs {cell_value(t, d, 'IL', 'reward'):.2f}"
        for d in domains
        if d in NOT_SUNY
    )


def _jsal_gaps(t: pd.DataFrame) -> dict[str, float]:
    return {
        d: cell_value(t, d, "JSAL", "reward") - cell_value(t, d, "IDL", "reward")
        for d in SMALL_DOMAINS
    }


def _largest_jsal_gap(e: Evidence) -> float:
    return _highest([abs(g) for g in _jsal_gaps(e.table).values()])


def _idl_near_jsal(e: Evidence) -> str:
    return "; ".join(f"{d} gap {g:+.2f}" for d, g in _jsal_gaps(e.table).items())


def _best_cl(t: pd.DataFrame, d: str, column: str = "reward") -> float:
    return _highest([cell_value(t, d, "CL1", column), cell_value(t, d, "CL2", column)])


def _idl_over_cl(e: Evidence) -> float:
    t = e.table
    return _lowest([cell_value(t, d, "IDL", "reward") - _best_cl(t, d) for d in SMALL_DOMAINS])


def _idl_beats_cl(e: Evidence) -> str:
    t = e.table
    return "; ".join(
        f"{d} {cell_value(t, d, 'IDL', 'reward'):.2f} vs best CL {_best_cl(t, d):.2f}"
        for d in SMALL_DOMAINS
    )


def _least_other_collisions(t: pd.DataFrame, d: str) -> float:
    return _lowest([cell_value(t, d, x, "collision_fraction") for x in ("IL", "CL1", "CL2")])


def _collision_lead(e: Evidence) -> float:
    t = e.table
    return _lowest(
        [
            _least_other_collisions(t, d) - cell_value(t, d, "IDL", "collision_fraction")
            for d in SMALL_DOMAINS
        ]
    )


def _idl_fewer_collisions(e: Evidence) -> str:
    t = e.table
    return "; ".join(
        f"{d} {cell_value(t, d, 'IDL', 'collision_fraction'):.2f} vs "
        f"{_least_other_collisions(t, d):.2f}"
        for d in SMALL_DOMAINS
    )


def _cmu_gap(e: Evidence) -> float:
    return cell_value(e.table, "CMU", "IL", "reward") - cell_value(e.table, "CMU", "JSAL", "reward")


def _jsal_cmu(e: Evidence) -> str:
    a, b = cell_value(e.table, "CMU", "JSAL", "reward"), cell_value(e.table, "CMU", "IL", "reward")
    return f"JSAL {a:.2f} vs IL {b:.2f}"


def _size_rho(t: pd.DataFrame, doms: tuple[str, ...] = ALL_MAPS) -> float:
    size = [cell_value(t, d, "JSAL", "q_values") for d in doms]
    reward = [cell_value(t, d, "JSAL", "reward") for d in doms]
    return float(stats.spearmanr(size, reward).statistic)


def _jsal_rho(e: Evidence, domains: tuple[str, ...] = ALL_MAPS) -> float:
    return _size_rho(e.table, domains)


def _jsal_size(e: Evidence, domains: tuple[str, ...] = ALL_MAPS) -> str:
    maps = "the nine maps" if domains == ALL_MAPS else ", ".join(domains)
    return f"Spearman rho(Q values, reward) = {_size_rho(e.table, domains):+.2f} over {maps}"


def q_shares(t: pd.DataFrame, domains: tuple[str, ...] = ALL_MAPS) -> dict[str, float]:
    """Per map: IDL's Q values as a share of JSAL's."""
    return {
        d: cell_value(t, d, "IDL", "q_values") / cell_value(t, d, "JSAL", "q_values")
        for d in domains
    }


def _largest_q_share(e: Evidence, domains: tuple[str, ...] = ALL_MAPS) -> float:
    return _highest(list(q_shares(e.table, domains).values()))


def _idl_q_share(e: Evidence, domains: tuple[str, ...] = ALL_MAPS) -> str:
    share = q_shares(e.table, domains)
    return f"largest share {max(share.values()):.1%} ({max(share, key=lambda d: share[d])})"


def _smaller_cl(t: pd.DataFrame, d: str) -> float:
    return _lowest([cell_value(t, d, "CL1", "q_values"), cell_value(t, d, "CL2", "q_values")])


def _q_below_cl(e: Evidence) -> float:
    t = e.table
    return _lowest([_smaller_cl(t, d) - cell_value(t, d, "IDL", "q_values") for d in SMALL_DOMAINS])


def _idl_q_below_cl(e: Evidence) -> str:
    t = e.table
    return "; ".join(
        f"{d} {cell_value(t, d, 'IDL', 'q_values'):.0f} vs {_smaller_cl(t, d):.0f}"
        for d in SMALL_DOMAINS
    )


def _steps(t: pd.DataFrame, d: str) -> tuple[float, float, float]:
    il, idl, js = (cell_value(t, d, a, "steps") for a in ("IL", "IDL", "JSAL"))
    return il, idl, js


def _step_gap(e: Evidence) -> float:
    gaps = []
    for d in SMALL_DOMAINS:
        il, idl, js = _steps(e.table, d)
        gaps += [idl - il, js - idl]
    return _lowest(gaps)


def _relation(a: float, b: float, digits: int = 1) -> str:
    """``a`` and ``b`` with the sign that holds between them as printed ("12.5 < 17.1")."""
    x, y = round(a, digits), round(b, digits)
    sign = "<" if x < y else ">" if x > y else "="
    return f"{a:.{digits}f} {sign} {b:.{digits}f}"


def _step_order(e: Evidence) -> str:
    parts = []
    for d in SMALL_DOMAINS:
        il, idl, js = _steps(e.table, d)
        # the signs that hold, so the numbers never print a false ordering
        middle = _relation(idl, js).split(" ", 1)[1]
        parts.append(f"{d} IL, IDL, JSAL: {_relation(il, idl)} {middle}")
    return "; ".join(parts)


def _step_intervals(t: pd.DataFrame, d: str) -> dict[str, float]:
    return {a: cell_value(t, d, a, "steps_ci95") for a in ("IL", "CL1", "CL2", "IDL", "JSAL")}


def _jsal_interval_lead(e: Evidence) -> float:
    leads = []
    for d in SMALL_DOMAINS:
        cis = _step_intervals(e.table, d)
        others = [v for a, v in cis.items() if a != "JSAL" and np.isfinite(v)]
        jsal = cis["JSAL"]
        if not np.isfinite(jsal):
            leads.append(float("nan"))
        elif not others:
            leads.append(float("inf"))  # JSAL's is the only interval there
        else:
            leads.append(jsal - max(others))
    return _lowest(leads)


def _jsal_unstable(e: Evidence) -> str:
    parts = []
    for d in SMALL_DOMAINS:
        cis = _step_intervals(e.table, d)
        top = max(cis, key=lambda a: -np.inf if not np.isfinite(cis[a]) else cis[a])
        parts.append(f"{d} widest: {top} ({cis[top]:.2f})")
    return "; ".join(parts)


def _il_lowest_large(e: Evidence) -> float:
    return _lowest([cell_value(e.table, d, "IL", "reward") for d in IL_GOOD_MAPS])


def _il_good_large(e: Evidence) -> str:
    return "; ".join(f"{d} {cell_value(e.table, d, 'IL', 'reward'):.2f}" for d in IL_GOOD_MAPS)


def _dependence(e: Evidence, d: str) -> pd.Series | None:
    """Robot 1's 1 - xi per cell of map ``d`` (None without IDL degrees)."""
    xi = e.degrees
    if xi.empty:
        return None
    g = xi[(xi["domain"] == d) & (xi["approach"] == "IDL") & (xi["robot"] == 1)]
    if g.empty:
        return None
    return 1.0 - g.set_index("cell")["independent_degree"]


def _inside_outside(e: Evidence, d: str) -> tuple[float, float] | None:
    dep = _dependence(e, d)
    if dep is None:
        return None
    cells = conflict_cells(d, e.where)
    return float(dep.loc[cells].mean()), float(dep.drop(index=cells).mean())


def _conflict_lead(e: Evidence) -> float:
    pairs = [_inside_outside(e, d) for d in SMALL_DOMAINS]
    if any(p is None for p in pairs):
        return float("nan")
    return _lowest([p[0] - p[1] for p in pairs if p is not None])


def _dependence_at_conflicts(e: Evidence) -> str:
    parts = []
    for d in SMALL_DOMAINS:
        p = _inside_outside(e, d)
        if p is None:
            return "no IDL degrees"
        parts.append(f"{d} {p[0]:.2f} vs {p[1]:.2f}")
    return "; ".join(parts)


def _mean_dependence(e: Evidence) -> dict[str, float] | None:
    m = {}
    for d in SMALL_DOMAINS:
        dep = _dependence(e, d)
        if dep is None:
            return None
        m[d] = float(dep.mean())
    return m


def _tr_lead(e: Evidence) -> float:
    m = _mean_dependence(e)
    if m is None:
        return float("nan")
    return _lowest([m["HG"], m["TTG"]]) - m["TR"]


def _dependence_lower_tr(e: Evidence) -> str:
    m = _mean_dependence(e)
    if m is None:
        return "no IDL degrees"
    return "; ".join(f"{d} {v:.3f}" for d, v in m.items())


# ..................................................................... why a claim fares as it does

#: Reward of an episode ~ 20 (1 - c) - 10 c = 20 - 30 c (reproduction notes, section 1): every
#: collision costs the +20 of arriving and brings the -10 of colliding (Table I's rewards).
COLLISION_COST = Parameters().goal_reward - Parameters().collision_reward


def _fmt_list(items: list[str], empty: str) -> str:
    return "; ".join(items) if items else empty


def _cause(t: pd.DataFrame, d: str, worse: str, better: str) -> str:
    """Why ``worse`` earns less than ``better`` on ``d``: collisions (each costs about
    COLLISION_COST) when they explain at least half of the reward difference, else arrivals."""
    gap = cell_value(t, d, better, "reward") - cell_value(t, d, worse, "reward")
    cw, cb = (cell_value(t, d, a, "collision_fraction") for a in (worse, better))
    if COLLISION_COST * (cw - cb) >= 0.5 * gap:
        return f"{d}: {worse} collides more ({cw:.3f} vs {cb:.3f})"
    return f"{d}: not collisions ({cw:.3f} vs {cb:.3f}) but fewer arrivals"


def _why_idl_beats_il(e: Evidence) -> str:
    t = e.table
    doms = [d for d in SMALL_DOMAINS + LARGE_DOMAINS if d != "SUNY"]
    bad = [
        d
        for d in doms
        if not IDL_BEATS_IL.holds(
            cell_value(t, d, "IDL", "reward") - cell_value(t, d, "IL", "reward")
        )
    ]
    if not bad:
        gain = min(
            cell_value(t, d, "IDL", "reward") - cell_value(t, d, "IL", "reward") for d in doms
        )
        return f"IDL ahead on all {len(doms)} maps (smallest margin {gain:.2f})"
    return f"fails on {len(bad)} of {len(doms)} maps: " + "; ".join(
        _cause(t, d, "IDL", "IL") for d in bad
    )


def _why_idl_near_jsal(e: Evidence) -> str:
    t = e.table
    parts = []
    for d in SMALL_DOMAINS:
        gap = cell_value(t, d, "JSAL", "reward") - cell_value(t, d, "IDL", "reward")
        dc = cell_value(t, d, "IDL", "collision_fraction") - cell_value(
            t, d, "JSAL", "collision_fraction"
        )
        if NEAR.holds(abs(gap)):
            parts.append(f"{d}: within {NEAR.value:g} ({gap:+.2f})")
        elif COLLISION_COST * dc >= 0.7 * gap:
            parts.append(
                f"{d}: gap {gap:+.2f}, of which extra collisions {COLLISION_COST * dc:+.2f}"
            )
        else:
            parts.append(
                f"{d}: gap {gap:+.2f}, extra collisions only {COLLISION_COST * dc:+.2f}: "
                f"IDL's robots arrive less often"
            )
    return "; ".join(parts)


def _why_idl_beats_cl(e: Evidence) -> str:
    t = e.table
    parts = []
    for d in SMALL_DOMAINS:
        a = cell_value(t, d, "IDL", "reward")
        best = max(("CL1", "CL2"), key=lambda x: cell_value(t, d, x, "reward"))
        if not IDL_BEATS_CL.holds(a - cell_value(t, d, best, "reward")):
            parts.append(_cause(t, d, "IDL", best))
    return _fmt_list(parts, "IDL ahead of both CL rows on HG, TTG and TR")


def _why_idl_fewer_collisions(e: Evidence) -> str:
    t = e.table
    parts = []
    for d in SMALL_DOMAINS:
        a = cell_value(t, d, "IDL", "collision_fraction")
        others = {x: cell_value(t, d, x, "collision_fraction") for x in ("IL", "CL1", "CL2")}
        low = min(others, key=lambda x: others[x])
        if not FEWER_COLLISIONS.holds(others[low] - a):
            parts.append(f"{d}: {low} {others[low]:.3f} < IDL {a:.3f}")
    return _fmt_list(parts, "IDL collides least of IL, CL1, CL2 on HG, TTG and TR")


def _why_jsal_cmu(e: Evidence) -> str:
    t = e.table
    q = cell_value(t, "CMU", "JSAL", "q_values")
    js, il = cell_value(t, "CMU", "JSAL", "reward"), cell_value(t, "CMU", "IL", "reward")
    if CMU_GAP.holds(il - js):
        return (
            f"{q:,.0f} joint Q values are not learnt in 10,000 episodes: JSAL's Step "
            f"{cell_value(t, 'CMU', 'JSAL', 'steps'):.1f} vs IL's "
            f"{cell_value(t, 'CMU', 'IL', 'steps'):.1f}"
        )
    if il < 10.0:
        return (
            f"JSAL learns CMU ({js:.2f}) and it is IL that fails ({il:.2f}: robots that "
            f"seldom arrive)"
        )
    return f"JSAL learns CMU within 10,000 episodes ({js:.2f})"


def _why_jsal_size(e: Evidence) -> str:
    t = e.table

    def rho(doms: list[str]) -> float:
        return stats.spearmanr(
            [cell_value(t, d, "JSAL", "q_values") for d in doms],
            [cell_value(t, d, "JSAL", "reward") for d in doms],
        ).statistic

    without = rho([d for d in SMALL_DOMAINS + LARGE_DOMAINS if d != "CMU"])
    if abs(without) < 0.5 * abs(rho(list(SMALL_DOMAINS + LARGE_DOMAINS))):
        return f"without CMU, rho = {without:+.2f}: the trend rests mostly on the largest map"
    return f"without CMU, rho = {without:+.2f}: the trend does not rest on CMU alone"


def _idl_joint_states(t: pd.DataFrame, d: str) -> float:
    return cell_value(t, d, "IDL", "states") - load_domain(d).n_cells


def _why_idl_q_share(e: Evidence) -> str:
    t = e.table
    doms = SMALL_DOMAINS + LARGE_DOMAINS
    share = q_shares(t)
    bad = [d for d in doms if not Q_SHARE.holds(share[d])]
    if not bad:
        return f"IDL's share of JSAL's Q values stays below {Q_SHARE.value:.0%} on all nine maps"
    paper = paper_tables()
    added = [
        cell_value(paper, d, "IDL", "states") - cell_value(paper, d, "IL", "states") for d in doms
    ]
    return (
        "; ".join(
            f"{d}: {share[d]:.1%}, IDL holds {_idl_joint_states(t, d):.1f} joint states per robot"
            for d in bad
        )
        + f" (the paper: {min(added):.2f} to {max(added):.2f})"
    )


def _why_idl_q_below_cl(e: Evidence) -> str:
    t = e.table
    parts = []
    for d in SMALL_DOMAINS:
        a = cell_value(t, d, "IDL", "q_values")
        b = min(cell_value(t, d, "CL1", "q_values"), cell_value(t, d, "CL2", "q_values"))
        if not BELOW_CL.holds(b - a):
            parts.append(f"{d}: {_idl_joint_states(t, d):.1f} joint states per robot")
    if not parts:
        return "IDL's Q table is the smaller one on HG, TTG and TR"
    return "IDL adds a Q_c row at every first perception: " + "; ".join(parts)


def _why_step_order(e: Evidence) -> str:
    t = e.table
    parts = []
    paper = paper_tables()
    for d in SMALL_DOMAINS:
        il, idl, js = (cell_value(t, d, a, "steps") for a in ("IL", "IDL", "JSAL"))
        if not STEP_ORDER.holds(idl - il):
            parts.append(f"{d}: IL's {il:.1f} ≥ IDL's {idl:.1f}")
        if not STEP_ORDER.holds(js - idl):
            parts.append(f"{d}: JSAL's {js:.1f} ≤ IDL's {idl:.1f}")
    js_ratio = [
        cell_value(t, d, "JSAL", "steps") / cell_value(paper, d, "JSAL", "steps")
        for d in SMALL_DOMAINS
    ]
    tail = f"our JSAL's Step is {min(js_ratio):.0%} to {max(js_ratio):.0%} of the paper's"
    return _fmt_list(parts, "the order holds on HG, TTG and TR") + "; " + tail


def _why_jsal_unstable(e: Evidence) -> str:
    paper = paper_tables()
    parts = [
        f"{d}: JSAL's Step interval {cell_value(e.table, d, 'JSAL', 'steps_ci95'):.2f} "
        f"(paper {cell_value(paper, d, 'JSAL', 'steps_ci95'):.2f})"
        for d in SMALL_DOMAINS
    ]
    return "our JSAL runs agree with one another: " + "; ".join(parts)


def _why_il_good_large(e: Evidence) -> str:
    t = e.table
    bad = [d for d in IL_GOOD_MAPS if not IL_GOOD.holds(cell_value(t, d, "IL", "reward"))]
    if not bad:
        return f"IL above {IL_GOOD.value:g} on all four maps"
    return "; ".join(
        f"{d}: IL reward {cell_value(t, d, 'IL', 'reward'):.2f} with collisions "
        f"{cell_value(t, d, 'IL', 'collision_fraction'):.3f}: not collisions but robots "
        f"that seldom reach their goals"
        for d in bad
    )


def _why_degrees(e: Evidence, conflict: bool) -> str:
    xi = e.degrees
    if xi.empty:
        return "no IDL degrees"
    parts = []
    for d in SMALL_DOMAINS:
        g = xi[(xi["domain"] == d) & (xi["approach"] == "IDL") & (xi["robot"] == 1)]
        dep = 1.0 - g.set_index("cell")["independent_degree"]
        if conflict:
            cells = conflict_cells(d, e.where)
            parts.append(
                f"{d}: {len(cells)} shared cells, peak {dep.max():.2f} "
                f"{'on' if dep.idxmax() in set(cells) else 'off'} them"
            )
        else:
            parts.append(f"{d}: {(dep > 0.5).mean():.0%} of cells above 0.5")
    return "; ".join(parts)


def _why_dependence_at_conflicts(e: Evidence) -> str:
    return _why_degrees(e, conflict=True)


def _why_dependence_lower_tr(e: Evidence) -> str:
    return _why_degrees(e, conflict=False)


# ..................................................................... the claims

CLAIMS: tuple[Claim, ...] = (
    Claim(
        "idl_beats_il",
        "IDL outperforms IL",
        "V-B, summary",
        "IDL reward > IL reward on every map but SUNY",
        "smallest IDL - IL reward, every map but SUNY",
        _idl_minus_il,
        IDL_BEATS_IL,
        _idl_beats_il,
        _why_idl_beats_il,
    ),
    Claim(
        "idl_near_jsal",
        "IDL comes near JSAL in the small domains",
        "V-B, Table II",
        "|JSAL - IDL| reward <= 1 on HG, TTG, TR",
        "largest |JSAL - IDL| reward gap, small maps",
        _largest_jsal_gap,
        NEAR,
        _idl_near_jsal,
        _why_idl_near_jsal,
    ),
    Claim(
        "idl_beats_cl",
        "IDL performs better than CL",
        "V-B, Table II",
        "IDL reward > max(CL1, CL2) on HG, TTG, TR",
        "smallest IDL - best CL reward, small maps",
        _idl_over_cl,
        IDL_BEATS_CL,
        _idl_beats_cl,
        _why_idl_beats_cl,
    ),
    Claim(
        "idl_fewer_collisions",
        "IDL collides less than CL and IL",
        "V-B, Table II",
        "IDL collision <= min(IL, CL1, CL2) on HG, TTG, TR",
        "smallest min(IL, CL1, CL2) - IDL collision fraction, small maps",
        _collision_lead,
        FEWER_COLLISIONS,
        _idl_fewer_collisions,
        _why_idl_fewer_collisions,
    ),
    Claim(
        "jsal_degrades_cmu",
        "JSAL degrades in CMU",
        "V-B, Table III, Fig. 5(d)",
        "CMU: JSAL reward < IL reward - 5",
        "IL - JSAL reward on CMU",
        _cmu_gap,
        CMU_GAP,
        _jsal_cmu,
        _why_jsal_cmu,
    ),
    Claim(
        "jsal_worse_when_larger",
        "JSAL's performance decreases as the state-action space grows",
        "V-B, Table III",
        "Spearman correlation of JSAL's Q values and reward over the nine maps < 0",
        "Spearman rho of JSAL's Q values and reward, nine maps",
        _jsal_rho,
        SIZE_TREND,
        _jsal_size,
        _why_jsal_size,
    ),
    Claim(
        "idl_q_share",
        "IDL needs far fewer Q values than JSAL",
        "V-B, Tables II and III",
        "IDL Q values < 5% of JSAL's on every map",
        "largest share of JSAL's Q values that IDL keeps",
        _largest_q_share,
        Q_SHARE,
        _idl_q_share,
        _why_idl_q_share,
    ),
    Claim(
        "idl_q_below_cl",
        "IDL needs fewer Q values than CL",
        "V-B, Table II",
        "IDL Q values < min(CL1, CL2) on HG, TTG, TR",
        "smallest min(CL1, CL2) - IDL Q values, small maps",
        _q_below_cl,
        BELOW_CL,
        _idl_q_below_cl,
        _why_idl_q_below_cl,
    ),
    Claim(
        "step_order",
        "IL takes the shortest paths, JSAL the longest detours, IDL in between",
        "V-B, Table II",
        "Step: IL < IDL < JSAL on HG, TTG, TR",
        "smallest of IDL - IL and JSAL - IDL Step, small maps",
        _step_gap,
        STEP_ORDER,
        _step_order,
        _why_step_order,
    ),
    Claim(
        "jsal_unstable",
        "JSAL is the most unstable approach",
        "V-B, Table II",
        "JSAL has the widest Step interval on HG, TTG, TR",
        "smallest JSAL - widest other Step interval, small maps",
        _jsal_interval_lead,
        UNSTABLE,
        _jsal_unstable,
        _why_jsal_unstable,
    ),
    Claim(
        "il_good_large",
        "IL already does well in MIT, CIT, SUNY and CMU",
        "V-B, Table III",
        "IL reward > 15 on those maps",
        "lowest IL reward on MIT, CIT, SUNY, CMU",
        _il_lowest_large,
        IL_GOOD,
        _il_good_large,
        _why_il_good_large,
    ),
    Claim(
        "dependence_at_doorways",
        "Dependence (1 - xi) is highest near doorways",
        "V-B, Fig. 7",
        "robot 1's mean 1 - xi on the cells both robots' shortest paths share > elsewhere, "
        "HG, TTG, TR",
        "smallest mean 1 - xi on the shared cells minus elsewhere, small maps",
        _conflict_lead,
        AT_CONFLICTS,
        _dependence_at_conflicts,
        _why_dependence_at_conflicts,
        needs_degrees=True,
    ),
    Claim(
        "dependence_lower_tr",
        "Dependence is lower in TR than in HG and TTG",
        "V-B, Fig. 7",
        "robot 1's mean 1 - xi over the map: TR < HG and TR < TTG",
        "min(HG, TTG) - TR mean 1 - xi",
        _tr_lead,
        LOWER_TR,
        _dependence_lower_tr,
        _why_dependence_lower_tr,
        needs_degrees=True,
    ),
)


#: A margin or the numbers behind it, computed on the maps given.
OnMaps = Callable[[Evidence, tuple[str, ...]], float | str]

#: The claims whose criterion spans Tables II and III, with their margin and numbers on
#: some maps only: a table of the paper is judged only by what is claimed about its own maps
#: (Table 8.B), against the claim's own threshold.
SPANNING_CHECKS: dict[str, tuple[OnMaps, OnMaps]] = {
    "idl_beats_il": (_idl_minus_il, _idl_beats_il),
    "jsal_worse_when_larger": (_jsal_rho, _jsal_size),
    "idl_q_share": (_largest_q_share, _idl_q_share),
}


def check_on_maps(key: str, e: Evidence, domains: tuple[str, ...]) -> tuple[bool, str]:
    """A claim's check on some maps only: the criterion of a claim that spans both tables
    (:data:`SPANNING_CHECKS`) applied to ``domains``, any other claim's check as it is."""
    claim = get_claim(key)
    if key not in SPANNING_CHECKS:
        return claim.check(e)
    margin, numbers = SPANNING_CHECKS[key]
    return claim.threshold.holds(float(margin(e, domains))), str(numbers(e, domains))


def get_claim(key: str) -> Claim:
    """The claim of :data:`CLAIMS` with this ``key``."""
    for claim in CLAIMS:
        if claim.key == key:
            return claim
    raise KeyError(f"no claim {key!r}; the claims are {', '.join(c.key for c in CLAIMS)}")


def _evidence(
    summaries: dict[str, pd.DataFrame], degrees: dict[str, pd.DataFrame], name: str
) -> Evidence:
    return Evidence(summaries[name], degrees.get(name, pd.DataFrame()), name)


def evaluate_claims(
    summaries: dict[str, pd.DataFrame], degrees: dict[str, pd.DataFrame]
) -> pd.DataFrame:
    """One row per claim: the criterion, its verdict on the paper's table (where the paper's
    evidence is a table) and on each of our readings, with the numbers behind each verdict.

    ``summaries`` and ``degrees`` map a reading's name to its ``summary.csv`` and
    ``independent_degrees.csv`` tables; a reading without degrees fails Fig. 7's claims.
    """
    paper = Evidence(paper_tables(), pd.DataFrame(), "paper")
    rows = []
    for claim in CLAIMS:
        row = {"claim": claim.text, "where": claim.where, "criterion": claim.criterion}
        if claim.needs_degrees:
            row["paper"] = "(figure, not public)"
            row["paper_numbers"] = ""
        else:
            ok, why = claim.check(paper)
            row["paper"] = "holds" if ok else "fails"
            row["paper_numbers"] = why
        for name in summaries:
            ok, why = claim.check(_evidence(summaries, degrees, name))
            row[name] = "holds" if ok else "fails"
            row[f"{name}_numbers"] = why
        rows.append(row)
    return pd.DataFrame(rows)


def claims_report(
    summaries: dict[str, pd.DataFrame], degrees: dict[str, pd.DataFrame]
) -> pd.DataFrame:
    """:func:`evaluate_claims` with a column ``<reading>_why`` per reading: a short
    explanation, computed from the same numbers, of why the claim holds or fails there."""
    table = evaluate_claims(summaries, degrees)
    for name in summaries:
        evidence = _evidence(summaries, degrees, name)
        table[f"{name}_why"] = [c.explain(evidence) for c in CLAIMS]
    return table


def claim_counts(table: pd.DataFrame, names: tuple[str, ...]) -> dict[str, int]:
    """How many claims hold under each column of a :func:`evaluate_claims` table."""
    return {n: int((table[n] == "holds").sum()) for n in names}


def headline(
    summaries: dict[str, pd.DataFrame], approaches: tuple[str, ...] = ("IL", "IDL", "JSAL")
) -> pd.DataFrame:
    """Per domain, the reward of each approach: the paper's and ours under each reading."""
    paper = paper_tables()
    rows = []
    for d in SMALL_DOMAINS + LARGE_DOMAINS:
        row: dict[str, object] = {"domain": d}
        for a in approaches:
            row[f"{a} paper"] = cell_value(paper, d, a, "reward")
            for name, table in summaries.items():
                row[f"{a} {name}"] = cell_value(table, d, a, "reward")
        rows.append(row)
    return pd.DataFrame(rows)
