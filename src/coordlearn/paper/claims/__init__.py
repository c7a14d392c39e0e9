"""Section V's claims checked by code.

Every claim of Section V is one :class:`Claim` of :data:`CLAIMS`: its text, where the paper
makes it, its criterion, one number (its *margin*) computed from the :class:`Evidence` of a
summary table (and, for Fig. 7's claims, the independent degrees), the :class:`Threshold` the
margin must pass for the claim to hold, the numbers behind the verdict and an explanation of
it.  The threshold is written once per claim and read by everything that judges the claim:
chapter 8's verdicts, their explanations, and the multiverse's robust shares and
specification curves (:mod:`coordlearn.paper.robust_claims`).  The same criterion is applied
to the paper's own table, where it can be, and to each of our readings.

The claims live by subject, each with its threshold, margin, numbers and explanation side by
side: :mod:`.rewards` (Tables II and III's rewards and collisions), :mod:`.costs` (Q values
and steps), :mod:`.degrees` (Fig. 7); :mod:`.base` holds what they are made of.  A new claim
is one ``Claim`` in its subject's ``CLAIMS`` and its key in :data:`ORDER`.
"""

from __future__ import annotations

import pandas as pd

from coordlearn.experiment.reporting import paper_tables
from coordlearn.paper.claims import costs, degrees, rewards
from coordlearn.paper.claims.base import (
    ALL_MAPS,
    Claim,
    Evidence,
    OnMaps,
    Threshold,
    cell_value,
    conflict_cells,
)
from coordlearn.paper.claims.costs import q_shares
from coordlearn.paper.claims.rewards import COLLISION_COST

#: The claims in the order of Section V (and of chapter 8's tables).
ORDER = (
    "idl_beats_il",
    "idl_near_jsal",
    "idl_beats_cl",
    "idl_fewer_collisions",
    "jsal_degrades_cmu",
    "jsal_worse_when_larger",
    "idl_q_share",
    "idl_q_below_cl",
    "step_order",
    "jsal_unstable",
    "il_good_large",
    "dependence_at_doorways",
    "dependence_lower_tr",
)
_BY_KEY = {c.key: c for c in rewards.CLAIMS + costs.CLAIMS + degrees.CLAIMS}

#: Every claim of Section V, in :data:`ORDER`.
CLAIMS: tuple[Claim, ...] = tuple(_BY_KEY[k] for k in ORDER)

#: The claims whose criterion spans Tables II and III, with their margin and numbers on
#: some maps only: a table of the paper is judged only by what is claimed about its own maps
#: (Table 8.B), against the claim's own threshold.
SPANNING_CHECKS: dict[str, tuple[OnMaps, OnMaps]] = {
    **rewards.SPANNING,
    **costs.SPANNING,
    **degrees.SPANNING,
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


__all__ = [
    "ALL_MAPS",
    "CLAIMS",
    "COLLISION_COST",
    "ORDER",
    "SPANNING_CHECKS",
    "Claim",
    "Evidence",
    "Threshold",
    "cell_value",
    "check_on_maps",
    "claim_counts",
    "claims_report",
    "conflict_cells",
    "evaluate_claims",
    "get_claim",
    "q_shares",
]
