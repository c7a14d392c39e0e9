"""What the chapter "More than two robots, and what the paper left open" computes and draws
from the results of :mod:`coordlearn.experiment.future_work` (everything beyond the paper).

* :func:`load`: a part's result files;
* :func:`conjecture`: Section IV's conjecture, cell by cell: IDL-pairwise's reward,
  collisions and Q values against IDL-pooled's, each difference with its 95% interval
  (Welch's, from the 25 runs of each);
* :func:`delayed_table`, :func:`delayed_claims`: the delayed update of xi against the
  paper's joint-state counts and Section V's claims;
* :func:`placements_figure`, :func:`teams_figure`, :func:`delayed_figure`, :func:`cq_figure`:
  the chapter's plots, each beside a table of its numbers in the chapter.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from coordlearn.env.domains import DOMAIN_NAMES, Domain
from coordlearn.env.nrobots import STANDARD_PLACEMENTS, STANDARD_ROBOTS, cell_of
from coordlearn.experiment.future_work import folder, rebuild_command
from coordlearn.experiment.manifest import ManifestError, verify
from coordlearn.experiment.readings import Reading
from coordlearn.experiment.reporting import paper_tables
from coordlearn.experiment.teams import fits, team_reading
from coordlearn.learners.idl import vision_distances
from coordlearn.learners.idl_pooled import pooled_keys
from coordlearn.paper import plotting
from coordlearn.paper.claims import CLAIMS, Evidence

#: The team approaches in the chapter's order, with their colours.
TEAM_ORDER = ("IL", "JSAL", "IDL-PAIRWISE", "IDL-POOLED")
TEAM_COLORS = {
    "IL": "#7f7f7f",
    "JSAL": "#9467bd",
    "IDL-PAIRWISE": "#17becf",
    "IDL-POOLED": "#bcbd22",
}
#: Colours of up to four robots in the placement figure.
ROBOT_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e")


def load(part: str, root: Path | None = None) -> dict[str, pd.DataFrame]:
    """``summary``, ``runs``, ``curves`` and ``degrees`` of a part's result folder, its
    files checked against its manifest first (ManifestError naming a changed file and the
    command that writes the part again; a folder without one is refused the same way)."""
    where = folder(part, root)
    if not verify(where, rebuild=rebuild_command(part)):
        raise ManifestError(
            f"{where} has no manifest of its files; write it with {rebuild_command(part)}"
        )
    out = {}
    for key, name in (
        ("summary", "summary.csv"),
        ("runs", "runs.csv"),
        ("curves", "curves.csv"),
        ("degrees", "independent_degrees.csv"),
    ):
        path = where / name
        out[key] = (
            pd.read_csv(path) if path.exists() and path.stat().st_size > 1 else pd.DataFrame()
        )
    return out


def welch(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """The difference of the means of ``a`` and ``b`` and the half-width of its 95% interval
    (Welch's t interval; NaN values are dropped)."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if a.size < 2 or b.size < 2:
        return math.nan, math.nan
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    diff = float(a.mean() - b.mean())
    if va + vb == 0:
        return diff, 0.0
    dof = (va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))
    return diff, float(stats.t.ppf(0.975, dof) * math.sqrt(va + vb))


def _verdict(diff: float, half: float, better: str, worse: str) -> str:
    if not math.isfinite(diff):
        return "–"
    if diff - half > 0:
        return better
    if diff + half < 0:
        return worse
    return "no difference"


def conjecture(runs: pd.DataFrame, robots: Sequence[int] = (3, 4)) -> pd.DataFrame:
    """Per (robots, map): IDL-pairwise minus IDL-pooled in reward, collision fraction and Q
    values, each with its 95% half-width, and the verdicts "pairwise better" (reward higher,
    interval above 0) and "pooled cheaper" (fewer Q values, interval above 0)."""
    rows = []
    for n in robots:
        for d in dict.fromkeys(runs["domain"]):
            one = runs[(runs["robots"] == n) & (runs["domain"] == d)]
            pw = one[one["approach"] == "IDL-PAIRWISE"]
            po = one[one["approach"] == "IDL-POOLED"]
            if pw.empty or po.empty:
                continue
            r, rh = welch(pw["reward"], po["reward"])
            c, ch = welch(pw["collision_fraction"], po["collision_fraction"])
            q, qh = welch(pw["q_values"], po["q_values"])
            rows.append(
                {
                    "robots": n,
                    "domain": d,
                    "reward pairwise": float(pw["reward"].mean()),
                    "reward pooled": float(po["reward"].mean()),
                    "reward difference": r,
                    "reward ±": rh,
                    "collision difference": c,
                    "collision ±": ch,
                    "Q pairwise": float(pw["q_values"].mean()),
                    "Q pooled": float(po["q_values"].mean()),
                    "Q difference": q,
                    "Q ±": qh,
                    "performance": _verdict(r, rh, "pairwise better", "pooled better"),
                    "cost": _verdict(q, qh, "pooled cheaper", "pairwise cheaper"),
                }
            )
    return pd.DataFrame(rows)


def paper_joint_states() -> pd.Series:
    """Per map, the joint states of the paper's IDL (States - N of Tables II and III)."""
    paper = paper_tables().set_index(["domain", "approach"])
    return pd.Series(
        {d: paper.loc[(d, "IDL"), "states"] - paper.loc[(d, "IL"), "states"] for d in DOMAIN_NAMES}
    )


def delayed_table(summary: pd.DataFrame) -> pd.DataFrame:
    """Per map and K: IDL's joint states (and as a multiple of the paper's), reward with its
    interval, collision fraction and the share of actions taken from Q_c."""
    paper = paper_joint_states()
    out = summary[
        [
            "xi_window",
            "domain",
            "joint_states",
            "reward",
            "reward_ci95",
            "collision_fraction",
            "coordinated_fraction",
        ]
    ].copy()
    out["x paper"] = out["joint_states"] / out["domain"].map(paper)
    return out.rename(columns={"xi_window": "K"})


def plus_minus(mean: float, half: float, digits: int = 2) -> str:
    """``mean ± half`` with ``digits`` decimals, or – where there is no mean."""
    if mean is None or pd.isna(mean):
        return "–"
    return f"{mean:.{digits}f} ± {half:.{digits}f}"


def placements_table(reading: Reading) -> pd.DataFrame:
    """Table 11.A: per map of :data:`~coordlearn.env.nrobots.STANDARD_PLACEMENTS` and robot
    count, every robot's start and goal (row, col) as ``reading`` places them, and each
    robot's shortest path in moves."""
    rows = []
    for name in STANDARD_PLACEMENTS:
        for n in STANDARD_ROBOTS:
            dom = team_reading(reading, n).domain(name)
            pairs = list(zip(dom.starts, dom.goals))
            rows.append(
                {
                    "map": name,
                    "robots": n,
                    "starts": "  ".join(
                        f"{k + 1}: {cell_of(dom, s)}" for k, (s, _) in enumerate(pairs)
                    ),
                    "goals": "  ".join(
                        f"{k + 1}: {cell_of(dom, g)}" for k, (_, g) in enumerate(pairs)
                    ),
                    "shortest paths": ", ".join(
                        str(int(dom.distances_from(s)[g])) for s, g in pairs
                    ),
                }
            )
    return pd.DataFrame(rows)


def sizes_table(
    reading: Reading, maps: Sequence[str], robots: Sequence[int], budget: float
) -> pd.DataFrame:
    """Table 11.B: per map and robot count, N, JSAL's Q values (and whether one run fits in
    ``budget`` bytes by the registry's hint), and the joint states that IDL-pairwise and
    IDL-pooled could add at most per robot (pooled: the cells times the masks of seen cells
    with at least one robot, :func:`~coordlearn.learners.idl_pooled.pooled_keys`)."""

    rows = []
    for name in maps:
        for n in robots:
            dom = team_reading(reading, n).domain(name)
            cells = dom.n_cells
            masks = pooled_keys(dom, vision_distances(dom, "euclidean"), 2.0, n)[2]
            rows.append(
                {
                    "map": name,
                    "robots": n,
                    "N": cells,
                    "JSAL Q values": float(cells) ** n * 4**n,
                    # the experiment's own rule (experiment.teams.fits), not a copy of it
                    "JSAL runs": "yes" if fits(name, "JSAL", n, budget) else "no",
                    "pairwise at most": (n - 1) * cells * cells,
                    "pooled at most": cells * (masks - 1),
                }
            )
    return pd.DataFrame(rows)


def teams_table(summary: pd.DataFrame) -> pd.DataFrame:
    """Table 11.C: the team part's rows as Tables II and III show them (Reward, Collision and
    Step with their 95% half-widths, Q values per robot; – where JSAL did not run)."""
    return pd.DataFrame(
        {
            "n": summary["robots"],
            "map": summary["domain"],
            "approach": summary["approach"],
            "reward": [plus_minus(m, h) for m, h in zip(summary["reward"], summary["reward_ci95"])],
            "collision": [
                plus_minus(m, h, 3)
                for m, h in zip(summary["collision_fraction"], summary["collision_ci95"])
            ],
            "steps": [plus_minus(m, h, 1) for m, h in zip(summary["steps"], summary["steps_ci95"])],
            "Q values": summary["q_values"],
        }
    )


def conjecture_table(conj: pd.DataFrame) -> pd.DataFrame:
    """Table 11.D: :func:`conjecture`'s differences (pairwise minus pooled) with their 95%
    half-widths, and the two verdicts."""
    return pd.DataFrame(
        {
            "n": conj["robots"],
            "map": conj["domain"],
            "reward: pairwise - pooled": [
                plus_minus(m, h) for m, h in zip(conj["reward difference"], conj["reward ±"])
            ],
            "performance": conj["performance"],
            "Q values: pairwise - pooled": [
                plus_minus(m, h, 0) for m, h in zip(conj["Q difference"], conj["Q ±"])
            ],
            "cost": conj["cost"],
        }
    )


def delayed_display(table: pd.DataFrame) -> pd.DataFrame:
    """Table 11.E: :func:`delayed_table` as the chapter shows it."""
    return pd.DataFrame(
        {
            "K": table["K"],
            "map": table["domain"],
            "joint states": table["joint_states"].map("{:.1f}".format),
            "x paper": table["x paper"].map("{:.1f}".format),
            "reward": [plus_minus(m, h) for m, h in zip(table["reward"], table["reward_ci95"])],
            "collision": table["collision_fraction"].map("{:.3f}".format),
            "from Q_c": table["coordinated_fraction"].map("{:.3f}".format),
        }
    )


def cq_table(
    summary: pd.DataFrame, approaches: Sequence[str] = ("IL", "IDL", "CQ", "JSAL")
) -> pd.DataFrame:
    """Table 11.G: the ``cq`` part's rows of ``approaches``, CQ labelled as a reference."""
    rows = summary[summary["approach"].isin(approaches)]
    return pd.DataFrame(
        {
            "map": rows["domain"],
            "approach": rows["approach"].replace({"CQ": "CQ (reference)"}),
            "reward": [plus_minus(m, h) for m, h in zip(rows["reward"], rows["reward_ci95"])],
            "collision": [
                plus_minus(m, h, 3)
                for m, h in zip(rows["collision_fraction"], rows["collision_ci95"])
            ],
            "steps": [plus_minus(m, h, 1) for m, h in zip(rows["steps"], rows["steps_ci95"])],
            "Q values": rows["q_values"],
        }
    )


def delayed_claims(
    cq_summary: pd.DataFrame,
    delayed_summary: pd.DataFrame,
    degrees: pd.DataFrame,
    reading: Reading,
) -> pd.DataFrame:
    """Section V's claims (:data:`coordlearn.paper.claims.CLAIMS`) on the ``cq`` part's table
    of the paper's approaches, with IDL's rows (and degrees) those of each K: one row per
    claim, its verdict on the paper's tables (``paper``) and under each K (``K=1``, ...),
    with the numbers behind each verdict (``K=1_numbers``, ...).  ``reading`` is the one the
    runs used (its robot cells place the conflict cells of Fig. 7's claims)."""
    base = cq_summary[cq_summary["approach"] != "IDL"]
    paper = Evidence(paper_tables(), pd.DataFrame(), "paper")
    evidence = {}
    for k in sorted(delayed_summary["xi_window"].unique()):
        idl = delayed_summary[delayed_summary["xi_window"] == k].drop(columns=["xi_window"])
        deg = (
            degrees[degrees["xi_window"] == k].drop(columns=["xi_window"])
            if not degrees.empty
            else pd.DataFrame()
        )
        name = f"K={k}"
        evidence[name] = Evidence(
            pd.concat([base, idl], ignore_index=True), deg, name, setting=reading
        )
    rows = []
    for claim in CLAIMS:
        row: dict[str, object] = {"claim": claim.text, "criterion": claim.criterion}
        if claim.needs_degrees:
            row["paper"] = "(figure, not public)"
        else:
            row["paper"] = "holds" if claim.check(paper)[0] else "fails"
        for name, e in evidence.items():
            ok, why = claim.check(e)
            row[name] = "holds" if ok else "fails"
            row[f"{name}_numbers"] = why
        rows.append(row)
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------- figures


def shortest_path(domain: Domain, start: int, goal: int) -> list[int]:
    """One shortest path of cells from ``start`` to ``goal`` (the first action in N, E, S, W
    order that brings the robot closer, at every cell)."""
    dist = domain.distances_from(goal)
    path = [int(start)]
    while path[-1] != goal:
        here = path[-1]
        path.append(int(next(c for c in domain.moves[here] if dist[c] == dist[here] - 1)))
    return path


def placements_figure(domains: Sequence[Domain]):
    """Every team domain: its map, each robot's start (its number) and a shortest path to
    its goal (an arrow in its colour)."""
    cols = 3
    rows = math.ceil(len(domains) / cols)
    fig, axes = plotting.new_figure(9.0, 2.9 * rows, rows, cols)
    for ax, dom in zip(axes.ravel(), domains):
        n = len(dom.starts)
        paths = [shortest_path(dom, s, g) for s, g in zip(dom.starts, dom.goals)]
        plotting.draw_domain(
            ax,
            dom,
            paths=paths,
            path_colors=ROBOT_COLORS[:n],
            show_robots=False,
            title=f"{dom.name}, {n} robots",
        )
        for k, s in enumerate(dom.starts):
            r, c = dom.coords[s]
            ax.text(
                c + 0.5,
                r + 0.5,
                str(k + 1),
                ha="center",
                va="center",
                color=ROBOT_COLORS[k],
                fontweight="bold",
                zorder=9,
            )
    for ax in axes.ravel()[len(domains) :]:
        ax.set_axis_off()
    return fig


def teams_figure(summary: pd.DataFrame, measure: str = "reward", log: bool = False):
    """Per map: ``measure`` (with its 95% interval where there is one) against the number of
    robots, one line per approach."""
    ran = summary[summary["status"] == "ran"]
    maps = list(dict.fromkeys(summary["domain"]))
    fig, axes = plotting.new_figure(9.0, 4.6, 2, 3)
    ci = {"reward": "reward_ci95", "collision_fraction": "collision_ci95"}.get(measure)
    for ax, d in zip(axes.ravel(), maps):
        for a in TEAM_ORDER:
            one = ran[(ran["domain"] == d) & (ran["approach"] == a)].sort_values("robots")
            if one.empty:
                continue
            err = one[ci] if ci else None
            ax.errorbar(
                one["robots"],
                one[measure],
                yerr=err,
                color=TEAM_COLORS[a],
                marker="o",
                capsize=3,
                label=a,
            )
        ax.set(title=d, xticks=[2, 3, 4], xlabel="robots")
        if log:
            ax.set_yscale("log")
    axes[0, 0].legend(fontsize=7)
    return fig


def delayed_figure(table: pd.DataFrame):
    """Per map: IDL's joint states (left, log scale, the paper's count dashed) and reward
    (right) against K."""
    fig, axes = plotting.new_figure(9.0, 3.2, 1, 2)
    paper = paper_joint_states()
    colors = dict(zip(DOMAIN_NAMES, plotting_palette(len(DOMAIN_NAMES))))
    for d in DOMAIN_NAMES:
        one = table[table["domain"] == d].sort_values("K")
        if one.empty:
            continue
        axes[0, 0].plot(one["K"], one["joint_states"], marker="o", color=colors[d], label=d)
        axes[0, 0].axhline(paper[d], color=colors[d], linestyle=":", linewidth=0.8)
        axes[0, 1].plot(one["K"], one["reward"], marker="o", color=colors[d], label=d)
    axes[0, 0].set(xscale="log", yscale="log", xlabel="K (episodes)", ylabel="joint states")
    axes[0, 1].set(xscale="log", xlabel="K (episodes)", ylabel="reward")
    axes[0, 1].legend(fontsize=7, ncol=3)
    return fig


def plotting_palette(n: int) -> list[str]:
    """``n`` distinct colours (matplotlib's tab10)."""
    import matplotlib

    cmap = matplotlib.colormaps["tab10"]
    return [matplotlib.colors.to_hex(cmap(i % 10)) for i in range(n)]


def cq_figure(summary: pd.DataFrame, approaches: Sequence[str] = ("IL", "IDL", "CQ", "JSAL")):
    """Per map: the reward (95% interval) and the Q values (log scale) of each approach."""
    fig, axes = plotting.new_figure(9.0, 3.4, 1, 2)
    colors = {
        "IL": "#7f7f7f",
        "IDL": "#2ca02c",
        "CQ": "#8c564b",
        "JSAL": "#9467bd",
        "CL1": "#ff7f0e",
        "CL2": "#d62728",
    }
    x = np.arange(len(DOMAIN_NAMES))
    width = 0.8 / len(approaches)
    for k, a in enumerate(approaches):
        one = summary[summary["approach"] == a].set_index("domain").reindex(DOMAIN_NAMES)
        axes[0, 0].bar(
            x + k * width,
            one["reward"],
            width,
            yerr=one["reward_ci95"],
            color=colors.get(a),
            label=a,
            capsize=2,
        )
        axes[0, 1].bar(x + k * width, one["q_values"], width, color=colors.get(a), label=a)
    for ax in axes[0]:
        ax.set_xticks(x + 0.4 - width / 2, DOMAIN_NAMES, rotation=45)
    axes[0, 0].set(ylabel="reward")
    axes[0, 1].set(ylabel="Q values", yscale="log")
    axes[0, 0].legend(fontsize=7)
    return fig


__all__ = [
    "conjecture",
    "cq_figure",
    "delayed_claims",
    "delayed_figure",
    "delayed_table",
    "load",
    "paper_joint_states",
    "placements_figure",
    "shortest_path",
    "teams_figure",
    "welch",
]
