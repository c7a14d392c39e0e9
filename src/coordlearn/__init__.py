"""coordlearn: a reproduction of Yu, Zhang, Ren & Tan, "Multiagent Learning of Coordination
in Loosely Coupled Multiagent Systems", IEEE Transactions on Cybernetics 45(12), 2015."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__version__ = "0.1.0"


def _configure_numba_cache() -> None:
    # Numba keys a cached function on its own file only, so a compiled loop would keep a stale
    # copy of the shared dynamics after dynamics.py changes.  Keying the cache folder on a hash
    # of all the package's sources makes every edit start from a clean cache.
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    import numba

    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.rglob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    numba.config.CACHE_DIR = str(base / "coordlearn" / f"numba-{digest.hexdigest()[:16]}")  # type: ignore[attr-defined]


_configure_numba_cache()
