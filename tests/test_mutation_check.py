"""The mutation check's own premises (``scripts/mutation_check.py``): every change of its hand
list still applies to the sources, exactly once, and changes them; and the compiled loops run
as plain Python (``NUMBA_DISABLE_JIT=1``, how the check runs them) give the numbers the
compiled ones give."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
import mutation_check as mc  # noqa: E402


@pytest.mark.parametrize("m", mc.MUTATIONS, ids=lambda m: m.name)
def test_each_change_applies_exactly_once(m):
    text = (ROOT / m.file).read_text(encoding="utf-8")
    assert text.count(m.old) == 1, f"{m.name}: {text.count(m.old)} matches in {m.file}"
    assert m.old != m.new
    assert m.tests and (ROOT / m.tests[0]).is_file()


def test_the_list_covers_the_learners_and_the_claims():
    files = {m.file.split("/")[-1] for m in mc.MUTATIONS}
    learners = {"il.py", "jsal.py", "cl.py", "cl_regions.py", "idl.py", "traces.py", "rules.py"}
    assert learners | {"dynamics.py", "config.py"} <= files
    assert {"rewards.py", "costs.py", "base.py", "robust_claims.py", "robustness.py"} <= files
    assert len({m.name for m in mc.MUTATIONS}) == len(mc.MUTATIONS)


LOGS = """
import hashlib, sys
from coordlearn.env.domains import load_domain
from coordlearn.experiment.readings import FIRST_IDENTIFIED, LITERAL
from coordlearn.learners import get_approach
from coordlearn.params import Parameters
h = hashlib.sha256()
p = Parameters(episodes=60, averaged_episodes=1, offline_episodes=30)
configs = (FIRST_IDENTIFIED.dynamics.replace(step_cap=100),
           LITERAL.dynamics.replace(step_cap=100, baseline_trace=True, initial_q=1.0))
for a in ("IL", "JSAL", "IDL", "CL1"):
    for cfg in configs:
            r = get_approach(a).run(load_domain("TTG"), p, cfg, 4)
            for x in (r.log.returns, r.log.steps, r.log.arrival_step):
                h.update(x.tobytes())
print(h.hexdigest())
"""


def test_the_loops_as_plain_python_give_the_compiled_numbers():
    def digest(**env):
        done = subprocess.run(
            [sys.executable, "-W", "ignore::RuntimeWarning", "-c", LOGS],
            capture_output=True,
            text=True,
            env={**os.environ, **env},
            timeout=900,  # a hang guard: about 20 s on an idle machine
        )
        assert done.returncode == 0, done.stderr[-2000:]
        return done.stdout.strip()

    assert digest() == digest(NUMBA_DISABLE_JIT="1")
