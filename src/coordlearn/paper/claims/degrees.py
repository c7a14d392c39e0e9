"""Section V's claims on Fig. 7, robot 1's learnt dependence 1 - xi (the paper does not publish
the figure's numbers, so these are checked on our readings only).  Per claim: its threshold,
its margin, the numbers behind the verdict and why it fares as it does; then the claims.  A claim's
:class:`~coordlearn.paper.claims.base.Threshold` is written once, here, and read by everything
that judges it."""

from __future__ import annotations

import pandas as pd

from coordlearn.env.domains import SMALL_DOMAINS
from coordlearn.paper.claims.base import Claim, Evidence, OnMaps, Threshold, lowest


def _inside_outside(e: Evidence, d: str) -> tuple[float, float] | None:
    dep = e.dependence(d)
    if dep is None:
        return None
    cells = e.shared_cells(d)
    return float(dep.loc[cells].mean()), float(dep.drop(index=cells).mean())


def _mean_dependence(e: Evidence) -> dict[str, float] | None:
    m = {}
    for d in SMALL_DOMAINS:
        dep = e.dependence(d)
        if dep is None:
            return None
        m[d] = float(dep.mean())
    return m


def _why_degrees(e: Evidence, conflict: bool) -> str:
    xi = e.degrees
    if xi.empty:
        return "no IDL degrees"
    parts = []
    for d in SMALL_DOMAINS:
        found = e.dependence(d)  # the evidence's own lookup (an empty map: an empty series)
        dep = pd.Series(dtype=float) if found is None else found
        if conflict:
            cells = e.shared_cells(d)
            parts.append(
                f"{d}: {len(cells)} shared cells, peak {dep.max():.2f} "
                f"{'on' if dep.idxmax() in set(cells) else 'off'} them"
            )
        else:
            parts.append(f"{d}: {(dep > 0.5).mean():.0%} of cells above 0.5")
    return "; ".join(parts)


# ................................................................ dependence_at_doorways

AT_CONFLICTS = Threshold(0.0, ">")  # mean 1 - xi on the shared cells minus elsewhere


def _conflict_lead(e: Evidence) -> float:
    pairs = [_inside_outside(e, d) for d in SMALL_DOMAINS]
    if any(p is None for p in pairs):
        return float("nan")
    return lowest([p[0] - p[1] for p in pairs if p is not None])


def _dependence_at_conflicts(e: Evidence) -> str:
    parts = []
    for d in SMALL_DOMAINS:
        p = _inside_outside(e, d)
        if p is None:
            return "no IDL degrees"
        parts.append(f"{d} {p[0]:.2f} vs {p[1]:.2f}")
    return "; ".join(parts)


def _why_dependence_at_conflicts(e: Evidence) -> str:
    return _why_degrees(e, conflict=True)


# ................................................................... dependence_lower_tr

LOWER_TR = Threshold(0.0, ">")  # the smaller of HG's and TTG's mean 1 - xi minus TR's


def _tr_lead(e: Evidence) -> float:
    m = _mean_dependence(e)
    if m is None:
        return float("nan")
    return lowest([m["HG"], m["TTG"]]) - m["TR"]


def _dependence_lower_tr(e: Evidence) -> str:
    m = _mean_dependence(e)
    if m is None:
        return "no IDL degrees"
    return "; ".join(f"{d} {v:.3f}" for d, v in m.items())


def _why_dependence_lower_tr(e: Evidence) -> str:
    return _why_degrees(e, conflict=False)


# ............................................................................ the claims

CLAIMS: tuple[Claim, ...] = (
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

#: The claims of this module that span Tables II and III: their margin and numbers on
#: some maps only (a table of the paper is judged by what is claimed about its own maps).
SPANNING: dict[str, tuple[OnMaps, OnMaps]] = {}
