"""The house rules that code review would otherwise have to remember."""

from __future__ import annotations

import ast
from pathlib import Path

import coordlearn

SRC = Path(coordlearn.__file__).resolve().parent
MAX_PARAMETERS = 12


def functions():
    for path in sorted(SRC.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                yield path.relative_to(SRC), node


def test_no_function_takes_more_than_12_parameters():
    # bundle per-run options and arrays in NamedTuples instead (Kernel, LogArrays, IDLSetup)
    long = []
    for path, fn in functions():
        a = fn.args
        n = len(a.posonlyargs) + len(a.args) + len(a.kwonlyargs)
        n += bool(a.vararg) + bool(a.kwarg)
        if n > MAX_PARAMETERS:
            long.append(f"{path}:{fn.lineno} {getattr(fn, 'name', 'lambda')} ({n})")
    assert not long, f"functions with more than {MAX_PARAMETERS} parameters: {long}"


def test_compiled_functions_use_the_two_aliases():
    # one error model and one caching rule everywhere: coordlearn.compiled.helper and .loop
    direct = [
        f"{path}:{fn.lineno} {fn.name}"
        for path, fn in functions()
        if path.name != "compiled.py" and not isinstance(fn, ast.Lambda)
        for d in fn.decorator_list
        if "njit" in ast.unparse(d) or "jit(" in ast.unparse(d)
    ]
    assert not direct, f"compiled with numba directly: {direct}"


def test_no_folder_arithmetic_outside_paths():
    # every folder the package reads is resolved in coordlearn/paths.py
    offenders = [
        str(p.relative_to(SRC))
        for p in sorted(SRC.rglob("*.py"))
        if p.name != "paths.py" and ".parents[" in p.read_text(encoding="utf-8")
    ]
    assert not offenders, offenders


#: The floors of ARCHITECTURE.md: a module imports only from its own floor or below.
FLOORS = {
    "params": 1,
    "paths": 1,
    "open_points": 1,
    "compiled": 1,
    "small_files": 1,
    "env": 2,
    "learners": 3,
    "experiment": 4,
    "paper": 5,
    "envs": 5,
    "cli": 5,
    "warm": 5,
}


def _floor(module: str) -> int | None:
    parts = module.split(".")
    if parts[0] != "coordlearn" or len(parts) < 2:
        return None
    return FLOORS.get(parts[1])


def test_imports_run_downwards_only():
    upward = []
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).with_suffix("")
        name = "coordlearn." + ".".join(rel.parts).removesuffix(".__init__")
        own = _floor(name)
        if own is None:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            targets = []
            if isinstance(node, ast.ImportFrom) and node.module:
                targets = [node.module]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            for target in targets:
                floor = _floor(target)
                if floor is not None and floor > own:
                    upward.append(f"{name} (floor {own}) imports {target} (floor {floor})")
    assert not upward, upward


def _module_name(path: Path) -> str:
    rel = path.relative_to(SRC).with_suffix("")
    return "coordlearn." + ".".join(rel.parts).removesuffix(".__init__")


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def test_no_module_uses_another_modules_private_names():
    # a name another module needs is public (no leading underscore): private names may change
    # without notice, so `from coordlearn.x import _y` or `x._y` across modules hides a contract
    offenders = []
    for path in sorted(SRC.rglob("*.py")):
        name = _module_name(path)
        modules = {}  # local alias -> imported coordlearn module
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module:
                target = node.module
                if not target.startswith("coordlearn"):
                    continue
                for a in node.names:
                    if _private(a.name) and target != name:
                        offenders.append(f"{name}:{node.lineno} imports {target}.{a.name}")
                    modules[a.asname or a.name] = f"{target}.{a.name}"
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.startswith("coordlearn"):
                        modules[a.asname or a.name] = a.name
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (
                isinstance(node, ast.Attribute)
                and _private(node.attr)
                and isinstance(node.value, ast.Name)
                and node.value.id in modules
                and modules[node.value.id] != name
            ):
                offenders.append(f"{name}:{node.lineno} uses {modules[node.value.id]}.{node.attr}")
    assert not offenders, offenders


def _resolves(dotted: str) -> bool:
    import importlib

    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for name in parts[i:]:
            if not hasattr(obj, name):
                return False
            obj = getattr(obj, name)
        return True
    return False


def test_every_dotted_path_in_a_docstring_exists():
    # a module moved or a name renamed leaves docstrings pointing nowhere (eight did)
    import re

    stale = []
    for path in sorted(SRC.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                for dotted in re.findall(
                    r"\bcoordlearn(?:\.[A-Za-z_]\w*)+", ast.get_docstring(node) or ""
                ):
                    if not _resolves(dotted):
                        stale.append(f"{path.relative_to(SRC)}:{node.lineno} {dotted}")
    assert not stale, stale
