"""The browser test's harness (``tests/browser.py``) on a page made for it: JavaScript errors
and requests are collected for the page's whole life, not only until its load event."""

from __future__ import annotations

from pathlib import Path

import pytest

from browser import INSTALL_HINT, Chromium, StaticServer, find_chromium
from test_book_browser import exceptions_of, requests_of

PAGE = """<!doctype html>
<html><head><title>harness</title>
<script>throw new Error("before the load");</script>
</head><body><p>a page that fails late</p>
<script>
window.addEventListener("load", () => {
  setTimeout(() => { throw new Error("after the load"); }, 200);
  setTimeout(() => { Promise.reject(new Error("a late rejection")); }, 250);
  setTimeout(() => { fetch("missing-late.json").catch(() => null); }, 300);
});
</script></body></html>
"""


@pytest.fixture(scope="module")
def browser():
    executable = find_chromium()
    if executable is None:
        pytest.fail(INSTALL_HINT, pytrace=False)
    b = Chromium(executable)
    yield b
    b.close()


def test_errors_and_requests_after_the_load_event_are_collected(tmp_path: Path, browser):
    (tmp_path / "page.html").write_text(PAGE, encoding="utf-8")
    server = StaticServer(tmp_path)
    try:
        at_load = browser.open(server.url + "page.html")
        # what the book's test does next: its measurement, which awaits the page's scripts
        browser.evaluate("new Promise((done) => setTimeout(done, 1000))", timeout=60)
        whole = browser.page_events()
    finally:
        server.close()
    early = exceptions_of(at_load)
    assert any("before the load" in e for e in early)
    assert not any("after the load" in e for e in early)  # what the test used to miss
    errors = exceptions_of(whole)
    assert any("before the load" in e for e in errors)
    assert any("after the load" in e for e in errors)
    assert any("a late rejection" in e for e in errors)
    late = [r for r in requests_of(whole) if r["url"].endswith("missing-late.json")]
    assert late and late[0]["status"] == 404


def test_the_harness_names_the_browser_it_uses():
    import subprocess
    import sys

    res = subprocess.run(
        [sys.executable, str(Path(__file__).with_name("browser.py"))],
        capture_output=True,
        text=True,
        timeout=60,
    )
    found = find_chromium()
    assert res.returncode == (0 if found else 1)
    assert res.stdout.strip() == (found or INSTALL_HINT)
