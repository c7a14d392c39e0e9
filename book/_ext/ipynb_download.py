"""A "download .ipynb" entry on every chapter's download menu (a local Sphinx extension).

The chapters are MyST Markdown notebooks.  sphinx-book-theme offers the executed notebook
for download only when a launch service (Binder, Colab, ...) is configured, which needs a
public repository URL; without one the menu offers the ``.md`` source and a PDF.  This
extension does the theme's notebook step on its own: before the theme builds the header
buttons it copies the notebook that MyST-NB executed for the page (``_build/jupyter_execute``)
into the site's ``_sources/`` and names it in the page context (``ipynb_source``), which the
theme turns into a ".ipynb" entry.  Pages that are not notebooks are left alone.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

from sphinx.application import Sphinx

#: The theme's ``add_header_buttons`` runs at priority 501; this must run before it.
PRIORITY = 500


def _executed_notebook(app: Sphinx, pagename: str) -> Path:
    config = getattr(app.env, "mystnb_config", None)
    folder = getattr(config, "output_folder", None)
    base = Path(folder) if folder else Path(app.outdir).parent / "jupyter_execute"
    return base / f"{pagename}.ipynb"


def add_notebook_download(
    app: Sphinx, pagename: str, templatename: str, context: dict[str, Any], doctree: Any
) -> None:
    """``html-page-context`` handler: offer the executed notebook of a notebook page."""
    executed = _executed_notebook(app, pagename)
    if doctree is None or not executed.is_file():
        return
    target = Path(app.outdir) / "_sources" / f"{pagename}.ipynb"
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy2(executed, target)
    context["ipynb_source"] = f"{pagename}.ipynb"


def setup(app: Sphinx) -> dict[str, Any]:
    app.connect("html-page-context", add_notebook_download, priority=PRIORITY)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
