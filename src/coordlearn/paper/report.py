"""What the book's chapters say about the identification study and the reconstructions.

Small readers of committed files, shared by the chapters so that two chapters quoting the
same number compute it the same way: :func:`q_lambda_check` (do Q(lambda) baselines fit the
paper's IL and JSAL rows better than one-step Q-learning?) and :func:`reconstructions` (every
part of the reproduction that is not printed in the paper, from the maps' headers).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from coordlearn.env.domains import DOMAIN_NAMES, LARGE_DOMAINS, SMALL_DOMAINS, load_domain
from coordlearn.experiment import identify
from coordlearn.experiment.readings import FIRST_IDENTIFIED, IDENTIFIED
from coordlearn.experiment.reporting import paper_tables
from coordlearn.paper.claims import cell_value

#: The study's candidates that switch the baselines to Q(lambda), and what each is compared
#: with: the same reading with one-step Q-learning.
Q_LAMBDA_PAIRS = (("q_lambda", "base"), ("q_lambda,initial_q=0", "initial_q=0"))


@dataclass(frozen=True)
class QLambdaCheck:
    """The study's verdict on Q(lambda) baselines (scores: mean capped z, lower is better).

    Attributes:
        optimistic: Q(lambda) and one-step scores with every Q value starting at +5 (the base).
        zero: the same pair with Q values starting at 0.
        best: the identified reading's candidate and its score.
        combined: the best candidate with Q(lambda) added, and its score (None if not run).
        used: whether the identified reading's baselines use Q(lambda).
    """

    optimistic: tuple[float, float]
    zero: tuple[float, float]
    best: tuple[str, float]
    combined: tuple[str, float] | None
    used: bool

    @staticmethod
    def word(pair: tuple[float, float]) -> str:
        """``better`` if the Q(lambda) score (first) is lower than the one-step score."""
        return "better" if pair[0] < pair[1] else "worse"


def q_lambda_check(readings: pd.DataFrame | None = None) -> QLambdaCheck:
    """Read the Q(lambda) comparison from the study's ``readings.csv``."""
    if readings is None:
        readings = identify.load_identification("readings")
    score = readings.set_index("candidate")["score"].astype(float)
    (lam, one), (lam0, one0) = Q_LAMBDA_PAIRS
    best = identify.candidate_of(readings, FIRST_IDENTIFIED.dynamics)
    name = f"{best}+q_lambda"
    combined = (name, float(score[name])) if name in score.index else None
    return QLambdaCheck(
        optimistic=(float(score[lam]), float(score[one])),
        zero=(float(score[lam0]), float(score[one0])),
        best=(best, float(score[best])),
        combined=combined,
        used=bool(FIRST_IDENTIFIED.dynamics.baseline_trace),
    )


def reconstructions() -> pd.DataFrame:
    """One row per reconstructed input of the reproduction: Fig. 1's MDP, the nine maps (from
    their headers: source, confidence, and our free cells beside the paper's N, the IL States
    of Tables II and III), the robot cells that the identified reading moves, and CL."""
    paper = paper_tables()
    rows = [
        {
            "what": "Fig. 1: the company MDP",
            "source": "Andrew Moore's tutorial example on MDPs (the figure is not public)",
            "confidence": "reconstruction: the probabilities may differ from the paper's",
            "cells": "",
        }
    ]
    for name in DOMAIN_NAMES:
        domain = load_domain(name)
        header = domain.header
        figure = str(header.get("figure", name)).replace(" of the paper", "")
        n_paper = int(cell_value(paper, name, "IL", "states"))
        rows.append(
            {
                "what": f"{figure}: {name} map",
                "source": str(header.get("source", "")),
                "confidence": str(header.get("confidence", "")),
                "cells": f"{domain.n_cells} (paper {n_paper})",
            }
        )
    for name, pair in IDENTIFIED.robot_cells.items():
        rows.append(
            {
                "what": f"{name} robot cells (identified reading)",
                "source": "the robot-cell study (every pair screened; chapter 7)",
                "confidence": f"{tuple(pair[0])} and {tuple(pair[1])}: a plausible pair, fitted "
                "to IL and JSAL",
                "cells": "",
            }
        )
    rows.append(
        {
            "what": "CL (CL1, CL2)",
            "source": "the paper's description and the counts of Tables II and III",
            "confidence": "reconstruction: the full text of CL is not public",
            "cells": "",
        }
    )
    return pd.DataFrame(rows)


def fits(summary: pd.DataFrame, domains: tuple[str, ...], approaches: tuple[str, ...]) -> int:
    """How many of the Reward, Collision and Step values of these rows lie within z <= 2 of
    the paper's (z as in the identification study: the paper's 95% half-width, floored)."""
    paper = paper_tables()
    rows = paper[paper["domain"].isin(domains) & paper["approach"].isin(approaches)]
    merged = rows.merge(summary, on=["domain", "approach"], suffixes=("_paper", ""))
    count = 0
    for col, floor in identify.FLOORS.items():
        unit = np.maximum(merged[f"{identify.CI[col]}_paper"], floor)
        z = ((merged[col] - merged[f"{col}_paper"]).abs() / unit).fillna(identify.Z_CAP)
        count += int((z <= 2).sum())
    return count


#: The claims of :data:`coordlearn.paper.claims.CLAIMS` that speak for each of the paper's
#: result tables and figures.
ARTEFACT_CLAIMS: dict[str, tuple[str, ...]] = {
    "Table II": (
        "idl_beats_il",
        "idl_near_jsal",
        "idl_beats_cl",
        "idl_fewer_collisions",
        "idl_q_share",
        "idl_q_below_cl",
        "step_order",
        "jsal_unstable",
    ),
    "Table III": (
        "idl_beats_il",
        "jsal_degrades_cmu",
        "jsal_worse_when_larger",
        "idl_q_share",
        "il_good_large",
    ),
    "Fig. 5": ("jsal_degrades_cmu",),
    "Fig. 7": ("dependence_at_doorways", "dependence_lower_tr"),
}

#: The maps each table is about: a claim that spans both tables (``IDL outperforms IL``) is
#: judged, for one table, on that table's maps only
#: (:func:`coordlearn.paper.claims.check_on_maps`).
ARTEFACT_MAPS: dict[str, tuple[str, ...]] = {
    "Table II": SMALL_DOMAINS,
    "Table III": LARGE_DOMAINS,
}


def _verdict(held: int, total: int) -> str:
    if held == total:
        return "reproduced"
    return "partly" if held else "not reproduced"


def claim_verdicts(
    claims: pd.DataFrame, reading: str = "identified", summary: pd.DataFrame | None = None
) -> pd.DataFrame:
    """Per result table and figure of :data:`ARTEFACT_CLAIMS`: how many of its claims hold
    under ``reading`` (``claims``: a :func:`coordlearn.paper.claims.evaluate_claims` table),
    the verdict, and the claims that fail.  With the reading's ``summary``, a claim that spans
    both tables is judged for each table on its own maps (:data:`ARTEFACT_MAPS`)."""
    from coordlearn.paper.claims import SPANNING_CHECKS, Evidence, check_on_maps, get_claim

    by_text = claims.set_index("claim")
    rows = []
    for artefact, keys in ARTEFACT_CLAIMS.items():
        held: list[str] = []
        failed: list[str] = []
        for key in keys:
            text = get_claim(key).text
            maps = ARTEFACT_MAPS.get(artefact)
            if summary is not None and maps is not None and key in SPANNING_CHECKS:
                ok, _ = check_on_maps(key, Evidence(summary, pd.DataFrame(), reading), maps)
                text = f"{text} (on {', '.join(maps)})"
            else:
                ok = by_text.loc[text, reading] == "holds"
            (held if ok else failed).append(text)
        rows.append(
            {
                "artefact": artefact,
                "claims holding": len(held),
                "claims": len(keys),
                "verdict": _verdict(len(held), len(keys)),
                "holding": "; ".join(held) or "none",
                "failing": "; ".join(failed) or "none",
            }
        )
    return pd.DataFrame(rows)


def _claims_why(verdicts: pd.DataFrame, artefact: str) -> tuple[str, str]:
    """The verdict and its reason: how many claims hold, and which (the failing ones are the
    others, listed claim by claim in chapter 8's Table 8.J)."""
    row = verdicts.set_index("artefact").loc[artefact]
    why = f"{row['claims holding']} of {row['claims']} claims hold"
    if row["holding"] != "none" and row["failing"] != "none":
        why += f" ({row['holding']})"
    return str(row["verdict"]), why


def farthest_reward(summary: pd.DataFrame, domains: tuple[str, ...]) -> str:
    """The row of these maps whose reward lies farthest from the paper's, in the paper's 95%
    half-widths (z, floored as in the identification study), in words."""
    paper = paper_tables()
    rows = paper[paper["domain"].isin(domains)]
    merged = rows.merge(summary, on=["domain", "approach"], suffixes=("_paper", ""))
    unit = np.maximum(merged["reward_ci95_paper"], identify.FLOORS["reward"])
    z = (merged["reward"] - merged["reward_paper"]).abs() / unit
    worst = merged.loc[z.idxmax()]
    return (
        f"farthest: {worst['domain']} {worst['approach']} {worst['reward']:.2f} "
        f"(paper {worst['reward_paper']:.2f})"
    )


def _maps_why(names: tuple[str, ...]) -> str:
    paper = paper_tables()
    differ = []
    for name in names:
        n, n_paper = load_domain(name).n_cells, int(cell_value(paper, name, "IL", "states"))
        if n != n_paper:
            differ.append(f"{name} {n} against {n_paper}")
    same = len(names) - len(differ)
    text = f"from third-party sources; {same} of {len(names)} maps have the paper's N"
    return text + (f" ({', '.join(differ)})" if differ else "")


def idl_ahead_early(reading: str, episode: int = 500) -> list[str]:
    """The small maps on which IDL's learning curve (``curves.csv``) is above JSAL's at
    ``episode``: the paper's "IDL converges more quickly than JSAL at the beginning"."""
    from coordlearn.paper.figures import load_curves

    curves = load_curves(reading)
    at = curves[curves["episode"] == episode].set_index(["domain", "approach"])["reward"]
    return [d for d in SMALL_DOMAINS if at[(d, "IDL")] > at[(d, "JSAL")]]


def _fig5_why(by_claim: pd.DataFrame, reading: str) -> tuple[str, str]:
    """Fig. 5's three statements: IDL ahead of JSAL at episode 500 on HG, TTG and TR (a-c),
    IDL then near JSAL (the claim idl_near_jsal), JSAL degrading in CMU (d)."""
    ahead = idl_ahead_early(reading)
    table = by_claim.set_index("artefact")
    near = "IDL comes near JSAL in the small domains" not in table.loc["Table II", "failing"]
    cmu = table.loc["Fig. 5", "failing"] == "none"
    held = int(len(ahead) == len(SMALL_DOMAINS)) + int(near) + int(cmu)
    why = (
        f"IDL above JSAL at episode 500 on {len(ahead)} of {len(SMALL_DOMAINS)} small maps; "
        f"IDL ends near JSAL: {'yes' if near else 'no'}; "
        f"JSAL degrades in CMU: {'yes' if cmu else 'no'}"
    )
    return _verdict(held, 3), why


def fig6_il_collides_most(moves: pd.DataFrame) -> bool:
    """The paper's point of Fig. 6 (a): under IL both robots enter the doorway at once, so IL
    collides near the doorway more than any other approach (``moves``: the table of
    :func:`coordlearn.paper.figures.fig6`)."""
    near = moves[moves["robot"] == "both"].groupby("approach")["per 100 episodes"].sum()
    return bool(near.idxmax() == "IL")


def verdicts(
    claims: pd.DataFrame,
    summary: pd.DataFrame,
    fig6_moves: pd.DataFrame,
    reading: str = "identified",
) -> pd.DataFrame:
    """One verdict per figure and table of the paper under ``reading``: reproduced, partly,
    not reproduced, or (for the inputs) reconstructed, with the reason, computed from the
    claims (``claims``: :func:`coordlearn.paper.claims.evaluate_claims`), the reading's
    ``summary`` and the Fig. 6 table of :func:`coordlearn.paper.figures.fig6`."""
    by_claim = claim_verdicts(claims, reading, summary)
    base, new = ("IL", "JSAL"), ("CL1", "CL2", "IDL")

    def fit_text(domains: tuple[str, ...]) -> str:
        k = 3 * len(domains)
        return (
            f"within z ≤ 2: {fits(summary, domains, base)} of {2 * k} baseline values, "
            f"{fits(summary, domains, new)} of {3 * k} of CL and IDL"
        )

    rows = [("Fig. 1", "reconstructed", "not public; rebuilt from the textbook example")]
    rows.append(("Table I", "reproduced", "the defaults of Parameters are its values"))
    rows.append(("Fig. 2", "reconstructed", _maps_why(SMALL_DOMAINS)))
    rows.append(("Fig. 3", "redrawn", "an illustration; drawn from one learned IDL run"))
    rows.append(("Fig. 4", "reconstructed", _maps_why(LARGE_DOMAINS)))
    for table, domains in ARTEFACT_MAPS.items():
        verdict, why = _claims_why(by_claim, table)
        far = farthest_reward(summary, domains)
        rows.append((table, verdict, f"{why}; {fit_text(domains)}; {far}"))
    verdict, why = _fig5_why(by_claim, reading)
    rows.append(("Fig. 5", verdict, why))
    il_most = fig6_il_collides_most(fig6_moves)
    detours = claims.set_index("claim").loc[
        "IL takes the shortest paths, JSAL the longest detours, IDL in between", reading
    ]
    held = int(il_most) + int(detours == "holds")
    rows.append(
        (
            "Fig. 6",
            _verdict(held, 2),
            f"IL collides most near the doorway: {'yes' if il_most else 'no'}; "
            f"the detours of IDL and JSAL (Step order): {'yes' if detours == 'holds' else 'no'}",
        )
    )
    verdict, why = _claims_why(by_claim, "Fig. 7")
    rows.append(("Fig. 7", verdict, why))
    return pd.DataFrame(rows, columns=["paper's", "verdict", "why"])


def glue_all(**values: object) -> None:
    """Glue values for a chapter's prose (myst-nb's ``glue``, not displayed): numbers as
    plain floats or ints (``{glue:text}`name:.2f```), booleans as yes/no and strings as
    Markdown (``{glue:md}`name```)."""
    from IPython.display import Markdown
    from myst_nb import glue  # type: ignore[import-untyped]

    for name, v in values.items():
        shown: object
        if isinstance(v, (bool, np.bool_)):
            shown = Markdown("yes" if v else "no")
        elif isinstance(v, str):
            shown = Markdown(v)
        elif isinstance(v, (int, np.integer)):
            shown = int(v)
        else:
            shown = float(v)  # type: ignore[arg-type]
        glue(name, shown, display=False)
