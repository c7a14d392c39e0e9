"""Where the package finds its files: the one module that knows about folders.

Two kinds of files:

* **inputs shipped with the package** (``coordlearn/data/``): the nine maps (``maps/``) and the
  paper's Tables II and III (``paper/reported_tables.csv``).  They install with the package,
  so ``pip install .`` followed by ``coordlearn run`` works anywhere.  ``$COORDLEARN_MAPS``
  names another folder of map files.
* **results of this repository** (``data/`` at the top of a checkout): the committed
  full-protocol results that the book reads (``results/<reading>/``) and the identification
  study (``identification/``).  ``$COORDLEARN_DATA`` names another such folder; without it,
  the ``data/`` folder of the checkout this package is imported from, else ``./data``.

Where none is found (a chapter run where only the package is installed), the book's chapters
compute a small classroom version of the results into :func:`classroom_dir`
(:mod:`coordlearn.paper.classroom`).
"""

from __future__ import annotations

import os
from pathlib import Path

#: The installed package's own folder (``coordlearn/``).
PACKAGE_ROOT = Path(__file__).resolve().parent
PACKAGE_DATA = PACKAGE_ROOT / "data"


def maps_dir() -> Path:
    """The folder of map files: ``$COORDLEARN_MAPS`` or the package's ``data/maps``."""
    env = os.environ.get("COORDLEARN_MAPS")
    return Path(env) if env else PACKAGE_DATA / "maps"


def paper_tables_csv() -> Path:
    """Tables II and III as transcribed from the paper's text."""
    return PACKAGE_DATA / "paper" / "reported_tables.csv"


def _checkout_root() -> Path | None:
    # A source checkout holds the package under src/ and a pyproject.toml above it; an
    # installed package (site-packages) has neither.
    for folder in Path(__file__).resolve().parents:
        if (folder / "pyproject.toml").is_file() and (folder / "src" / "coordlearn").is_dir():
            return folder
    return None


def data_dir() -> Path:
    """The folder of committed results: ``$COORDLEARN_DATA``, the checkout's ``data/``, or
    ``./data``."""
    env = os.environ.get("COORDLEARN_DATA")
    if env:
        return Path(env)
    root = _checkout_root()
    return root / "data" if root is not None else Path.cwd() / "data"


def results_dir(reading: str) -> Path:
    """The committed ``coordlearn reproduce`` output of a reading."""
    return data_dir() / "results" / reading


def identification_dir() -> Path:
    """The committed identification study (``coordlearn identify``)."""
    return data_dir() / "identification"


def classroom_dir() -> Path:
    """Where the chapters keep the classroom-size results they compute when the committed ones
    are absent: ``$COORDLEARN_CLASSROOM``, else ``coordlearn/classroom`` in the user's cache
    folder (``$XDG_CACHE_HOME`` or ``~/.cache``)."""
    env = os.environ.get("COORDLEARN_CLASSROOM")
    if env:
        return Path(env)
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "coordlearn" / "classroom"
