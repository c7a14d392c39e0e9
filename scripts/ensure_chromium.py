"""Make sure the browser test will find Chromium (``make test`` runs this first).

Where Chromium is missing, it is installed with the package manager as ``.ci/run`` used to
(``apt-get install chromium``, as root or through password-less sudo); where that cannot be
done, one line on stderr says what to do, and the browser test will fail with the same hint.
It always exits 0, so that the other tests still run.  The browser names looked for are those
of the test itself (``tests/browser.py``, ``$CHROMIUM`` first).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from browser import INSTALL_HINT, find_chromium  # noqa: E402


def installer() -> list[str] | None:
    """How to run apt-get as root here, or None when it cannot be."""
    if shutil.which("apt-get") is None:
        return None
    if os.geteuid() == 0:
        return []
    if (
        shutil.which("sudo")
        and subprocess.run(["sudo", "-n", "true"], capture_output=True).returncode == 0
    ):
        return ["sudo", "-n"]
    return None


def main() -> int:
    if find_chromium():
        return 0
    prefix = installer()
    if prefix is None:
        print(
            f"make test: {INSTALL_HINT} (cannot install it here: needs apt-get as root)",
            file=sys.stderr,
        )
        return 0
    print(
        "make test: installing Chromium for the browser test (apt-get install chromium)",
        file=sys.stderr,
    )
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    for command in (["apt-get", "update", "-qq"], ["apt-get", "install", "-y", "-qq", "chromium"]):
        done = subprocess.run([*prefix, *command], env=env, capture_output=True, text=True)
        if done.returncode != 0:
            tail = (done.stderr or done.stdout).strip().splitlines()[-1:] or ["no output"]
            print(
                f"make test: {' '.join(command)} failed ({tail[0]}); {INSTALL_HINT}",
                file=sys.stderr,
            )
            return 0
    if not find_chromium():
        print(
            f"make test: chromium installed but not found on PATH; {INSTALL_HINT}", file=sys.stderr
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
