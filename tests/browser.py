"""A headless Chromium driven over the DevTools protocol, for the book's browser test.

The protocol runs over a pair of pipes (``--remote-debugging-pipe``: commands on the
browser's fd 3, replies on its fd 4), so no debugging port is opened and no package beyond
the standard library is needed.  Every host name but 127.0.0.1 fails to resolve inside the
browser, so a page can only use what the local server (the built book) provides: what
renders here renders offline.
"""

from __future__ import annotations

import fcntl
import http.server
import json
import os
import select
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from functools import partial
from pathlib import Path
from typing import Any

INSTALL_HINT = (
    "Chromium is missing: apt-get install -y chromium (after apt-get update; Debian/Ubuntu), "
    "or set $CHROMIUM to the browser's executable"
)


def find_chromium() -> str | None:
    """The Chromium executable: ``$CHROMIUM``, else the first of the usual names on PATH."""
    if os.environ.get("CHROMIUM"):
        return shutil.which(os.environ["CHROMIUM"])
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        if found := shutil.which(name):
            return found
    return None


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 (the base's name)
        pass


class _Server(http.server.ThreadingHTTPServer):
    daemon_threads = True

    def handle_error(self, request: Any, client_address: Any) -> None:
        # A browser that closes a connection early (a favicon it gave up on, the browser
        # closing) is not an error of the book; anything else is reported as usual.
        if not isinstance(sys.exc_info()[1], ConnectionError):
            super().handle_error(request, client_address)


class StaticServer:
    """``root`` served over HTTP on 127.0.0.1 from a thread (pages behave as when published,
    which ``file://`` does not guarantee for scripts that fetch other files)."""

    def __init__(self, root: Path) -> None:
        handler = partial(_QuietHandler, directory=str(root))
        self._httpd = _Server(("127.0.0.1", 0), handler)
        self.url = f"http://127.0.0.1:{self._httpd.server_address[1]}/"
        self._thread = threading.Thread(target=self._httpd.serve_forever, daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._httpd.shutdown()
        self._httpd.server_close()


class DevToolsError(RuntimeError):
    pass


def _above_4(fd: int) -> int:
    """``fd`` as a descriptor numbered 5 or more (itself if it already is)."""
    if fd > 4:
        return fd
    moved = fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, 5)
    os.close(fd)
    return moved


class Chromium:
    """One headless browser with one tab; ``call`` sends a command to the tab and waits for
    its reply, keeping the events that arrive meanwhile in ``events``."""

    def __init__(self, executable: str, width: int = 1280, height: int = 900) -> None:
        self._profile = tempfile.mkdtemp(prefix="coordlearn-chromium-")
        cmd_read, self._cmd_write = os.pipe()
        self._reply_read, reply_write = os.pipe()
        # The browser's ends move to fds 3 and 4 in the child: they must not be 3 or 4 already,
        # or moving one would close the other.
        cmd_read, reply_write = (_above_4(fd) for fd in (cmd_read, reply_write))
        args = [
            "--headless",
            "--no-sandbox",  # runs as root in CI containers
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--no-first-run",
            "--no-default-browser-check",
            "--disable-extensions",
            "--disable-background-networking",
            "--hide-scrollbars",  # the same layout width with or without a scroll bar
            "--remote-debugging-pipe",
            f"--user-data-dir={self._profile}",
            f"--window-size={width},{height}",
            # No network: only the local server resolves.
            "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
            "about:blank",
        ]
        # bash (which, unlike dash, takes fds above 9) moves the two pipe ends to fds 3 and 4,
        # where Chromium expects them.
        script = f'exec "$0" "$@" 3<&{cmd_read} 4>&{reply_write} {cmd_read}<&- {reply_write}>&-'
        self._log = tempfile.TemporaryFile()  # Chromium's stderr, shown if it fails to start
        self._proc = subprocess.Popen(
            [shutil.which("bash") or "/bin/bash", "-c", script, executable, *args],
            pass_fds=(cmd_read, reply_write),
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=self._log,
        )
        os.close(cmd_read)
        os.close(reply_write)
        self._buffer = b""
        self._next_id = 0
        self.events: list[dict[str, Any]] = []
        self._session: str | None = None
        try:
            target = self.call("Target.createTarget", url="about:blank")["targetId"]
            attached = self.call("Target.attachToTarget", targetId=target, flatten=True)
            self._session = attached["sessionId"]
            for domain in ("Page", "Runtime", "Network"):
                self.call(f"{domain}.enable")
            self.call(
                "Emulation.setDeviceMetricsOverride",
                width=width,
                height=height,
                deviceScaleFactor=1,
                mobile=False,
            )
        except DevToolsError as error:
            self._log.seek(0)
            tail = self._log.read().decode(errors="replace").splitlines()[-5:]
            self.close()
            raise DevToolsError(f"Chromium did not start ({error}):\n" + "\n".join(tail)) from None
        except BaseException:
            self.close()
            raise

    # -- the protocol ------------------------------------------------------------------------

    def _receive(self, timeout: float) -> dict[str, Any]:
        deadline = time.monotonic() + timeout
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._reply_read], [], [], left)[0]:
                raise DevToolsError(f"no message from Chromium within {timeout} s")
            chunk = os.read(self._reply_read, 1 << 20)
            if not chunk:
                raise DevToolsError("Chromium closed the DevTools pipe (did it crash?)")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def call(self, method: str, timeout: float = 30.0, **params: Any) -> dict[str, Any]:
        self._next_id += 1
        message: dict[str, Any] = {"id": self._next_id, "method": method, "params": params}
        if self._session is not None:
            message["sessionId"] = self._session
        os.write(self._cmd_write, json.dumps(message).encode() + b"\0")
        while True:
            reply = self._receive(timeout)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise DevToolsError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            if "method" in reply:
                self.events.append(reply)

    def wait_for_event(self, method: str, timeout: float = 30.0) -> dict[str, Any]:
        for i, event in enumerate(self.events):
            if event["method"] == method:
                return self.events.pop(i)
        deadline = time.monotonic() + timeout
        while True:
            message = self._receive(max(deadline - time.monotonic(), 0.0))
            if message.get("method") == method:
                return message
            if "method" in message:
                self.events.append(message)

    # -- what the test uses ------------------------------------------------------------------

    def open(self, url: str, timeout: float = 30.0) -> list[dict[str, Any]]:
        """Load ``url`` and wait for its load event; return the events of the load (network
        requests, exceptions).  The events that come later, while the page lives on, join
        :meth:`page_events`."""
        self.events.clear()
        self.call("Page.navigate", url=url)
        self.wait_for_event("Page.loadEventFired", timeout)
        return list(self.events)

    def page_events(self) -> list[dict[str, Any]]:
        """Every event since the last :meth:`open`, the load event aside: the page's whole
        life so far, not only until its load event.  A round trip to the page first (its
        reply comes after every event the page sent before it) brings in what is still on
        the way: an error a script throws after the load, a request made by a late one."""
        self.call("Runtime.evaluate", expression="0", returnByValue=True)
        return list(self.events)

    def evaluate(self, expression: str, timeout: float = 30.0) -> Any:
        """The JSON value of ``expression`` (awaited when it is a promise)."""
        result = self.call(
            "Runtime.evaluate",
            timeout=timeout,
            expression=expression,
            awaitPromise=True,
            returnByValue=True,
        )
        if "exceptionDetails" in result:
            raise DevToolsError(f"JavaScript failed: {result['exceptionDetails']}")
        return result["result"].get("value")

    def close(self) -> None:
        try:
            self._session = None
            self.call("Browser.close", timeout=5.0)
        except (DevToolsError, OSError):
            pass
        try:
            self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()
        os.close(self._cmd_write)
        os.close(self._reply_read)
        self._log.close()
        shutil.rmtree(self._profile, ignore_errors=True)


if __name__ == "__main__":  # ``python tests/browser.py``: the Chromium the test would use
    found = find_chromium()
    print(found or INSTALL_HINT)
    sys.exit(0 if found else 1)
