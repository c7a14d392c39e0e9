"""Give labelled equations the paper's numbers (a local Sphinx extension of the book).

Sphinx numbers labelled display equations 1, 2, 3, ... on every page.  This book shows the
paper's equations under the paper's numbers instead, so that (6) in the book is (6) in the
paper.  The number comes from the label:

* ``$$ ... $$ (eq-6-bellman-split)``: a label ``eq-<N>`` or ``eq-<N>-<words>`` is the
  paper's equation N and is shown, and referenced with ``{eq}``, as "(6)";
* any other label (``$$ ... $$ (eq-linear-form)``) is one of the book's own equations and is
  numbered "(<chapter>.A)", "(<chapter>.B)", ... in the order of the page, where <chapter> is
  the leading number of the page's file name (``04_independence.md`` -> 4).

Labels must be unique across the book (Sphinx's math domain is global), so a paper equation
is labelled once, in the chapter that derives it; other chapters refer to it with ``{eq}``.
The book's figures and tables are numbered in their captions by hand in the same scheme:
"Fig. 1 (reconstructed)" for the paper's figures, "Figure 2.1 (the book's own)" for the
book's own (numbered, so that they never look like one of the paper's figures), and "Table 2.A"
for the book's tables (the paper's are Roman: Table II), letters and numbers in the order in
which they appear on the page (``tests/test_book_browser.py`` checks it).

sphinx-exercise and sphinx-proof switch Sphinx's ``numfig`` on for every build (their
exercises need it), and with it Sphinx would put its own book-wide number before every
caption ("Fig. 13 Figure 8.1", "Listing 2 ...").  :func:`own_numbers` therefore removes
Sphinx's numbers of figures, tables and code blocks after they are assigned, and numbers the
exercises per chapter instead of across the book: "Exercise 6.1", "Exercise 6.2", ... (the
solutions' titles follow, as sphinx-exercise reads the same numbers).
"""

from __future__ import annotations

import re
import string

from docutils import nodes
from sphinx.application import Sphinx
from sphinx.environment import BuildEnvironment
from sphinx.transforms import SphinxTransform

PAPER_LABEL = re.compile(r"^eq-(\d+)(?:-.*)?$")
CHAPTER = re.compile(r"(?:^|/)(\d+)[^/]*$")


class PaperEquationNumbers(SphinxTransform):
    """Renumber the labelled math blocks of a page (runs once per page, after parsing)."""

    default_priority = 200

    def apply(self) -> None:
        domain = self.env.get_domain("math")
        docname = self.env.docname
        match = CHAPTER.search(docname)
        prefix = f"{int(match.group(1))}." if match else ""
        own = 0
        for node in self.document.findall(nodes.math_block):
            label = node.get("label")
            if not label:
                continue
            paper = PAPER_LABEL.match(label)
            if paper:
                number = paper.group(1)
            else:
                number = prefix + _letters(own)
                own += 1
            node["number"] = number
            domain.equations[label] = (docname, number)


#: Kinds of Sphinx's numbered nodes whose numbers the book does not show (its captions carry
#: their own).
UNNUMBERED = ("figure", "table", "code-block")


def own_numbers(app: Sphinx, env: BuildEnvironment) -> list[str]:
    """``env-get-updated`` handler, after Sphinx has assigned its numbers: drop the numbers
    of figures, tables and code blocks, and number each chapter's exercises <chapter>.1,
    <chapter>.2, ... in the order of the page (Sphinx numbers them across the book)."""
    for docname, kinds in env.toc_fignumbers.items():
        for kind in UNNUMBERED:
            kinds.pop(kind, None)
        exercises = kinds.get("exercise")
        match = CHAPTER.search(docname)
        if exercises and match:
            chapter = int(match.group(1))
            order = sorted(exercises, key=lambda node_id: exercises[node_id])
            kinds["exercise"] = {node_id: (chapter, k + 1) for k, node_id in enumerate(order)}
    return []


def _letters(k: int) -> str:
    """0 -> A, 25 -> Z, 26 -> AA, ..."""
    out = ""
    k += 1
    while k:
        k, r = divmod(k - 1, 26)
        out = string.ascii_uppercase[r] + out
    return out


def setup(app: Sphinx) -> dict[str, object]:
    app.add_transform(PaperEquationNumbers)
    # after the toctree collector (priority 500), which assigns Sphinx's numbers
    app.connect("env-get-updated", own_numbers, priority=900)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
