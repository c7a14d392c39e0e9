"""The errors of the sweep's files, at the bottom of the package's imports.

:class:`SweepError` is raised by the grid files, the run store, the manifest and the carry;
it lives here, importing nothing of the package, so that those modules import it without
importing each other (``coordlearn.experiment.run_keys`` re-exports it, as before).
"""

from __future__ import annotations


class SweepError(ValueError):
    """A bad grid file or sweep argument; the message is one line naming the file and key."""


__all__ = ["SweepError"]
