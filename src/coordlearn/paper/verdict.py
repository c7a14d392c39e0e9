"""The verdict in one minute: each claim of Section V as the paper states it, its verdict
across the plausible readings and the reason in plain words (the opening of chapter 8).

The claims and their criteria are :data:`coordlearn.paper.claims.CLAIMS`; the verdicts
across the multiverse's plausible set are :func:`coordlearn.paper.robustness.conclusion`.
This module adds what a reader needs first: the paper's own sentence for each claim
(:data:`SENTENCES`), and for each a number in plain words (:data:`MEASURES`) that says how far
our runs are from it, as the range over the plausible readings beside the paper's own value.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from coordlearn.env.domains import SMALL_DOMAINS
from coordlearn.experiment.reporting import paper_tables
from coordlearn.paper.claims import CLAIMS, Evidence, get_claim
from coordlearn.paper.robustness import SweepClaims

#: The paper's words behind each claim (Section V-B, shortened with "..."), and where.
SENTENCES: dict[str, tuple[str, str]] = {
    "idl_beats_il": ("IDL outperforms the uncoordinated approach IL", "summary"),
    "idl_near_jsal": (
        "IDL can achieve a reward ... quite near to the optimal reward in approach JSAL",
        "Table II",
    ),
    "idl_beats_cl": ("IDL performs better than the state-of-the-art approach CL", "summary"),
    "idl_fewer_collisions": (
        "IDL decreases the likelihood of collision compared with approaches CL and IL",
        "Table II",
    ),
    "jsal_degrades_cmu": ("JSAL converges too slowly to reach an optimal value", "CMU"),
    "jsal_worse_when_larger": (
        "as the state and action sizes grow, the performance of JSAL decreases",
        "Table III",
    ),
    "idl_q_share": (
        "IDL reduces the computational complexity ... significantly compared with ... JSAL",
        "Tables II, III",
    ),
    "idl_q_below_cl": (
        "IDL reduces the computational complexity slightly compared with approach CL",
        "Table II",
    ),
    "step_order": (
        "the step number ... in IDL is a bit higher than ... in IL but much lower than ... in JSAL",
        "Table II",
    ),
    "jsal_unstable": ("JSAL is the most unstable approach", "Table II"),
    "il_good_large": (
        "in some domains such as MIT, CIT, SUNY, and CMU, the IL approach can already "
        "achieve a very good performance",
        "Table III",
    ),
    "dependence_at_doorways": (
        "the values of 1 - ξ in the conflicting states ... are much higher than ... "
        "those 'safe' states",
        "Fig. 7",
    ),
    "dependence_lower_tr": (
        "the dependent degrees in domain TR are comparatively lower than those in the other "
        "two domains",
        "Fig. 7",
    ),
}


@dataclass(frozen=True)
class Measure:
    """One number per table of results that says how a claim fares, in plain words:
    ``words`` names it, ``value`` computes it from the evidence (NaN where it cannot be
    computed, as for Fig. 7's degrees on the paper's table), ``fmt`` prints it."""

    words: str
    value: Callable[[Evidence], float]
    fmt: str = "{:.2f}"


def _margin(key: str, sign: float = 1.0) -> Callable[[Evidence], float]:
    """The claim's own margin (the number its threshold judges), or minus it where the words
    read the other way round ("IDL's collisions above the fewest" is minus the claim's lead)."""
    margin = get_claim(key).margin

    def value(e: Evidence) -> float:
        return sign * float(margin(e))

    return value


def _step_order_maps(e: Evidence) -> float:
    def s(d: str, a: str) -> float:
        return e.value(d, a, "steps")

    return float(sum(s(d, "IL") < s(d, "IDL") < s(d, "JSAL") for d in SMALL_DOMAINS))


def _jsal_widest_maps(e: Evidence) -> float:
    count = 0
    for d in SMALL_DOMAINS:
        cis = {a: e.value(d, a, "steps_ci95") for a in ("IL", "CL1", "CL2", "IDL", "JSAL")}
        finite = {a: v for a, v in cis.items() if np.isfinite(v)}
        count += bool(finite) and max(finite, key=lambda a: finite[a]) == "JSAL"
    return float(count)


#: For each claim, the number that says in plain words how it fares: the claim's own margin
#: (or minus it) wherever that reads plainly, and for the two orderings of steps the count of
#: small maps where the order holds, which a reader takes in faster than a smallest gap.
MEASURES: dict[str, Measure] = {
    "idl_beats_il": Measure(
        "IDL's smallest lead over IL, 8 maps", _margin("idl_beats_il"), "{:+.2f}"
    ),
    "idl_near_jsal": Measure("largest IDL-JSAL reward gap, small maps", _margin("idl_near_jsal")),
    "idl_beats_cl": Measure(
        "IDL's smallest lead over the better CL, small maps", _margin("idl_beats_cl"), "{:+.2f}"
    ),
    "idl_fewer_collisions": Measure(
        "IDL's collisions above the fewest of IL's and CL's, worst small map",
        _margin("idl_fewer_collisions", -1.0),
        "{:+.3f}",
    ),
    "jsal_degrades_cmu": Measure(
        "IL's lead over JSAL on CMU", _margin("jsal_degrades_cmu"), "{:+.2f}"
    ),
    "jsal_worse_when_larger": Measure(
        "rank correlation of JSAL's table size and reward",
        _margin("jsal_worse_when_larger"),
        "{:+.2f}",
    ),
    "idl_q_share": Measure(
        "IDL's largest share of JSAL's Q values", _margin("idl_q_share"), "{:.1%}"
    ),
    "idl_q_below_cl": Measure(
        "IDL's Q values above the smaller CL's, worst small map",
        _margin("idl_q_below_cl", -1.0),
        "{:+,.0f}",
    ),
    "step_order": Measure(
        "small maps (of 3) whose Step is shortest for IL and longest for JSAL",
        _step_order_maps,
        "{:.0f}",
    ),
    "jsal_unstable": Measure(
        "small maps (of 3) where JSAL's Step varies most", _jsal_widest_maps, "{:.0f}"
    ),
    "il_good_large": Measure("IL's lowest reward on MIT, CIT, SUNY, CMU", _margin("il_good_large")),
    "dependence_at_doorways": Measure(
        "dependence 1 - ξ on the shared cells above elsewhere, worst small map",
        _margin("dependence_at_doorways"),
        "{:+.2f}",
    ),
    "dependence_lower_tr": Measure(
        "TR's mean dependence above the lower of HG's and TTG's",
        _margin("dependence_lower_tr", -1.0),
        "{:+.3f}",
    ),
}


def _fmt(measure: Measure, value: float) -> str:
    return "n/a" if not np.isfinite(value) else measure.fmt.format(value)


def _hinge_words(factor: str) -> str:
    """The factor a claim hinges on most, in words (no field names)."""
    from coordlearn.experiment.readings import resolve

    if factor in ("", "nothing"):
        return ""
    if factor.endswith(" blocked cells"):
        return f"which cell {factor.split()[0]}'s map lacks"
    if factor.endswith(" cells"):
        return f"the robots' start cells on {factor.split()[0]}"
    try:
        point = resolve(factor)
    except KeyError:
        return factor
    return point.point + (" (an invented rule)" if point.invented else "")


def verdict_table(judged: SweepClaims) -> pd.DataFrame:
    """One row per claim, in :data:`CLAIMS`' order: the paper's sentence and where it says it,
    the verdict across the readings of ``judged`` (the plausible set: robust, hinges on a
    guess, fails throughout, :func:`coordlearn.paper.robustness.conclusion`) with the
    number of readings under which it holds, the reason in plain words (:data:`MEASURES`:
    our range over the readings, then the paper's own value, and for a claim that hinges on
    a guess the open point it hinges on most) and the claim's key."""
    from coordlearn.paper import robustness

    conclusion = robustness.conclusion(judged).set_index("claim")
    hinges = robustness.hinges(judged).set_index("claim")
    shares = robustness.robust_claims.robust_shares(judged.verdicts).set_index("claim")
    paper = Evidence(paper_tables(), pd.DataFrame(), "paper")
    rows = []
    for claim in CLAIMS:
        measure = MEASURES[claim.key]
        values = np.array([measure.value(e) for e in judged.evidence.values()], dtype=float)
        low, high = np.nanmin(values), np.nanmax(values)
        ours = (
            _fmt(measure, low) if low == high else f"{_fmt(measure, low)} to {_fmt(measure, high)}"
        )
        theirs = (
            "the paper's figure is not public"
            if claim.needs_degrees
            else f"paper {_fmt(measure, measure.value(paper))}"
        )
        word = str(conclusion.loc[claim.key, "verdict"])
        held, total = (int(shares.loc[claim.key, k]) for k in ("holds", "readings"))
        why = f"{measure.words}: {ours} ({theirs})"
        hinge = _hinge_words(str(hinges.loc[claim.key, "hinges most on"]))
        if word == "hinges on a guess" and hinge:
            why += f"; it hinges most on {hinge}"
        sentence, where = SENTENCES[claim.key]
        rows.append(
            {
                "the paper says": f"“{sentence}” ({where})",
                "verdict": f"{word} ({held} of {total})",
                "holds under": f"{held} of {total}",
                "why, in plain words": why,
                # as code with a break opportunity (<wbr>, no character) after each "_", so
                # that the column stays narrow and a copied key is the key itself
                "claim in the code": "<code>" + claim.key.replace("_", "_<wbr>") + "</code>",
                "kind": word,
            }
        )
    return pd.DataFrame(rows)


#: The verdicts in the order the book shows them (:func:`by_verdict`).
KINDS = ("robust", "hinges on a guess", "fails throughout")


def by_verdict(table: pd.DataFrame) -> list[tuple[str, pd.DataFrame]]:
    """A :func:`verdict_table` as one short table per verdict (:data:`KINDS`, the claims in
    :data:`CLAIMS`' order within each): the verdict becomes the table's heading, so its rows
    keep only how many readings the claim holds under, and each table stays well under a
    screen tall where the whole one is two screens."""
    parts = []
    for kind in KINDS:
        part = table[table["kind"] == kind].drop(columns=["verdict", "kind"])
        if len(part):
            parts.append((kind, part.reset_index(drop=True)))
    return parts


def counts(table: pd.DataFrame) -> dict[str, int]:
    """How many claims of a :func:`verdict_table` are robust, hinge on a guess, fail."""
    kinds = table["kind"].value_counts()
    return {
        "robust": int(kinds.get("robust", 0)),
        "hinges": int(kinds.get("hinges on a guess", 0)),
        "fails": int(kinds.get("fails throughout", 0)),
        "claims": len(table),
    }
