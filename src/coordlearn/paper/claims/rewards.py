"""Section V's claims on the rewards and collisions of Tables II and III: IDL against IL, JSAL
and CL, JSAL on CMU and as the maps grow, IL on the large maps.  Per claim: its threshold,
its margin, the numbers behind the verdict and why it fares as it does; then the claims.  A claim's
:class:`~coordlearn.paper.claims.base.Threshold` is written once, here, and read by everything
that judges it."""

from __future__ import annotations

from scipy import stats

from coordlearn.env.domains import LARGE_DOMAINS, SMALL_DOMAINS
from coordlearn.paper.claims.base import (
    ALL_MAPS,
    Claim,
    Evidence,
    OnMaps,
    Threshold,
    fmt_list,
    highest,
    lowest,
)
from coordlearn.params import Parameters

#: The maps of the first claim: all but SUNY, where the paper says coordination is not needed.
NOT_SUNY = tuple(d for d in SMALL_DOMAINS + LARGE_DOMAINS if d != "SUNY")


#: The large maps where the paper says IL already does well.
IL_GOOD_MAPS = ("MIT", "CIT", "SUNY", "CMU")


#: Reward of an episode ~ 20 (1 - c) - 10 c = 20 - 30 c (reproduction notes, section 1): every
#: collision costs the +20 of arriving and brings the -10 of colliding (Table I's rewards).
COLLISION_COST = Parameters().goal_reward - Parameters().collision_reward


def _cause(e: Evidence, d: str, worse: str, better: str) -> str:
    """Why ``worse`` earns less than ``better`` on ``d``: collisions (each costs about
    COLLISION_COST) when they explain at least half of the reward difference, else arrivals."""
    gap = e.value(d, better, "reward") - e.value(d, worse, "reward")
    cw, cb = (e.value(d, a, "collision_fraction") for a in (worse, better))
    if COLLISION_COST * (cw - cb) >= 0.5 * gap:
        return f"{d}: {worse} collides more ({cw:.3f} vs {cb:.3f})"
    return f"{d}: not collisions ({cw:.3f} vs {cb:.3f}) but fewer arrivals"


# .......................................................................... idl_beats_il

IDL_BEATS_IL = Threshold(0.0, ">")  # IDL's reward minus IL's, on every map but SUNY


def _idl_minus_il(e: Evidence, domains: tuple[str, ...] = ALL_MAPS) -> float:
    doms = [d for d in domains if d in NOT_SUNY]
    return lowest([e.value(d, "IDL", "reward") - e.value(d, "IL", "reward") for d in doms])


def _idl_beats_il(e: Evidence, domains: tuple[str, ...] = ALL_MAPS) -> str:
    return "; ".join(
        f"{d} {e.value(d, 'IDL', 'reward'):.2f} vs {e.value(d, 'IL', 'reward'):.2f}"
        for d in domains
        if d in NOT_SUNY
    )


def _why_idl_beats_il(e: Evidence) -> str:
    doms = [d for d in SMALL_DOMAINS + LARGE_DOMAINS if d != "SUNY"]
    bad = [
        d
        for d in doms
        if not IDL_BEATS_IL.holds(e.value(d, "IDL", "reward") - e.value(d, "IL", "reward"))
    ]
    if not bad:
        gain = min(e.value(d, "IDL", "reward") - e.value(d, "IL", "reward") for d in doms)
        return f"IDL ahead on all {len(doms)} maps (smallest margin {gain:.2f})"
    return f"fails on {len(bad)} of {len(doms)} maps: " + "; ".join(
        _cause(e, d, "IDL", "IL") for d in bad
    )


# ......................................................................... idl_near_jsal

NEAR = Threshold(1.0, "<=")  # |JSAL - IDL| reward, small maps


def _jsal_gaps(e: Evidence) -> dict[str, float]:
    return {d: e.value(d, "JSAL", "reward") - e.value(d, "IDL", "reward") for d in SMALL_DOMAINS}


def _largest_jsal_gap(e: Evidence) -> float:
    return highest([abs(g) for g in _jsal_gaps(e).values()])


def _idl_near_jsal(e: Evidence) -> str:
    return "; ".join(f"{d} gap {g:+.2f}" for d, g in _jsal_gaps(e).items())


def _why_idl_near_jsal(e: Evidence) -> str:
    parts = []
    for d in SMALL_DOMAINS:
        gap = e.value(d, "JSAL", "reward") - e.value(d, "IDL", "reward")
        dc = e.value(d, "IDL", "collision_fraction") - e.value(d, "JSAL", "collision_fraction")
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


# .......................................................................... idl_beats_cl

IDL_BEATS_CL = Threshold(0.0, ">")  # IDL's reward minus the better CL's, small maps


def _best_cl(e: Evidence, d: str, column: str = "reward") -> float:
    return highest([e.value(d, "CL1", column), e.value(d, "CL2", column)])


def _idl_over_cl(e: Evidence) -> float:
    return lowest([e.value(d, "IDL", "reward") - _best_cl(e, d) for d in SMALL_DOMAINS])


def _idl_beats_cl(e: Evidence) -> str:
    return "; ".join(
        f"{d} {e.value(d, 'IDL', 'reward'):.2f} vs best CL {_best_cl(e, d):.2f}"
        for d in SMALL_DOMAINS
    )


def _why_idl_beats_cl(e: Evidence) -> str:
    parts = []
    for d in SMALL_DOMAINS:
        a = e.value(d, "IDL", "reward")
        best = max(("CL1", "CL2"), key=lambda x: e.value(d, x, "reward"))
        if not IDL_BEATS_CL.holds(a - e.value(d, best, "reward")):
            parts.append(_cause(e, d, "IDL", best))
    return fmt_list(parts, "IDL ahead of both CL rows on HG, TTG and TR")


# .................................................................. idl_fewer_collisions

FEWER_COLLISIONS = Threshold(0.0, ">=")  # the least of IL's, CL1's, CL2's minus IDL's


def _least_other_collisions(e: Evidence, d: str) -> float:
    return lowest([e.value(d, x, "collision_fraction") for x in ("IL", "CL1", "CL2")])


def _collision_lead(e: Evidence) -> float:
    return lowest(
        [
            _least_other_collisions(e, d) - e.value(d, "IDL", "collision_fraction")
            for d in SMALL_DOMAINS
        ]
    )


def _idl_fewer_collisions(e: Evidence) -> str:
    return "; ".join(
        f"{d} {e.value(d, 'IDL', 'collision_fraction'):.2f} vs {_least_other_collisions(e, d):.2f}"
        for d in SMALL_DOMAINS
    )


def _why_idl_fewer_collisions(e: Evidence) -> str:
    parts = []
    for d in SMALL_DOMAINS:
        a = e.value(d, "IDL", "collision_fraction")
        others = {x: e.value(d, x, "collision_fraction") for x in ("IL", "CL1", "CL2")}
        low = min(others, key=lambda x: others[x])
        if not FEWER_COLLISIONS.holds(others[low] - a):
            parts.append(f"{d}: {low} {others[low]:.3f} < IDL {a:.3f}")
    return fmt_list(parts, "IDL collides least of IL, CL1, CL2 on HG, TTG and TR")


# ..................................................................... jsal_degrades_cmu

CMU_GAP = Threshold(5.0, ">")  # IL's reward minus JSAL's on CMU


def _cmu_gap(e: Evidence) -> float:
    return e.value("CMU", "IL", "reward") - e.value("CMU", "JSAL", "reward")


def _jsal_cmu(e: Evidence) -> str:
    a, b = e.value("CMU", "JSAL", "reward"), e.value("CMU", "IL", "reward")
    return f"JSAL {a:.2f} vs IL {b:.2f}"


def _why_jsal_cmu(e: Evidence) -> str:
    q = e.value("CMU", "JSAL", "q_values")
    js, il = e.value("CMU", "JSAL", "reward"), e.value("CMU", "IL", "reward")
    if CMU_GAP.holds(il - js):
        return (
            f"{q:,.0f} joint Q values are not learnt in 10,000 episodes: JSAL's Step "
            f"{e.value('CMU', 'JSAL', 'steps'):.1f} vs IL's "
            f"{e.value('CMU', 'IL', 'steps'):.1f}"
        )
    if il < 10.0:
        return (
            f"JSAL learns CMU ({js:.2f}) and it is IL that fails ({il:.2f}: robots that "
            f"seldom arrive)"
        )
    return f"JSAL learns CMU within 10,000 episodes ({js:.2f})"


# ................................................................ jsal_worse_when_larger

SIZE_TREND = Threshold(0.0, "<")  # Spearman's rho of JSAL's Q values and reward


def _size_rho(e: Evidence, doms: tuple[str, ...] = ALL_MAPS) -> float:
    size = [e.value(d, "JSAL", "q_values") for d in doms]
    reward = [e.value(d, "JSAL", "reward") for d in doms]
    return float(stats.spearmanr(size, reward).statistic)


def _jsal_rho(e: Evidence, domains: tuple[str, ...] = ALL_MAPS) -> float:
    return _size_rho(e, domains)


def _jsal_size(e: Evidence, domains: tuple[str, ...] = ALL_MAPS) -> str:
    maps = "the nine maps" if domains == ALL_MAPS else ", ".join(domains)
    return f"Spearman rho(Q values, reward) = {_size_rho(e, domains):+.2f} over {maps}"


def _why_jsal_size(e: Evidence) -> str:

    def rho(doms: list[str]) -> float:
        return stats.spearmanr(
            [e.value(d, "JSAL", "q_values") for d in doms],
            [e.value(d, "JSAL", "reward") for d in doms],
        ).statistic

    without = rho([d for d in SMALL_DOMAINS + LARGE_DOMAINS if d != "CMU"])
    if abs(without) < 0.5 * abs(rho(list(SMALL_DOMAINS + LARGE_DOMAINS))):
        return f"without CMU, rho = {without:+.2f}: the trend rests mostly on the largest map"
    return f"without CMU, rho = {without:+.2f}: the trend does not rest on CMU alone"


# ......................................................................... il_good_large

IL_GOOD = Threshold(15.0, ">")  # IL's reward on MIT, CIT, SUNY, CMU


def _il_lowest_large(e: Evidence) -> float:
    return lowest([e.value(d, "IL", "reward") for d in IL_GOOD_MAPS])


def _il_good_large(e: Evidence) -> str:
    return "; ".join(f"{d} {e.value(d, 'IL', 'reward'):.2f}" for d in IL_GOOD_MAPS)


def _why_il_good_large(e: Evidence) -> str:
    bad = [d for d in IL_GOOD_MAPS if not IL_GOOD.holds(e.value(d, "IL", "reward"))]
    if not bad:
        return f"IL above {IL_GOOD.value:g} on all four maps"
    return "; ".join(
        f"{d}: IL reward {e.value(d, 'IL', 'reward'):.2f} with collisions "
        f"{e.value(d, 'IL', 'collision_fraction'):.3f}: not collisions but robots "
        f"that seldom reach their goals"
        for d in bad
    )


# ............................................................................ the claims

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
)

#: The claims of this module that span Tables II and III: their margin and numbers on
#: some maps only (a table of the paper is judged by what is claimed about its own maps).
SPANNING: dict[str, tuple[OnMaps, OnMaps]] = {
    "idl_beats_il": (_idl_minus_il, _idl_beats_il),
    "jsal_worse_when_larger": (_jsal_rho, _jsal_size),
}
