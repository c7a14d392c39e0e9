#!/usr/bin/env python
"""Write the executed .ipynb twin of every book chapter into notebooks/.

The MyST Markdown notebooks in book/ are the source of truth.  For each ``book/NAME.md``
with a jupytext header this script

1. converts it with jupytext to ``notebooks/NAME.ipynb`` (always from the .md: it never
   uses ``jupytext --sync``, which picks the newer file by timestamp), with deterministic
   cell ids so that an unchanged chapter gives an unchanged file;
2. executes it in place with nbclient, with the repository root as the working directory,
   and writes it back with its outputs.

The twins exist for ``pytest --nbval notebooks/`` (outputs reproduced on re-execution) and
``tests/test_notebooks_paired.py`` (same cells as the .md).  They must not sit next to the
.md files: the book would then find every chapter twice.

Usage (from anywhere)::

    .venv/bin/python scripts/sync_notebooks.py              # every chapter
    .venv/bin/python scripts/sync_notebooks.py 02_mdps      # some chapters, by name
    .venv/bin/python scripts/sync_notebooks.py --check      # only report twins out of date
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import jupytext
import nbformat
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"
NOTEBOOKS = ROOT / "notebooks"
KERNEL = "python3"
TIMEOUT = 1800  # seconds per cell


def chapters(names: list[str] | None = None) -> list[Path]:
    """The book's notebook chapters: book/*.md files that carry a jupytext kernelspec."""
    found = []
    for md in sorted(BOOK.glob("*.md")):
        if names and md.stem not in names:
            continue
        if "kernelspec" in jupytext.read(md).metadata:
            found.append(md)
    if names:
        missing = set(names) - {p.stem for p in found}
        if missing:
            raise SystemExit(
                f"sync_notebooks: no notebook chapter named {', '.join(sorted(missing))}"
            )
    return found


def to_notebook(md: Path) -> nbformat.NotebookNode:
    """The chapter as an unexecuted notebook with stable cell ids and no jupytext pairing."""
    nb = jupytext.read(md)
    nb.metadata.get("jupytext", {}).pop("formats", None)
    for i, cell in enumerate(nb.cells):
        cell["id"] = f"{md.stem}-{i:03d}"
    return nb


def execute(nb: nbformat.NotebookNode) -> nbformat.NotebookNode:
    """Run every cell in a fresh kernel, with the repository root as working directory."""
    client = NotebookClient(
        nb,
        timeout=TIMEOUT,
        kernel_name=KERNEL,
        allow_errors=False,
        record_timing=False,
        resources={"metadata": {"path": str(ROOT)}},
    )
    client.execute()
    return nb


def same_cells(a: nbformat.NotebookNode, b: nbformat.NotebookNode) -> bool:
    return [(c.cell_type, c.source) for c in a.cells] == [(c.cell_type, c.source) for c in b.cells]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", help="chapter names (default: all), e.g. 02_mdps")
    parser.add_argument(
        "--check",
        action="store_true",
        help="do not write; exit 1 if a twin is missing or its cells differ",
    )
    args = parser.parse_args(argv)

    # Build matplotlib's font cache here, before any kernel starts, so that a first run on a
    # fresh machine does not leave the cache-building message in a notebook's outputs.
    import matplotlib.font_manager  # noqa: F401

    NOTEBOOKS.mkdir(exist_ok=True)
    stale = 0
    for md in chapters(args.names or None):
        target = NOTEBOOKS / f"{md.stem}.ipynb"
        nb = to_notebook(md)
        if args.check:
            if not target.exists() or not same_cells(nb, jupytext.read(target)):
                print(f"out of date: {target.relative_to(ROOT)}")
                stale += 1
            continue
        start = time.perf_counter()
        execute(nb)
        nbformat.validate(nb)
        tmp = target.with_suffix(".ipynb.tmp")
        nbformat.write(nb, tmp)
        tmp.replace(target)
        print(
            f"{md.relative_to(ROOT)} -> {target.relative_to(ROOT)}: executed in "
            f"{time.perf_counter() - start:.1f} s",
            flush=True,
        )
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
