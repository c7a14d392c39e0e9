"""The kill rate of a mutmut run (``make mutmut``): per module and in all, from the state that
mutmut keeps in ``mutants/`` (``*.meta``), and the functions whose mutants survive most.

Killed counts mutants that made a test fail or time out; a mutant whose function no selected
test runs ("no tests") counts as surviving.  Mutants not checked yet (an interrupted run,
which ``mutmut run`` resumes) are listed apart and left out of the rate.
"""

from __future__ import annotations

import json
import re
import sys
from collections import Counter
from pathlib import Path

# mutmut 3's exit codes (mutmut.stats.status_by_exit_code): a timeout counts as killed, an
# interrupted check (2) as not checked; anything else (segfault, suspicious) is "other".
KILLED = {1: "killed", 3: "killed", 36: "timeout", 24: "timeout", -24: "timeout", 152: "timeout"}
KILLED |= {255: "timeout"}
SURVIVED = {0: "survived", 5: "no tests", 33: "no tests"}
NOT_CHECKED = {None, 2}


def main(folder: str = "mutants") -> int:
    metas = sorted(Path(folder).rglob("*.py.meta"))
    if not metas:
        print(f"no mutmut state under {folder}/: run make mutmut first", file=sys.stderr)
        return 2
    total: Counter[str] = Counter()
    worst: Counter[str] = Counter()
    for meta in metas:
        codes = json.loads(meta.read_text())["exit_code_by_key"]
        c: Counter[str] = Counter()
        for key, code in codes.items():
            if code in NOT_CHECKED:
                c["not checked"] += 1
            elif code in KILLED:
                c["killed"] += 1
            elif code in SURVIVED:
                c[SURVIVED[code]] += 1
                worst[re.sub(r"__mutmut_\d+$", "", key)] += 1
            else:
                c["other"] += 1
        judged = c["killed"] + c["survived"] + c["no tests"]
        rate = f"{c['killed'] / judged:.1%}" if judged else "n/a"
        name = meta.relative_to(folder).as_posix().removesuffix(".meta")
        print(f"{name}: {dict(c)}, kill rate {rate}")
        total.update(c)
    judged = total["killed"] + total["survived"] + total["no tests"]
    print(
        f"all: {sum(total.values())} mutants, {total['killed']} killed of {judged} checked"
        f" ({total['killed'] / max(judged, 1):.1%}), {total['not checked']} not checked yet"
    )
    print("functions with most surviving mutants:")
    for key, n in worst.most_common(15):
        print(f"  {n:4d}  {key}")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
