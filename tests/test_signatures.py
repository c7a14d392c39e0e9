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
