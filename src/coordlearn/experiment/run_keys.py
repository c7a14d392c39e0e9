"""Reading ids, run keys and the code version: what names a reading and the runs of a cell.

A reading is named by :func:`reading_id`, a hash of its departures from the literal reading.
The runs of one (reading, domain, approach) cell are stored under a *run key*
(:func:`run_key`), a hash of exactly what determines their numbers; the code that computes
them is named by :func:`code_version`.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import json
import os
import re
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

import coordlearn
from coordlearn.env.config import DynamicsConfig
from coordlearn.env.domains import Domain
from coordlearn.experiment.errors import SweepError
from coordlearn.experiment.readings import LITERAL, Reading
from coordlearn.learners import get_spec
from coordlearn.params import Parameters

#: Setting this environment variable pins the code version of :func:`code_version`: for a
#: change known to leave every number as it was (a comment), so that stored runs stay valid,
#: and for tests that must not depend on other files being edited meanwhile.
CODE_VERSION_ENV = "COORDLEARN_SWEEP_CODE_VERSION"


def reading_id(reading: Reading) -> str:
    """A short stable name of a reading: 12 hex digits of the SHA-256 of the fields where it
    departs from the literal reading (sorted JSON; the reading's name is not part of it).

    Only the departures count, so that a new open point, declared later with the literal
    reading's value as its default, leaves every earlier reading's id (and run) as it was.
    """
    blob = json.dumps(_departures(reading.fields(), LITERAL.fields()), sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:12]


def _departures(values: dict[str, Any], literal: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in values.items() if k not in literal or v != literal[k]}


#: Where the code that determines a run's numbers starts: :func:`task.execute` computes
#: every run of ``run``, ``reproduce`` and every sweep cell.  The rest of that code is what it
#: imports (:func:`number_modules`); everything else only moves or shows the numbers.
NUMBER_ROOT = "coordlearn.experiment.task"


def _module_file(root: Path, module: str) -> Path | None:
    """The source file of ``module`` (a package's ``__init__.py``), None if none exists."""
    path = root.joinpath(*module.split(".")[1:])
    for candidate in (path / "__init__.py", path.with_suffix(".py")):
        if candidate.is_file():
            return candidate
    return None


def _imported(root: Path, path: Path, module: str) -> set[str]:
    """The package's modules that the file of ``module`` imports: its ``import`` and
    ``from ... import`` statements (a name that is itself a module counts as one) and the
    packages above it, which Python runs first; a package that imports every module of its
    folder through ``pkgutil.iter_modules(__path__)`` (as :mod:`coordlearn.learners` does
    to register its approaches) imports each of them."""
    text = path.read_text(encoding="utf-8")
    parts = module.split(".")
    found = {".".join(parts[:i]) for i in range(2, len(parts))}
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.split(".")[0] == "coordlearn":
                found.add(node.module)
                found |= {f"{node.module}.{a.name}" for a in node.names}
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == "coordlearn"}
    if path.name == "__init__.py" and "pkgutil.iter_modules(__path__)" in text:
        found |= {f"{module}.{p.stem}" for p in path.parent.glob("*.py") if p.stem != "__init__"}
    return {m for m in found if m != "coordlearn" and _module_file(root, m) is not None}


@functools.cache
def number_modules() -> tuple[str, ...]:
    """The source files (relative to the package, sorted) whose code determines a run's
    numbers: :data:`NUMBER_ROOT` and every module of the package it imports, transitively,
    read from the import statements (no module is run).  A new module that a learner imports
    joins the code version by itself; none is listed by hand."""
    root = Path(coordlearn.__file__).resolve().parent
    seen: set[str] = set()
    todo = [NUMBER_ROOT]
    while todo:
        module = todo.pop()
        if module in seen:
            continue
        seen.add(module)
        path = _module_file(root, module)
        if path is not None:
            todo += sorted(_imported(root, path, module) - seen)
    files = {_module_file(root, m) for m in seen}
    return tuple(sorted(p.relative_to(root).as_posix() for p in files if p is not None))


def code_version() -> str:
    """A hash (16 hex digits) of the code that determines a run's numbers, computed once per
    process; or the value of ``$COORDLEARN_SWEEP_CODE_VERSION`` (:data:`CODE_VERSION_ENV`).

    It hashes the syntax trees of :func:`number_modules` without their docstrings, so that a
    comment, a docstring or a reformatting keeps the stored runs, while any change to the
    code itself makes them stale.
    """
    return os.environ.get(CODE_VERSION_ENV) or _source_digest()


@functools.cache
def _source_digest() -> str:
    root = Path(coordlearn.__file__).resolve().parent
    files = [root / name for name in number_modules()]
    digest = hashlib.sha256()
    for path in files:
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            body = getattr(node, "body", None)
            if (
                isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef))
                and body
                and isinstance(body[0], ast.Expr)
                and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)
            ):
                node.body = body[1:] or [ast.Pass()]
        digest.update(path.relative_to(root).as_posix().encode() + b"\0")
        digest.update(ast.dump(tree, include_attributes=False).encode() + b"\0")
    return digest.hexdigest()[:16]


#: The file of a sweep's folder that names the code version of every run it stores (written
#: with the runs; the version from which :mod:`coordlearn.experiment.carry` carries them
#: after a code change).
CODE_VERSION_FILE = "code_version.csv"


def stored_code_version(folder: Path) -> str | None:
    """The code version named by ``folder/code_version.csv``, or None if there is none."""
    path = folder / CODE_VERSION_FILE
    if not path.is_file():
        return None
    try:
        frame = pd.read_csv(path, dtype=str, keep_default_na=False)
        version = str(frame["code_version"].iloc[0])
    except (KeyError, IndexError, ValueError, pd.errors.EmptyDataError):
        raise SweepError(f"{path}: not a sweep's code version file") from None
    if len(frame) != 1 or not re.fullmatch(r"[0-9a-f]{16}", version):
        raise SweepError(f"{path}: not a sweep's code version file (one 16-hex-digit version)")
    return version


def _domain_digest(domain: Domain) -> str:
    # the map as the run sees it (cells, moves, robot cells, goals): a map file edited since
    # the runs were stored gives other keys, and equal robot cells give equal keys however
    # the reading spells them
    digest = hashlib.sha256(domain.name.encode())
    for part in (domain.coords, domain.moves, np.array(domain.starts), np.array(domain.goals)):
        arr = np.ascontiguousarray(part, dtype=np.int64)
        digest.update(repr(arr.shape).encode())
        digest.update(arr.tobytes())
    return digest.hexdigest()[:16]


def run_key(reading: Reading, domain: str, approach: str, params: Parameters, seed: int) -> str:
    """The key of the runs of one cell: a hash of what determines their numbers besides the
    code.

    That is the approach, the domain as ``reading`` uses it (its map and robot cells), the
    master seed, the protocol (``params``: runs, episodes, window, ...), every dynamics field
    except ``step_metric`` (both Step metrics are stored), and the options of the one option
    group the approach reads (none for IL and JSAL).  The code is not part of the key: a
    folder's ``code_version.csv`` names the code of all its runs (:func:`code_version`), so
    that a change of the code that keeps the numbers (:mod:`coordlearn.experiment.carry`)
    rewrites one small file instead of every stored row.
    """
    return _digest(_cell_blob(reading, domain, approach, params, seed))


def legacy_run_key(
    reading: Reading, domain: str, approach: str, params: Parameters, seed: int, code: str
) -> str:
    """A cell's key in the older layout of a sweep's folder (``runs.csv``, before
    ``runs.csv.gz``), which also hashed the code version ``code``: what
    :mod:`coordlearn.experiment.carry` converts such a folder from."""
    return _digest({"code": code, **_cell_blob(reading, domain, approach, params, seed)})


def _cell_blob(
    reading: Reading, domain: str, approach: str, params: Parameters, seed: int
) -> dict[str, Any]:
    spec = get_spec(approach)
    # only what departs from the defaults, so that a new open point (defaulting to the old
    # behaviour) keeps every stored run
    dynamics = _departures(asdict(reading.dynamics), asdict(DynamicsConfig()))
    dynamics.pop("step_metric", None)
    dom = reading.domain(domain)
    return {
        "approach": spec.name,
        "domain": dom.name,
        "map": _domain_digest(dom),
        "seed": int(seed),
        "runs": params.runs,
        "episodes": params.episodes,
        "window": params.averaged_episodes,
        "parameters": asdict(params),
        "dynamics": dynamics,
        "options": None
        if spec.options is None
        else [
            spec.options,
            _departures(asdict(reading.options(spec.options)), asdict(spec.default_options)),
        ],
    }


def _digest(blob: dict[str, Any]) -> str:
    text = json.dumps(blob, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


__all__ = [
    "CODE_VERSION_ENV",
    "CODE_VERSION_FILE",
    "NUMBER_ROOT",
    "number_modules",
    "code_version",
    "legacy_run_key",
    "reading_id",
    "run_key",
    "stored_code_version",
]
