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
for the book's tables (the paper's are Roman: Table II).
"""

from __future__ import annotations

import re
import string

from docutils import nodes
from sphinx.application import Sphinx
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
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
