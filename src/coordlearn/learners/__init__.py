"""The four approaches of Section V-A behind one interface (:class:`base.Approach`).

``APPROACH_NAMES`` lists them in the order of Tables II and III; :func:`get_approach` builds
one by name.  CL appears twice, with scanning distance R_1 = 2 (CL1) and R_2 = 4 (CL2).
"""

from __future__ import annotations

from coordlearn.learners.base import Approach, Context, RunResult

APPROACH_NAMES: tuple[str, ...] = ("IL", "CL1", "CL2", "IDL", "JSAL")


def get_approach(name: str) -> Approach:
    """The approach called ``name`` (case-insensitive): IL, CL1, CL2, IDL or JSAL."""
    key = name.strip().upper()
    if key == "IL":
        from coordlearn.learners.il import IL
        return IL()
    if key == "JSAL":
        from coordlearn.learners.jsal import JSAL
        return JSAL()
    if key in ("CL1", "CL2"):
        from coordlearn.learners.cl import CL
        return CL(variant=int(key[-1]))
    if key == "IDL":
        from coordlearn.learners.idl import IDL
        return IDL()
    raise KeyError(f"unknown approach {name!r}; choose from {', '.join(APPROACH_NAMES)}")


__all__ = ["APPROACH_NAMES", "Approach", "Context", "RunResult", "get_approach"]
