"""The mutation check: a hand list of meaningful changes to the learners' updates and to the
claims, each applied alone to a temporary copy of the repository; the tests that guard that
code must fail on every one (issue 21).

    .venv/bin/python scripts/mutation_check.py            # the whole list (make mutation)
    .venv/bin/python scripts/mutation_check.py idl-       # the changes whose name starts so
    .venv/bin/python scripts/mutation_check.py --list     # what the list holds
    .venv/bin/python scripts/mutation_check.py --jit      # compiled, as the runs are (slow)

A change is a (file, exact text, replacement) triple; the text must occur exactly once in the
file, so a change that no longer applies (the code moved on) is reported and fails the check
instead of silently testing nothing.  The unchanged copy must pass each selection of tests
first (otherwise a "killed" change would mean nothing).

Speed: by default Numba's compiler is switched off (``NUMBA_DISABLE_JIT=1``), so the compiled
loops run as the Python they are written in, with the same numbers (the same seeds give
bit-identical logs, as ``tests/test_mutation_check.py`` checks) and without compiling every
mutated loop again (30 to 60 s each on this machine).  The third-party libraries are imported
once; each change runs in a forked child that imports the copy's ``coordlearn`` afresh.
``--jit`` runs each change in a fresh interpreter with an empty Numba cache instead.
"""

from __future__ import annotations

import argparse
import importlib
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: What a copy of the repository needs to run the tests: the package, the tests, their
#: configuration (the committed results are read where they are, through $COORDLEARN_DATA).
COPIED = ("src", "tests", "pyproject.toml")

# The tests each kind of change is checked by (pytest arguments; -x stops at the first
# failure, which is all a kill needs).
ORACLE = "tests/test_oracle_learners.py"
IL_TESTS = (ORACLE, "-k", "il_matches and (identified-HG or lambda-identified-ISR or mixed-HG)")
JSAL_TESTS = (
    "tests/test_hand_worked.py",
    "tests/test_learner_helpers.py",
    ORACLE,
    "-k",
    "jsal and (identified-HG or literal-TR or fixed-HG or lambda-HG or mixed-HG) or hand",
)
CL_TESTS = (
    "tests/test_learner_helpers.py",
    ORACLE,
    "-k",
    "cl_matches and (identified-HG-1 or mixed-TR-1 or cover-TR-1 or optimistic-bootstrap-HG-1"
    " or no-scan-check-TR-1 or seen-outside-optimistic-HG-1) or optimistic_estimate",
)
IDL_TESTS = (
    "tests/test_hand_worked.py",
    "tests/test_learner_helpers.py",
    ORACLE,
    "-k",
    "idl and (identified-HG or mixed-TR or copy-HG or normalise-episode-HG or never-reset-TR)"
    " or hand or corridor or collision or conflict or diffusion or normalise or adjust",
)
SHARE_TESTS = (
    "tests/test_claims_thresholds.py",
    "-k",
    "robust or conclusion or margin or specification",
)


def claim_tests(keys: str) -> tuple[str, ...]:
    """The boundary cases of the claims named in ``keys`` (a ``-k`` expression), and the
    check of every threshold against the paper's words (the boundary cases follow whatever
    threshold the code holds, so a changed threshold passes them alone)."""
    return ("tests/test_claims_thresholds.py", "-k", f"({keys}) or papers_rule")


@dataclass(frozen=True)
class Mutation:
    name: str
    file: str  # relative to the repository
    old: str
    new: str
    why: str
    tests: tuple[str, ...]


MUTATIONS: tuple[Mutation, ...] = (
    # ---------------------------------------------------------------- IL and Q(lambda)
    Mutation(
        "il-bootstrap-own-cell",
        "src/coordlearn/learners/il.py",
        "nmax = row_max(q[0, b]) if b >= 0 else 0.0",
        "nmax = row_max(q[0, p0]) if b >= 0 else 0.0",
        "robot 1 bootstraps from the cell it left, not the one it moved into",
        IL_TESTS,
    ),
    Mutation(
        "il-no-watkins-cut",
        "src/coordlearn/learners/il.py",
        "traces.clear(e, buf, nbuf, 0)  # Watkins: exploration cuts traces",
        "pass",
        "an exploratory action no longer cuts robot 1's traces",
        IL_TESTS,
    ),
    Mutation(
        "step-wall-free",
        "src/coordlearn/env/dynamics.py",
        "return (0.0 if failed else k.wall_reward), False",
        "return 0.0, False",
        "the step forgets the paper's -1 for a wall bump",
        IL_TESTS,
    ),
    Mutation(
        "trace-decay-lambda-only",
        "src/coordlearn/env/config.py",
        "float(params.gamma * params.trace_decay),",
        "float(params.trace_decay),",
        "a wrong discount: the traces decay by lambda instead of gamma * lambda",
        IL_TESTS,
    ),
    Mutation(
        "trace-accumulating",
        "src/coordlearn/learners/traces.py",
        "    e[i, idx] = 1.0",
        "    e[i, idx] += 1.0",
        "accumulating instead of replacing traces",
        IL_TESTS,
    ),
    Mutation(
        "td-target-double-discount",
        "src/coordlearn/learners/rules.py",
        "target += k.gamma * next_max",
        "target += k.gamma * k.gamma * next_max",
        "a wrong discount in the shared one-step target (every learner)",
        IL_TESTS,
    ),
    # ---------------------------------------------------------------- JSAL
    Mutation(
        "jsal-reward-one-robot",
        "src/coordlearn/learners/jsal.py",
        "reward = (r0 if on0 else 0.0) + (r1 if on1 else 0.0)",
        "reward = r0 if on0 else 0.0",
        "the joint learner drops robot 2's reward",
        JSAL_TESTS,
    ),
    Mutation(
        "jsal-explore-three-actions",
        "src/coordlearn/learners/jsal.py",
        "a0 = rng.randint(stream, 4)",
        "a0 = rng.randint(stream, 3)",
        "off by one: robot 1's random action never goes west",
        JSAL_TESTS,
    ),
    Mutation(
        "jsal-stale-row-maximum",
        "src/coordlearn/learners/jsal.py",
        "elif old == vmax[js]:  # the maximum went down: look again",
        "elif False:",
        "the cached row maximum is not recomputed when the maximum goes down",
        JSAL_TESTS,
    ),
    Mutation(
        "jsal-fixed-max-wrong-robot",
        "src/coordlearn/learners/jsal.py",
        "    if next0:\n        return row_max(q_row[0:16:4])",
        "    if next0:\n        return row_max(q_row[0:4])",
        "with robot 2 arrived, the bootstrap maximum ranges over robot 1's part held at 0",
        JSAL_TESTS,
    ),
    # ---------------------------------------------------------------- CL
    Mutation(
        "cl-offline-window-off-by-one",
        "src/coordlearn/learners/cl.py",
        "if collided and ep < n_off:",
        "if collided and ep <= n_off:",
        "off by one: the first on-line episode's collisions are counted too",
        CL_TESTS,
    ),
    Mutation(
        "cl-region-strict",
        "src/coordlearn/learners/cl_regions.py",
        "2 * dist[s, z] <= radius:\n                region[s] = True",
        "2 * dist[s, z] < radius:\n                region[s] = True",
        "a window one step too narrow: the region leaves out the cells at R/2",
        CL_TESTS,
    ),
    Mutation(
        "cl-joint-init-one-robot",
        "src/coordlearn/learners/cl.py",
        "joint[s0, s1, a0 * 4 + a1] = q[0, s0, a0] + q[1, s1, a1]",
        "joint[s0, s1, a0 * 4 + a1] = q[0, s0, a0]",
        "a new joint state starts from robot 1's Q values only",
        CL_TESTS,
    ),
    Mutation(
        "cl-full-joint-value",
        "src/coordlearn/learners/cl.py",
        "nmax = 0.5 * row_max(joint[bcell[0], bcell[1]])",
        "nmax = row_max(joint[bcell[0], bcell[1]])",
        "independent -> coordinated bootstraps from the whole joint value, not half",
        CL_TESTS,
    ),
    Mutation(
        "cl-estimate-own-cell",
        "src/coordlearn/learners/cl.py",
        "        if z == s:\n            continue\n",
        "",
        "the optimistic estimate also reads joint states with both robots in one cell",
        CL_TESTS,
    ),
    Mutation(
        "cl-scan-radius-off-by-one",
        "src/coordlearn/learners/cl.py",
        "return dist[s_i, s_j] >= 0 and dist[s_i, s_j] <= radius",
        "return dist[s_i, s_j] >= 0 and dist[s_i, s_j] < radius",
        "off by one: the partner R grid steps away is not observed",
        CL_TESTS,
    ),
    # ---------------------------------------------------------------- IDL
    Mutation(
        "idl-no-diffusion",
        "src/coordlearn/learners/idl.py",
        "psi[c] += trace[c] * diffusion[conflict, c]",
        "psi[c] += trace[c]",
        "Algorithm 3, line 7 without the diffusion term of eq. (11)",
        IDL_TESTS,
    ),
    Mutation(
        "idl-swapped-line-5",
        "src/coordlearn/learners/idl.py",
        "if xi[i, s] <= tau and active[j]",
        "if xi[i, s] >= tau and active[j]",
        "Algorithm 2, line 5 swapped: coordinate with probability xi instead of 1 - xi",
        IDL_TESTS,
    ),
    Mutation(
        "idl-trace-without-decay",
        "src/coordlearn/learners/idl.py",
        "trace[c] = decay * trace[c] + (1.0 if in_traj[c] else 0.0)",
        "trace[c] = trace[c] + (1.0 if in_traj[c] else 0.0)",
        "eq. (12) without its decay gamma^lambda",
        IDL_TESTS,
    ),
    Mutation(
        "idl-decay-gamma-times-lambda",
        "src/coordlearn/learners/idl.py",
        'decay = gamma**lam if o.decay == "gamma_pow_lambda" else gamma * lam',
        "decay = gamma * lam",
        "a wrong discount: gamma * lambda where the text prints gamma ** lambda",
        IDL_TESTS,
    ),
    Mutation(
        "idl-xi-not-inverted",
        "src/coordlearn/learners/idl.py",
        "xi[c] = 1.0 - psi[c] / top",
        "xi[c] = psi[c] / top",
        "G of eq. (13) the wrong way round: high psi, high independence",
        IDL_TESTS,
    ),
    Mutation(
        "idl-qc-and-qi-both-updated",
        "src/coordlearn/learners/idl.py",
        "                    else:\n                        q[i, pos[i], act[i]] +=",
        "                    if True:\n                        q[i, pos[i], act[i]] +=",
        "lines 15 and 16 both applied, where they are alternatives",
        IDL_TESTS,
    ),
    Mutation(
        "idl-vision-strict",
        "src/coordlearn/learners/idl.py",
        "vision[s, pos[j]] <= radius",
        "vision[s, pos[j]] < radius",
        "off by one: the other robot exactly R away is not in vision",
        IDL_TESTS,
    ),
    Mutation(
        "idl-trajectory-kept",
        "src/coordlearn/learners/idl.py",
        "        if reset_trajectory:\n            in_traj[:, :] = False",
        "        if False:\n            in_traj[:, :] = False",
        "trajectory_list is never emptied, whatever the option says",
        IDL_TESTS,
    ),
    # ---------------------------------------------------------------- the claims
    Mutation(
        "claim-near-strict",
        "src/coordlearn/paper/claims/rewards.py",
        'NEAR = Threshold(1.0, "<=")',
        'NEAR = Threshold(1.0, "<")',
        "|JSAL - IDL| <= 1 made strict",
        claim_tests("idl_near_jsal"),
    ),
    Mutation(
        "claim-q-share-loosened",
        "src/coordlearn/paper/claims/costs.py",
        'Q_SHARE = Threshold(0.05, "<")',
        'Q_SHARE = Threshold(0.06, "<")',
        "a loosened threshold: IDL may keep 6% of JSAL's Q values",
        claim_tests("idl_q_share"),
    ),
    Mutation(
        "claim-cmu-gap",
        "src/coordlearn/paper/claims/rewards.py",
        'CMU_GAP = Threshold(5.0, ">")',
        'CMU_GAP = Threshold(4.0, ">")',
        "JSAL's degradation on CMU needs only 4 below IL",
        claim_tests("jsal_degrades_cmu"),
    ),
    Mutation(
        "claim-il-good-at-least",
        "src/coordlearn/paper/claims/rewards.py",
        'IL_GOOD = Threshold(15.0, ">")',
        'IL_GOOD = Threshold(15.0, ">=")',
        "IL's 15 allowed with equality",
        claim_tests("il_good_large"),
    ),
    Mutation(
        "claim-collisions-strict",
        "src/coordlearn/paper/claims/rewards.py",
        'FEWER_COLLISIONS = Threshold(0.0, ">=")',
        'FEWER_COLLISIONS = Threshold(0.0, ">")',
        "IDL must collide strictly less (the paper's <= made <)",
        claim_tests("idl_fewer_collisions"),
    ),
    Mutation(
        "claim-step-order-one-side",
        "src/coordlearn/paper/claims/costs.py",
        "gaps += [idl - il, js - idl]",
        "gaps += [idl - il]",
        "the ordering of steps loses its JSAL side",
        claim_tests("step_order"),
    ),
    Mutation(
        "claim-sign-of-rho",
        "src/coordlearn/paper/claims/rewards.py",
        'SIZE_TREND = Threshold(0.0, "<")',
        'SIZE_TREND = Threshold(0.0, "<=")',
        "the Spearman sign: a zero correlation would count as a decrease",
        claim_tests("jsal_worse_when_larger"),
    ),
    Mutation(
        "claim-suny-included",
        "src/coordlearn/paper/claims/rewards.py",
        'NOT_SUNY = tuple(d for d in SMALL_DOMAINS + LARGE_DOMAINS if d != "SUNY")',
        'NOT_SUNY = tuple(d for d in SMALL_DOMAINS + LARGE_DOMAINS if d != "CMU")',
        "IDL > IL judged on SUNY and not on CMU",
        claim_tests("suny or idl_beats_il"),
    ),
    Mutation(
        "claim-interval-least-other",
        "src/coordlearn/paper/claims/costs.py",
        "leads.append(jsal - max(others))",
        "leads.append(jsal - min(others))",
        "JSAL's interval compared with the narrowest other, not the widest",
        claim_tests("jsal_unstable or interval"),
    ),
    Mutation(
        "claim-no-tolerance",
        "src/coordlearn/paper/claims/base.py",
        "TOLERANCE = 1e-9",
        "TOLERANCE = 0.0",
        "decimal equalities judged by their float rounding",
        claim_tests("decimal"),
    ),
    Mutation(
        "claim-equality-holds-for-strict",
        "src/coordlearn/paper/claims/base.py",
        'return self.rule in (">=", "<=")',
        "return True",
        "a margin at a strict threshold holds",
        claim_tests("threshold_checks or idl_beats_cl"),
    ),
    Mutation(
        "share-robust-float",
        "src/coordlearn/paper/robustness.py",
        "ROBUST = Fraction(9, 10)",
        "ROBUST = 0.9",
        "the float rule back: 3 of 30 is not 'fails throughout'",
        SHARE_TESTS,
    ),
    Mutation(
        "share-robust-strict",
        "src/coordlearn/paper/robustness.py",
        "    if share >= ROBUST:",
        "    if share > ROBUST:",
        "27 of 30 readings no longer robust",
        SHARE_TESTS,
    ),
    Mutation(
        "share-subset-ignored",
        "src/coordlearn/paper/robust_claims.py",
        't = table if ids is None else table[table["reading_id"].isin(list(ids))]',
        "t = table",
        "robust shares over every reading whatever the subset asked for",
        SHARE_TESTS,
    ),
    Mutation(
        "share-margin-own-rule",
        "src/coordlearn/paper/robust_claims.py",
        "        return self.source.threshold.holds(value)",
        "        return value <= self.source.threshold.value",
        "a specification curve with its own copy of the rule (the old disagreement)",
        SHARE_TESTS,
    ),
)


def copy_repository(where: Path) -> None:
    for name in COPIED:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(
                src, where / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc")
            )
        else:
            shutil.copy2(src, where / name)


def apply(where: Path, m: Mutation) -> None:
    path = where / m.file
    text = path.read_text(encoding="utf-8")
    found = text.count(m.old)
    if found != 1:
        raise ValueError(f"{m.name}: the text to change occurs {found} times in {m.file}")
    path.write_text(text.replace(m.old, m.new), encoding="utf-8")


def start_tests(where: Path, tests: tuple[str, ...], jit: bool) -> int:
    """Start pytest on ``tests`` inside the copy ``where`` in a forked child; its pid.

    The child writes its output to ``where/pytest.log``; its exit status is pytest's.
    """
    # plain asserts (rewriting them costs seconds per copy), no gc.collect at the end
    args = [*tests, "-x", "-q", "-p", "no:cacheprovider", "--assert=plain"]
    args += ["-p", "no:unraisableexception", "-W", "ignore::RuntimeWarning"]
    pid = os.fork()
    if pid:
        return pid
    code = 3  # the child
    try:
        with open(where / "pytest.log", "w") as out:
            os.dup2(out.fileno(), 1)
            os.dup2(out.fileno(), 2)
        os.chdir(where)
        if jit:  # a fresh interpreter, its own empty compile cache
            env = dict(os.environ, PYTHONPATH=f"{where / 'src'}{os.pathsep}{where / 'tests'}")
            env["NUMBA_CACHE_DIR"] = str(where / ".numba-cache")
            env.pop("NUMBA_DISABLE_JIT", None)
            os.execve(sys.executable, [sys.executable, "-m", "pytest", *args], env)
        # the copy's coordlearn and tests, imported afresh
        sys.path[:0] = [str(where / "src"), str(where / "tests")]
        import pytest

        code = int(pytest.main(args))
    finally:
        os._exit(code)


def run_all(
    work: list[tuple[Path, tuple[str, ...]]], jit: bool, jobs: int, done: Callable[[int, int], None]
) -> None:
    """Run each (copy, tests) of ``work``, at most ``jobs`` at once; ``done(index, status)``
    is called as each one ends, in the order they end."""
    pending = list(enumerate(work))
    running: dict[int, int] = {}
    while pending or running:
        while pending and len(running) < jobs:
            i, (where, tests) = pending.pop(0)
            running[start_tests(where, tests, jit)] = i
        pid, status = os.wait()
        if pid in running:
            done(running.pop(pid), os.waitstatus_to_exitcode(status))


def log_tail(where: Path) -> str:
    return (where / "pytest.log").read_text(errors="replace")[-1500:]


#: What a test of the list imports; its third-party modules are imported once, in the parent.
_PROBE = """
import sys
from importlib.metadata import entry_points
import pytest
import coordlearn.learners, coordlearn.paper.robustness, coordlearn.envs
for ep in entry_points(group="pytest11"):
    __import__(ep.value.split(":")[0])
print("\\n".join(sorted(m for m in sys.modules if not m.startswith(("coordlearn", "__")))))
"""


def preload() -> int:
    """Import, before any fork, every third-party module that the tests' imports pull in
    (pytest's plugins, nbval's Jupyter stack, numba, pandas, matplotlib...), never
    coordlearn itself: a child then spends its time on the copy's code and its tests."""
    names = subprocess.run(
        [sys.executable, "-c", _PROBE], capture_output=True, text=True, check=True
    ).stdout.split()
    loaded = 0
    for name in names:
        try:
            importlib.import_module(name)
            loaded += 1
        except Exception:  # noqa: BLE001 (a module that cannot load twice is loaded by the child)
            pass
    return loaded


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("names", nargs="*", help="run only the changes whose name starts so")
    ap.add_argument("--list", action="store_true", help="list the changes and stop")
    ap.add_argument("--jit", action="store_true", help="compile the loops (slow)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="changes checked at once")
    args = ap.parse_args(argv)
    chosen = [
        m for m in MUTATIONS if not args.names or any(m.name.startswith(n) for n in args.names)
    ]
    if args.list:
        for m in MUTATIONS:
            print(f"{m.name:34} {m.file.split('/')[-1]:17} {m.why}")
        return 0
    if not chosen:
        print(f"mutation check: no change named {' '.join(args.names)}", file=sys.stderr)
        return 2
    if "coordlearn" in sys.modules:
        raise RuntimeError("coordlearn was imported before the forks: the copies would not load")
    os.environ.setdefault("COORDLEARN_DATA", str(ROOT / "data"))
    os.environ.setdefault("MPLBACKEND", "Agg")
    if not args.jit:
        os.environ["NUMBA_DISABLE_JIT"] = "1"
        preload()
    start = time.monotonic()
    survived, broken = [], []
    with tempfile.TemporaryDirectory(prefix="coordlearn-mutation-") as tmp:
        # the unchanged copy must pass each selection of tests first (otherwise a "killed"
        # change would mean nothing)
        base = Path(tmp) / "unchanged"
        base.mkdir()
        copy_repository(base)
        selections = sorted({m.tests for m in chosen})
        failing: list[tuple[str, ...]] = []

        def baseline_done(i: int, code: int) -> None:
            if code != 0:
                failing.append(selections[i])

        run_all([(base, t) for t in selections], args.jit, args.jobs, baseline_done)
        if failing:
            print(
                f"the unchanged copy fails {' '.join(failing[0])}:\n{log_tail(base)}",
                file=sys.stderr,
            )
            return 1
        work: list[tuple[Path, tuple[str, ...]]] = []
        applied: list[Mutation] = []
        for m in chosen:
            where = Path(tmp) / m.name
            where.mkdir()
            copy_repository(where)
            try:
                apply(where, m)
            except ValueError as exc:
                broken.append(m.name)
                print(f"{m.name}: STALE ({exc})", flush=True)
                continue
            work.append((where, m.tests))
            applied.append(m)
        began = time.monotonic()
        finished = 0

        def mutant_done(i: int, code: int) -> None:
            nonlocal finished
            finished += 1
            m = applied[i]
            verdict = "killed" if code != 0 else "SURVIVED"
            if code == 0:
                survived.append(m.name)
            took = time.monotonic() - began
            print(
                f"[{finished}/{len(applied)}] {m.name}: {verdict} (at {took:.0f} s) - {m.why}",
                flush=True,
            )
            shutil.rmtree(work[i][0], ignore_errors=True)

        run_all(work, args.jit, args.jobs, mutant_done)
    killed = len(chosen) - len(survived) - len(broken)
    print(
        f"mutation check: {killed} of {len(chosen)} changes killed"
        f" in {time.monotonic() - start:.0f} s"
        + (f"; survived: {', '.join(survived)}" if survived else "")
        + (f"; no longer apply: {', '.join(broken)}" if broken else "")
    )
    return 0 if killed == len(chosen) else 1


if __name__ == "__main__":
    sys.exit(main())
