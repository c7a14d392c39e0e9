"""Section V's claims on what the approaches cost: Q values (IDL against JSAL and CL) and steps
(the order of IL, IDL and JSAL; JSAL's instability).  Per claim: its threshold, its margin,
the numbers behind the verdict and why it fares as it does; then the claims.  A claim's
:class:`~coordlearn.paper.claims.base.Threshold` is written once, here, and read by everything
that judges it."""

from __future__ import annotations

import numpy as np

from coordlearn.env.domains import LARGE_DOMAINS, SMALL_DOMAINS, load_domain
from coordlearn.experiment.reporting import paper_tables
from coordlearn.paper.claims.base import (
    ALL_MAPS,
    Claim,
    Evidence,
    OnMaps,
    Threshold,
    cell_value,
    fmt_list,
    highest,
    lowest,
)


def _idl_joint_states(e: Evidence, d: str) -> float:
    return e.value(d, "IDL", "states") - load_domain(d).n_cells


# ........................................................................... idl_q_share

Q_SHARE = Threshold(0.05, "<")  # IDL's Q values as a share of JSAL's


def q_shares(e: Evidence, domains: tuple[str, ...] = ALL_MAPS) -> dict[str, float]:
    """Per map: IDL's Q values as a share of JSAL's."""
    return {d: e.value(d, "IDL", "q_values") / e.value(d, "JSAL", "q_values") for d in domains}


def _largest_q_share(e: Evidence, domains: tuple[str, ...] = ALL_MAPS) -> float:
    return highest(list(q_shares(e, domains).values()))


def _idl_q_share(e: Evidence, domains: tuple[str, ...] = ALL_MAPS) -> str:
    share = q_shares(e, domains)
    return f"largest share {max(share.values()):.1%} ({max(share, key=lambda d: share[d])})"


def _why_idl_q_share(e: Evidence) -> str:
    doms = SMALL_DOMAINS + LARGE_DOMAINS
    share = q_shares(e)
    bad = [d for d in doms if not Q_SHARE.holds(share[d])]
    if not bad:
        return f"IDL's share of JSAL's Q values stays below {Q_SHARE.value:.0%} on all nine maps"
    paper = paper_tables()
    added = [
        cell_value(paper, d, "IDL", "states") - cell_value(paper, d, "IL", "states") for d in doms
    ]
    return (
        "; ".join(
            f"{d}: {share[d]:.1%}, IDL holds {_idl_joint_states(e, d):.1f} joint states per robot"
            for d in bad
        )
        + f" (the paper: {min(added):.2f} to {max(added):.2f})"
    )


# ........................................................................ idl_q_below_cl

BELOW_CL = Threshold(0.0, ">")  # the smaller CL's Q values minus IDL's


def _smaller_cl(e: Evidence, d: str) -> float:
    return lowest([e.value(d, "CL1", "q_values"), e.value(d, "CL2", "q_values")])


def _q_below_cl(e: Evidence) -> float:
    return lowest([_smaller_cl(e, d) - e.value(d, "IDL", "q_values") for d in SMALL_DOMAINS])


def _idl_q_below_cl(e: Evidence) -> str:
    return "; ".join(
        f"{d} {e.value(d, 'IDL', 'q_values'):.0f} vs {_smaller_cl(e, d):.0f}" for d in SMALL_DOMAINS
    )


def _why_idl_q_below_cl(e: Evidence) -> str:
    parts = []
    for d in SMALL_DOMAINS:
        a = e.value(d, "IDL", "q_values")
        b = min(e.value(d, "CL1", "q_values"), e.value(d, "CL2", "q_values"))
        if not BELOW_CL.holds(b - a):
            parts.append(f"{d}: {_idl_joint_states(e, d):.1f} joint states per robot")
    if not parts:
        return "IDL's Q table is the smaller one on HG, TTG and TR"
    return "IDL adds a Q_c row at every first perception: " + "; ".join(parts)


# ............................................................................ step_order

STEP_ORDER = Threshold(0.0, ">")  # the smaller of IDL - IL and JSAL - IDL, Step


def _steps(e: Evidence, d: str) -> tuple[float, float, float]:
    il, idl, js = (e.value(d, a, "steps") for a in ("IL", "IDL", "JSAL"))
    return il, idl, js


def _step_gap(e: Evidence) -> float:
    gaps = []
    for d in SMALL_DOMAINS:
        il, idl, js = _steps(e, d)
        gaps += [idl - il, js - idl]
    return lowest(gaps)


def _relation(a: float, b: float, digits: int = 1) -> str:
    """``a`` and ``b`` with the sign that holds between them as printed ("12.5 < 17.1")."""
    x, y = round(a, digits), round(b, digits)
    sign = "<" if x < y else ">" if x > y else "="
    return f"{a:.{digits}f} {sign} {b:.{digits}f}"


def _step_order(e: Evidence) -> str:
    parts = []
    for d in SMALL_DOMAINS:
        il, idl, js = _steps(e, d)
        # the signs that hold, so the numbers never print a false ordering
        middle = _relation(idl, js).split(" ", 1)[1]
        parts.append(f"{d} IL, IDL, JSAL: {_relation(il, idl)} {middle}")
    return "; ".join(parts)


def _why_step_order(e: Evidence) -> str:
    parts = []
    paper = paper_tables()
    for d in SMALL_DOMAINS:
        il, idl, js = (e.value(d, a, "steps") for a in ("IL", "IDL", "JSAL"))
        if not STEP_ORDER.holds(idl - il):
            parts.append(f"{d}: IL's {il:.1f} ≥ IDL's {idl:.1f}")
        if not STEP_ORDER.holds(js - idl):
            parts.append(f"{d}: JSAL's {js:.1f} ≤ IDL's {idl:.1f}")
    js_ratio = [
        e.value(d, "JSAL", "steps") / cell_value(paper, d, "JSAL", "steps") for d in SMALL_DOMAINS
    ]
    tail = f"our JSAL's Step is {min(js_ratio):.0%} to {max(js_ratio):.0%} of the paper's"
    return fmt_list(parts, "the order holds on HG, TTG and TR") + "; " + tail


# ......................................................................... jsal_unstable

UNSTABLE = Threshold(0.0, ">")  # JSAL's Step interval minus the widest other


def _step_intervals(e: Evidence, d: str) -> dict[str, float]:
    return {a: e.value(d, a, "steps_ci95") for a in ("IL", "CL1", "CL2", "IDL", "JSAL")}


def _jsal_interval_lead(e: Evidence) -> float:
    leads = []
    for d in SMALL_DOMAINS:
        cis = _step_intervals(e, d)
        others = [v for a, v in cis.items() if a != "JSAL" and np.isfinite(v)]
        jsal = cis["JSAL"]
        if not np.isfinite(jsal):
            leads.append(float("nan"))
        elif not others:
            leads.append(float("inf"))  # JSAL's is the only interval there
        else:
            leads.append(jsal - max(others))
    return lowest(leads)


def _jsal_unstable(e: Evidence) -> str:
    parts = []
    for d in SMALL_DOMAINS:
        cis = _step_intervals(e, d)
        top = max(cis, key=lambda a: -np.inf if not np.isfinite(cis[a]) else cis[a])
        parts.append(f"{d} widest: {top} ({cis[top]:.2f})")
    return "; ".join(parts)


def _why_jsal_unstable(e: Evidence) -> str:
    paper = paper_tables()
    parts = [
        f"{d}: JSAL's Step interval {e.value(d, 'JSAL', 'steps_ci95'):.2f} "
        f"(paper {cell_value(paper, d, 'JSAL', 'steps_ci95'):.2f})"
        for d in SMALL_DOMAINS
    ]
    return "our JSAL runs agree with one another: " + "; ".join(parts)


# ............................................................................ the claims

CLAIMS: tuple[Claim, ...] = (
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
)

#: The claims of this module that span Tables II and III: their margin and numbers on
#: some maps only (a table of the paper is judged by what is claimed about its own maps).
SPANNING: dict[str, tuple[OnMaps, OnMaps]] = {
    "idl_q_share": (_largest_q_share, _idl_q_share),
}
