"""The learners: the four approaches of Section V-A behind one interface
(:class:`~coordlearn.learners.base.Approach`), one module each, found through the registry
(:mod:`.registry`).

Importing this package imports every module of the folder, and each module registers its
approach(es): IL (:mod:`.il`), CL with scanning distances R_1 = 2 and R_2 = 4 (CL1 and CL2,
:mod:`.cl`), IDL (:mod:`.idl`) and JSAL (:mod:`.jsal`).  So a new approach is one new file
here.
"""

from __future__ import annotations

import importlib
import pkgutil

from coordlearn.learners.base import Approach, Context, RunResult
from coordlearn.learners.registry import (
    ApproachSpec,
    approach_names,
    get_approach,
    get_spec,
    register,
    specs,
    unregister,
)

#: Modules of this folder that hold shared machinery rather than an approach.
_NOT_APPROACHES = {"base", "cl_regions", "registry", "rules", "traces"}

for _module in pkgutil.iter_modules(__path__):
    if _module.name not in _NOT_APPROACHES and not _module.name.startswith("_"):
        importlib.import_module(f"{__name__}.{_module.name}")

__all__ = [
    "Approach",
    "ApproachSpec",
    "Context",
    "RunResult",
    "approach_names",
    "get_approach",
    "get_spec",
    "register",
    "specs",
    "unregister",
]
