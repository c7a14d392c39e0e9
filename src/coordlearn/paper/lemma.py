"""Lemma 1 of the paper (Section III-B): the independent degree xi, checked numerically.

Write the Bellman equation of agent k's value function, split by Definition 1, as in (6):

    Q_k(s, a) = nu A + mu B + (1 - nu) C + (1 - mu) D,

with A = R^k (local reward), B = gamma sum P^k max Q_k (local transition part), C = R^I and
D = gamma sum P^I max Q_k (interaction parts), nu / mu the reward / transition-independent
degrees.  Lemma 1 claims one xi in [min(mu, nu), max(mu, nu)] with, as in (8),

    nu A + mu B + (1 - nu) C + (1 - mu) D = xi (A + B) + (1 - xi) (C + D),

provided (A - C)(B - D) >= 0.  Subtracting C + D from both sides turns (8) into the linear
equation xi (A - C + B - D) = nu (A - C) + mu (B - D), whose solution is

    xi = ((A - C) nu + (B - D) mu) / (A - C + B - D),

a weighted average of nu and mu with weights (A - C) / d and (B - D) / d, d = A - C + B - D.
Both weights are non-negative exactly when (A - C)(B - D) >= 0, which is why xi lies between
nu and mu under the assumption and can leave that interval (even [0, 1]) without it.

This module draws random instances, computes xi and checks both claims; it also builds the
instances where the assumption fails.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd


@dataclass(frozen=True)
class Instance:
    """One instance of the quantities of equation (6): A, B, C, D and the degrees mu, nu."""

    A: float
    B: float
    C: float
    D: float
    mu: float
    nu: float

    @property
    def product(self) -> float:
        """(A - C)(B - D), non-negative under the lemma's assumption."""
        return (self.A - self.C) * (self.B - self.D)

    @property
    def denominator(self) -> float:
        """d = A - C + B - D, the coefficient of xi in the linear form of (8)."""
        return (self.A - self.C) + (self.B - self.D)

    def q_value(self) -> float:
        """The left side of (8): nu A + mu B + (1 - nu) C + (1 - mu) D, i.e. Q_k(s, a) of (6)."""
        return self.nu * self.A + self.mu * self.B + (1 - self.nu) * self.C + (1 - self.mu) * self.D

    def decomposed(self, xi: float) -> float:
        """The right side of (8): xi (A + B) + (1 - xi)(C + D), i.e. (10) with Q^k = A + B and
        Q^I = C + D."""
        return xi * (self.A + self.B) + (1 - xi) * (self.C + self.D)


def independent_degree(inst: Instance) -> float:
    """xi = ((A - C) nu + (B - D) mu) / (A - C + B - D), or NaN when the denominator is 0.

    A zero denominator has two cases: A = C and B = D, where every xi satisfies (8) (xi is not
    unique), and A - C = D - B != 0, where (8) reads 0 = (nu - mu)(A - C) and no xi exists
    unless nu = mu.
    """
    d = inst.denominator
    if d == 0.0:
        return float("nan")
    return ((inst.A - inst.C) * inst.nu + (inst.B - inst.D) * inst.mu) / d


def solutions(inst: Instance) -> str:
    """How many xi solve (8): ``"one"``, ``"none"`` or ``"every"`` (see the module docstring)."""
    if inst.denominator != 0.0:
        return "one"
    if inst.A == inst.C and inst.B == inst.D or inst.mu == inst.nu:
        return "every"
    return "none"


def interval_solutions(inst: Instance, tol: float = 1e-9) -> str:
    """How many xi of [min(mu, nu), max(mu, nu)] solve (8), the question of Definition 2.

    ``"one"`` when (8) has one solution and it lies in the interval; ``"none"`` when it has
    no solution or its one solution lies outside; ``"all"`` when every number solves (8)
    (A = C and B = D, or mu = nu with d = 0), so that every xi of the interval does: a
    degree then exists but is not unique (unless mu = nu, when the interval is one point).
    """
    kind = solutions(inst)
    if kind == "every":
        return "all"
    if kind == "none":
        return "none"
    lo, hi = min(inst.mu, inst.nu), max(inst.mu, inst.nu)
    return "one" if lo - tol <= independent_degree(inst) <= hi + tol else "none"


def random_instance(
    rng: np.random.Generator, *, assumption: bool = True, scale: float = 20.0
) -> Instance:
    """A random instance, with (A - C)(B - D) >= 0 when ``assumption`` and < 0 otherwise.

    C and D are uniform in [-scale, scale]; the gaps A - C and B - D have magnitudes uniform in
    [0, scale] and signs chosen to satisfy (or violate) the assumption; mu and nu are uniform in
    [0, 1].  About one instance in ten under the assumption has one gap exactly 0 (A = C or
    B = D), an edge case the lemma covers.
    """
    C, D = rng.uniform(-scale, scale, size=2)
    g1, g2 = rng.uniform(0.0, scale, size=2)
    sign = rng.choice([-1.0, 1.0])
    if assumption:
        edge = rng.random()
        if edge < 0.05:
            g1 = 0.0
        elif edge < 0.10:
            g2 = 0.0
        gaps = (sign * g1, sign * g2)
    else:
        g1, g2 = max(g1, 1e-3), max(g2, 1e-3)  # strictly opposite signs
        gaps = (sign * g1, -sign * g2)
    mu, nu = rng.uniform(0.0, 1.0, size=2)
    return Instance(
        A=float(C + gaps[0]),
        B=float(D + gaps[1]),
        C=float(C),
        D=float(D),
        mu=float(mu),
        nu=float(nu),
    )


def check_instance(inst: Instance, tol: float = 1e-9) -> dict[str, float | bool]:
    """xi and the two claims of Lemma 1 for one instance.

    Returns a dict with ``xi``, ``position`` ((xi - min) / (max - min) of the degrees: 0 at the
    smaller, 1 at the larger, NaN when mu = nu), ``in_interval`` (xi in [min(mu, nu),
    max(mu, nu)] up to ``tol``), ``residual`` (|left side - right side| of (8)) and
    ``identity`` (residual within ``tol`` relative to the size of the terms).
    """
    xi = independent_degree(inst)
    lo, hi = min(inst.mu, inst.nu), max(inst.mu, inst.nu)
    size = max(1.0, abs(inst.A), abs(inst.B), abs(inst.C), abs(inst.D))
    if np.isnan(xi):
        return {
            "xi": xi,
            "position": float("nan"),
            "in_interval": False,
            "residual": float("nan"),
            "identity": False,
        }
    residual = abs(inst.q_value() - inst.decomposed(xi))
    position = (xi - lo) / (hi - lo) if hi > lo else float("nan")
    return {
        "xi": xi,
        "position": position,
        "in_interval": bool(lo - tol <= xi <= hi + tol),
        "residual": residual,
        "identity": bool(residual <= tol * size),
    }


def check_many(n: int, seed: int = 0, *, assumption: bool = True) -> pd.DataFrame:
    """``n`` random instances (see :func:`random_instance`), one row each, with the checks."""
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(n):
        inst = random_instance(rng, assumption=assumption)
        rows.append(
            {
                "A": inst.A,
                "B": inst.B,
                "C": inst.C,
                "D": inst.D,
                "mu": inst.mu,
                "nu": inst.nu,
                "product": inst.product,
                **check_instance(inst),
            }
        )
    return pd.DataFrame(rows)


def summarise_checks(frame: pd.DataFrame) -> dict[str, float | int]:
    """Counts of a :func:`check_many` frame: instances, xi in the interval, (8) holding."""
    return {
        "instances": int(len(frame)),
        "ξ in [min, max]": int(frame["in_interval"].sum()),
        "(8) holds": int(frame["identity"].sum()),
        "max residual of (8)": float(frame["residual"].max()),
        "min ξ": float(frame["xi"].min()),
        "max ξ": float(frame["xi"].max()),
    }


#: The instance where the assumption fails: the local reward favours the agent's own part
#: (A - C = 1 > 0) but the local transition part is worse (B - D = -2 < 0).
COUNTEREXAMPLE = Instance(A=1.0, B=0.0, C=0.0, D=2.0, mu=0.8, nu=0.2)
#: The assumption fails with A - C + B - D = 0 and mu != nu: no xi satisfies (8).
NO_SOLUTION = Instance(A=1.0, B=0.0, C=0.0, D=1.0, mu=0.8, nu=0.2)
#: The assumption holds but A = C and B = D: every xi satisfies (8), so xi is not unique.
DEGENERATE = Instance(A=3.0, B=5.0, C=3.0, D=5.0, mu=0.8, nu=0.2)


def xi_of_weight(w: np.ndarray, mu: float, nu: float) -> np.ndarray:
    """xi as a function of the weight w = (A - C) / d of nu: xi = w nu + (1 - w) mu.

    The assumption (A - C)(B - D) >= 0 (with d != 0) is exactly 0 <= w <= 1.
    """
    w = np.asarray(w, dtype=float)
    return w * nu + (1.0 - w) * mu
