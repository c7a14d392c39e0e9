"""The built book reads well in a browser with no network: every HTML page, opened in headless
Chromium at a desktop width (1280 px), has its maths typeset by MathJax (served from the book
itself), no broken internal link, no table, code block or equation wider than its column,
every figure loaded and captioned with one number of its own, the book's figure and table
numbers in the order of the page, no long table left unfolded, no printed ordering of numbers
("a < b < c") that is false, no JavaScript error, and needs nothing that is not in the build.

The book is built once for the module, from a copy of its sources in a temporary folder
(never the repository's own ``_build/``), with ``-W`` like ``make book`` and without
re-running the experiments: the chapters read the committed ``data/results`` of the copy.
Chromium runs with every host name but 127.0.0.1 unresolvable (``tests/browser.py``), so what
passes here renders offline.

``$COORDLEARN_BOOK_HTML`` names the HTML folder of a book built beforehand, to check it instead
of building one (for a chapter's author: build once, check as often as needed).

Known overflows that only a chapter's content can fix are listed in ``KNOWN_OVERFLOWS``, one
line of reason each: they do not fail the overflow test, and each is checked by an expected
failure of its own, so that fixing one fails loudly until its entry is removed.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, NamedTuple
from urllib.parse import unquote, urljoin, urlsplit

import pytest

from browser import INSTALL_HINT, Chromium, StaticServer, find_chromium

ROOT = Path(__file__).resolve().parents[1]
# What the build reads: the configuration, the chapters (and their local extension), the
# committed results, and src/ for the chapters' literalinclude of the package's sources.
BUILD_FILES = ("_config.yml", "_toc.yml", "references.bib")
BUILD_FOLDERS = ("book", "data", "src")
# Not needed by the book (trajectories.csv is not committed: the book reads transitions.csv).
IGNORED = shutil.ignore_patterns("__pycache__", "_build", ".ipynb_checkpoints", "trajectories.csv")
WIDTH = 1280  # px, a desktop browser window
ANSI = re.compile(r"\x1b\[[0-9;]*m")  # Sphinx's colours, in the build's log
# The root index.html of a Jupyter Book only redirects to the first chapter.
REFRESH = re.compile(r'<meta http-equiv="refresh" content="\d+;\s*url=([^"]+)"', re.IGNORECASE)

# Tables and code blocks wider than the text column because of a chapter's content, per page:
# (id of the nearest element above it with an id, the start of its first line) -> what it is
# and its longest line.  At a 1280 px window the text column is 688 px wide, about 77
# characters of code; the chapters' code follows ruff's 100.  Only the chapters can fix these
# (shorter lines, fewer columns); the test fails on any overflow not listed here.
KNOWN_OVERFLOWS: dict[str, dict[tuple[str, str], str]] = {}

# JavaScript errors that come from the book's tooling, not from its content, -> why.
KNOWN_SCRIPT_ERRORS = {
    "SyntaxError: Identifier 'THEBE_JS_URL' has already been declared": (
        "sphinx-thebe 0.3.1 under Sphinx 7.4 puts its inline configuration script on every page "
        "twice; the second copy's `const` fails, the first one has already set everything"
    ),
}

# Everything the test needs to know about a page, measured after its scripts (MathJax
# included) have run.  Collapsed blocks are opened first, so that they are measured as a
# reader who opens them sees them.
MEASURE_PAGE = r"""
(async () => {
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) {
    await MathJax.startup.promise;
  }
  document.querySelectorAll("details").forEach((d) => { d.open = true; });
  await Promise.race([
    Promise.all([...document.images].map((img) => img.complete ? null
      : new Promise((done) => { img.onload = img.onerror = done; }))),
    new Promise((done) => setTimeout(done, IMAGE_WAIT_MS)),
  ]);
  const text = (el) => el.textContent.trim().replace(/\s+/g, " ").slice(0, 70);
  const visible = (el) => el.checkVisibility ? el.checkVisibility() : el.offsetParent !== null;

  const maths = [...document.querySelectorAll(".math")];
  const unrendered = maths.filter((m) => !m.querySelector("mjx-container")).map(text);
  const errors = [...document.querySelectorAll("mjx-merror")].map(
    (e) => e.getAttribute("data-mjx-error") || text(e));
  // TeX delimiters left in the visible text: maths that MathJax never saw (code is exempt).
  const raw = [];
  const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
  for (let node = walker.nextNode(); node; node = walker.nextNode()) {
    const parent = node.parentElement;
    if (!parent || parent.closest("pre, code, script, style, textarea, mjx-container")) continue;
    const at = node.data.search(/\\[()[\]]/);
    if (at >= 0 && visible(parent)) {
      raw.push(node.data.slice(Math.max(0, at - 30), at + 40).replace(/\s+/g, " "));
    }
  }

  const article = document.querySelector(".bd-article") || document.querySelector("main")
    || document.body;
  // A block too wide for any scroll container can widen the article itself: the window's
  // width bounds it too.
  const limit = Math.min(article.getBoundingClientRect().right,
                         document.documentElement.clientWidth);
  const overflows = [];
  for (const el of article.querySelectorAll("table, pre")) {
    if (!visible(el)) continue;
    let found = null;
    // The element itself, or the first of its scroll containers inside the article, being
    // narrower than what it holds means a horizontal scroll bar (or clipped content).
    for (let node = el; node && node !== article; node = node.parentElement) {
      const scrolls = node === el || getComputedStyle(node).overflowX !== "visible";
      if (scrolls && node.scrollWidth > node.clientWidth + 1) {
        found = {how: "scrolls", box: node.tagName.toLowerCase() + "." +
                 [...node.classList].join("."), content: node.scrollWidth,
                 room: node.clientWidth};
        break;
      }
    }
    const right = el.getBoundingClientRect().right;
    if (!found && right > limit + 1) {
      found = {how: "sticks out", box: "article", content: Math.round(right),
               room: Math.round(limit)};
    }
    if (found) {
      // Where it is: the nearest id above it (a section's or a label's; sphinx-copybutton
      // gives every <pre> an id of its own, codecellN, which counts the page's code blocks)
      // and the start of its first line, which together name it stably.
      const holder = el.parentElement.closest("[id]");
      const lines = el.tagName === "PRE" ? el.textContent.split("\n") : [];
      const longest = Math.max(0, ...lines.map((line) => [...line].length));
      // A decorator line (@loop, @helper) names nothing: the line after it does.
      const first = lines.find((line) => line.trim() && !line.startsWith("@")) || "";
      overflows.push({
        tag: el.tagName.toLowerCase(), section: holder ? holder.id : "",
        opening: (el.tagName === "PRE" ? first : text(el.querySelector("tr") || el))
          .trim().slice(0, 24).trimEnd(),
        kind: el.tagName === "TABLE" ? "table" : el.closest(".cell_input") ? "code"
          : el.closest(".cell_output") ? "printed output" : "code block",
        columns: el.tagName === "TABLE" && el.rows.length ? el.rows[0].cells.length : 0,
        longest, fit: Math.floor(longest * found.room / found.content), ...found});
    }
  }
  // Every display equation: its typeset width against the room it has (the column or the box
  // it sits in, less its number); MathJax's container scrolls what does not fit.
  const equations = [];
  for (const m of article.querySelectorAll("mjx-container[display='true']")) {
    const box = m.closest(".math") || m.parentElement;
    const inner = m.querySelector("mjx-math") || m;
    const r = inner.getBoundingClientRect(), b = box.getBoundingClientRect();
    const label = box.id || (box.closest("[id]") || {}).id || "";
    if (m.scrollWidth > m.clientWidth + 1 || r.right > b.right + 1 || r.left < b.left - 1) {
      equations.push({where: label, width: Math.round(r.width),
                      room: Math.min(m.clientWidth, Math.round(b.width))});
    }
  }
  // Captions and the texts that name the book's figures and tables where they are defined:
  // figure captions, admonition titles (folded tables) and a paragraph's leading bold text.
  const captions = [...article.querySelectorAll("figcaption")].map((c) => ({
    text: text(c), sphinx: !!c.querySelector(".caption-number")}));
  const names = [];
  for (const el of article.querySelectorAll("figcaption, .admonition-title, p > strong")) {
    if (el.tagName === "STRONG" &&
        !el.parentElement.textContent.trim().startsWith(el.textContent.trim())) continue;
    names.push({kind: el.tagName.toLowerCase(),
                text: el.textContent.trim().replace(/\s+/g, " ").slice(0, 200)});
  }
  // Every image of the article, with the figure that holds it and that figure's caption.
  const figures = [...article.querySelectorAll("img")].map((img) => {
    const fig = img.closest("figure");
    const cap = fig ? fig.querySelector("figcaption") : null;
    return {src: img.getAttribute("src"), figure: !!fig,
            caption: cap ? cap.textContent.trim().replace(/\s+/g, " ").slice(0, 80) : "",
            images: fig ? fig.querySelectorAll("img").length : 0,
            near: text((img.closest(".cell") || img.parentElement).previousElementSibling
                       || img.parentElement)};
  });
  // Tables: their rows and height, and whether a reader has to open them (a dropdown).
  const tables = [...article.querySelectorAll("table")].map((t) => ({
    rows: t.rows.length, height: Math.round(t.getBoundingClientRect().height),
    folded: !!t.parentElement.closest("details, .dropdown, .toggle-details"),
    section: (t.parentElement.closest("[id]") || {}).id || "", opening: text(t.rows[0] || t)}));
  // Printed orderings of numbers (a < b < c): every text of the article outside code and maths.
  const orderings = [];
  const walk = document.createTreeWalker(article, NodeFilter.SHOW_TEXT);
  for (let node = walk.nextNode(); node; node = walk.nextNode()) {
    const parent = node.parentElement;
    if (!parent || parent.closest("pre, code, script, style, mjx-container, .math")) continue;
    if (/\d\s*[<>]\s*[-−]?\d/.test(node.data)) {
      orderings.push(node.data.replace(/\s+/g, " ").trim());
    }
  }
  const page = document.documentElement;

  return {
    title: document.title,
    maths: maths.length,
    rendered: document.querySelectorAll("mjx-container").length,
    unrendered, errors, raw,
    links: [...document.querySelectorAll("a[href]")].map((a) => a.href),
    ids: [...document.querySelectorAll("[id]")].map((e) => e.id).concat(
      [...document.querySelectorAll("a[name]")].map((a) => a.name)),
    images: [...document.images].map((img) => ({
      src: img.getAttribute("src"), loaded: img.complete && img.naturalWidth > 0})),
    overflows, equations, captions, names, figures, tables, orderings,
    pageOverflow: page.scrollWidth > page.clientWidth + 1
      ? [page.scrollWidth, page.clientWidth] : null,
  };
})()
"""


#: Generous caps, not speed tests (the machine may be busy with other work): the book's build,
#: the wait for a page's images (served from this machine: a missing one fails at once, so
#: the cap only stops a hang) and the measurement of one page.
BUILD_TIMEOUT = 3600
IMAGE_WAIT_MS = 120_000
MEASURE_TIMEOUT = 300


def measure_page_script() -> str:
    return MEASURE_PAGE.replace("IMAGE_WAIT_MS", str(IMAGE_WAIT_MS))


@pytest.fixture(scope="module")
def chromium() -> str:
    # Before the build, so that a missing browser fails at once and says what to do.
    executable = find_chromium()
    if executable is None:
        pytest.fail(INSTALL_HINT, pytrace=False)
    return executable


@pytest.fixture(scope="module")
def html(tmp_path_factory: pytest.TempPathFactory, chromium: str) -> Path:
    """The book built from a copy of its sources: the folder of its HTML pages (or the
    folder that ``$COORDLEARN_BOOK_HTML`` names, built beforehand)."""
    if os.environ.get("COORDLEARN_BOOK_HTML"):
        return Path(os.environ["COORDLEARN_BOOK_HTML"])
    copy = tmp_path_factory.mktemp("book")
    for name in BUILD_FILES:
        shutil.copy2(ROOT / name, copy / name)
    for name in BUILD_FOLDERS:
        shutil.copytree(ROOT / name, copy / name, ignore=IGNORED)
    env = dict(os.environ)
    env["COORDLEARN_DATA"] = str(copy / "data")
    # The package itself comes from the checkout (installed or not); its numba cache too.
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT / "src"), env.get("PYTHONPATH")]))
    # The jupyter-book of the Python that runs the tests (the venv's), else the one on PATH.
    jupyter_book = Path(sys.executable).with_name("jupyter-book")
    command = [str(jupyter_book) if jupyter_book.exists() else "jupyter-book", "build", str(copy)]
    start = time.monotonic()
    build = subprocess.run(
        [*command, "-W", "--keep-going"],
        cwd=copy,
        env=env,
        capture_output=True,
        text=True,
        timeout=BUILD_TIMEOUT,
    )
    if build.returncode != 0:
        out = ANSI.sub("", build.stdout).splitlines()
        warnings = [line for line in out if ": WARNING:" in line or ": ERROR:" in line]
        log = "\n".join([*warnings, "...", *out[-15:], ANSI.sub("", build.stderr)[-2000:]])
        took = time.monotonic() - start
        pytest.fail(f"jupyter-book build of the copy failed ({took:.0f} s):\n{log}", pytrace=False)
    return copy / "_build" / "html"


def html_pages(html: Path) -> list[str]:
    """Every page of the build, as a path relative to its root (Sphinx's own folders of
    static files, sources and images hold no pages)."""
    return sorted(
        page.relative_to(html).as_posix()
        for page in html.rglob("*.html")
        if not page.relative_to(html).parts[0].startswith("_")
    )


class Site(NamedTuple):
    """The build as the browser saw it: the server's address, what was measured on each page,
    and the pages that only redirect (the root index.html), with their target."""

    root: str
    pages: dict[str, dict[str, Any]]
    redirects: dict[str, str]


@pytest.fixture(scope="module")
def site(html: Path, chromium: str) -> Site:
    return visit(html, chromium)


def visit(html: Path, chromium: str) -> Site:
    """Open every page of the build in Chromium and measure it (``MEASURE_PAGE``), keeping
    the requests it made and the JavaScript errors it raised."""
    server = StaticServer(html)
    browser = Chromium(chromium, width=WIDTH)
    site = Site(server.url, {}, {})
    try:
        for page in html_pages(html):
            redirect = REFRESH.search((html / page).read_text(encoding="utf-8"))
            if redirect:
                site.redirects[page] = urljoin(server.url + page, redirect.group(1))
                continue
            browser.open(server.url + page)
            report = browser.evaluate(measure_page_script(), timeout=MEASURE_TIMEOUT)
            # the page's whole life: its load, its scripts (MathJax), the measurement
            events = browser.page_events()
            report["requests"] = requests_of(events)
            report["exceptions"] = exceptions_of(events)
            site.pages[page] = report
    finally:
        browser.close()
        server.close()
    return site


def exceptions_of(events: list[dict[str, Any]]) -> list[str]:
    """The JavaScript errors among the events: uncaught exceptions and unhandled rejections."""
    return [
        details.get("exception", {}).get("description") or details.get("text", "")
        for details in (
            e["params"]["exceptionDetails"]
            for e in events
            if e["method"] == "Runtime.exceptionThrown"
        )
    ]


def requests_of(events: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The page's HTTP(S) requests: url, status (None when it failed) and the error."""
    requests: dict[str, dict[str, Any]] = {}
    for event in events:
        params = event["params"]
        if event["method"] == "Network.requestWillBeSent":
            url = params["request"]["url"]
            if url.startswith(("http://", "https://")):
                requests[params["requestId"]] = {"url": url, "status": None, "error": ""}
        elif params.get("requestId") in requests:
            if event["method"] == "Network.responseReceived":
                requests[params["requestId"]]["status"] = params["response"]["status"]
            elif event["method"] == "Network.loadingFailed":
                requests[params["requestId"]]["error"] = params["errorText"]
    return list(requests.values())


def failures(found: dict[str, list[str]]) -> str:
    return "\n".join(f"{page}:\n  " + "\n  ".join(items) for page, items in found.items() if items)


# -- the tests --------------------------------------------------------------------------------


def test_every_chapter_is_a_page(site):
    # A build that lost a chapter (or found none) must not pass the other tests vacuously.
    toc = (ROOT / "_toc.yml").read_text(encoding="utf-8")
    chapters = re.findall(r"^\s*(?:root|- file):\s*(\S+)", toc, re.MULTILINE)
    missing = [c for c in chapters if f"{c}.html" not in site.pages]
    assert chapters and not missing, f"chapters without a page: {missing}"


def test_every_page_renders_its_maths(site):
    found: dict[str, list[str]] = {}
    for page, r in site.pages.items():
        problems = [f"not typeset: {t}" for t in r["unrendered"][:5]]
        if len(r["unrendered"]) > 5:
            problems.append(f"... {len(r['unrendered'])} of {r['maths']} maths not typeset")
        problems += [f"TeX error: {e}" for e in r["errors"]]
        problems += [f"raw TeX delimiter in the text: ...{t}..." for t in r["raw"]]
        found[page] = problems
    assert not any(found.values()), "maths not rendered:\n" + failures(found)


def test_no_page_shows_a_python_object_instead_of_its_value(html):
    # a glued Markdown value under the {glue:text} role shows as its repr, not its text
    found = {
        page: sorted(set(re.findall(r"&lt;[\w.]+ object(?: at 0x[0-9a-f]+)?&gt;", text)))
        for page in html_pages(html)
        for text in [(html / page).read_text(encoding="utf-8")]
    }
    assert not any(found.values()), "Python objects in the text:\n" + failures(found)


def test_no_internal_link_is_broken(site, html):
    ids = {page: set(r["ids"]) for page, r in site.pages.items()}
    links = {page: r["links"] for page, r in site.pages.items()}
    links.update({page: [target] for page, target in site.redirects.items()})
    found: dict[str, list[str]] = {}
    for page, hrefs in links.items():
        broken = []
        for link in hrefs:
            if not link.startswith(site.root):
                continue  # another site (not checked: no network) or mailto:
            parts = urlsplit(link)
            target = unquote(parts.path)[1:]
            if target == "" or target.endswith("/"):
                target += "index.html"
            if not (html / target).is_file():
                broken.append(f"{link[len(site.root) :]}: no such file in the build")
            elif parts.fragment and target in ids and unquote(parts.fragment) not in ids[target]:
                broken.append(f"{link[len(site.root) :]}: no such anchor on {target}")
        found[page] = sorted(set(broken))
    assert not any(found.values()), "broken internal links:\n" + failures(found)


def test_every_figure_loads(site):
    found = {
        page: [f"not loaded: {img['src']}" for img in r["images"] if not img["loaded"]]
        for page, r in site.pages.items()
    }
    assert not any(found.values()), "figures that did not load:\n" + failures(found)


def test_every_chapter_offers_its_notebook(site, html):
    # For a class: each chapter's download menu holds the notebook as executed by the build
    # (book/_ext/ipynb_download.py), a valid notebook with its outputs.
    import nbformat

    chapters = [
        f"book/{md.stem}"
        for md in sorted((ROOT / "book").glob("*.md"))
        if "kernelspec:" in md.read_text(encoding="utf-8").split("\n---", 1)[0]
    ]
    assert len(chapters) >= 10
    found: dict[str, list[str]] = {}
    for chapter in chapters:
        wanted = f"_sources/{chapter}.ipynb"
        links = [link for link in site.pages[f"{chapter}.html"]["links"] if link.endswith(wanted)]
        if not links:
            found[chapter] = [f"no link to {wanted} on the page"]
            continue
        notebook = nbformat.read(html / wanted, as_version=4)
        outputs = sum(len(c.get("outputs", [])) for c in notebook.cells if c.cell_type == "code")
        found[chapter] = [] if outputs else [f"{wanted} has no outputs"]
    assert not any(found.values()), "chapters without a notebook download:\n" + failures(found)


def test_pages_need_nothing_outside_the_book(site):
    # Offline reading: every request stays on the local server and finds its file there.
    found: dict[str, list[str]] = {}
    for page, r in site.pages.items():
        found[page] = [
            f"{q['url']}: {q['error'] or q['status']}"
            for q in r["requests"]
            if (not q["url"].startswith(site.root) or q["error"] or (q["status"] or 0) >= 400)
            and q["url"] != site.root + "favicon.ico"  # the browser's own request, not the page's
        ]
    assert not any(found.values()), "requests that failed or left the book:\n" + failures(found)


def test_no_page_raises_a_javascript_error(site):
    found = {
        page: [e for e in r["exceptions"] if e not in KNOWN_SCRIPT_ERRORS]
        for page, r in site.pages.items()
    }
    assert not any(found.values()), "JavaScript errors:\n" + failures(found)


def known_overflows() -> list[tuple[str, str, str, str]]:
    """``KNOWN_OVERFLOWS`` flattened: (page, section, opening line, reason)."""
    return [
        (page, section, opening, why)
        for page, entries in KNOWN_OVERFLOWS.items()
        for (section, opening), why in entries.items()
    ]


def is_known(page: str, overflow: dict[str, Any]) -> bool:
    return (overflow["section"], overflow["opening"]) in KNOWN_OVERFLOWS.get(page, {})


def describe(overflow: dict[str, Any]) -> str:
    o = overflow
    size = f"longest line {o['longest']} characters, about {o['fit']} fit" if o["longest"] else ""
    return (
        f"{o['kind']} in #{o['section']} {o['how']} ({o['content']} px in {o['room']} px"
        f"{'; ' + size if size else ''}): {o['opening']!r}"
    )


def test_no_table_or_code_block_overflows(site):
    found: dict[str, list[str]] = {}
    for page, r in site.pages.items():
        found[page] = [describe(o) for o in r["overflows"] if not is_known(page, o)]
        if r["pageOverflow"]:
            width, room = r["pageOverflow"]
            found[page].append(f"the page itself scrolls sideways: {width} px in {room} px")
    assert not any(found.values()), (
        f"wider than the text column at a {WIDTH} px window (shorten the lines in the chapter; "
        "or, if it must stay, add it with its reason to KNOWN_OVERFLOWS):\n" + failures(found)
    )


@pytest.mark.parametrize(
    ("page", "section", "opening"),
    [
        pytest.param(
            page,
            section,
            opening,
            marks=pytest.mark.xfail(
                strict=True, reason=f"{why} (once it fits, delete it from KNOWN_OVERFLOWS)"
            ),
            id=f"{Path(page).stem}#{section}:{opening}",
        )
        for page, section, opening, why in known_overflows()
    ],
)
def test_known_overflow(site, page, section, opening):
    # Expected to fail while the block is still too wide; passing (the chapter fixed it) fails
    # the run as XPASS(strict) until the entry is removed.
    assert page in site.pages, f"{page} is no longer a page of the book"
    overflows = [
        describe(o)
        for o in site.pages[page]["overflows"]
        if (o["section"], o["opening"]) == (section, opening)
    ]
    assert not overflows, "\n".join(overflows)


# -- figures, tables and equations ------------------------------------------------------------
# On the book of commit e5d2207, before issue 17 fixed them, these checks found 14 captions
# with two numbers ("Fig. 13 Figure 8.1"), 2 equations wider than their column ((3) and (6)),
# 15 figure or table labels out of order (6.K after 6.F, 8.V first, ...), 7 figures without
# a caption of their own (all of chapter 10's), 14 long tables left open (Tables 8.A, 8.G and
# 6.F among them, about 3,000 px each) and 10 printed orderings that were false ("HG 49.0 <
# 11.5 < 12.3", in Tables 6.F and 8.H).

#: A label of the book's own: "Figure 6.1", "Table 6.A" (the paper's are "Fig. 6", "Table II").
OWN_LABEL = re.compile(r"\b(Figure|Table) (\d+)\.([A-Z]+|\d+)\b")
#: Sphinx's own numbering before a caption's own ("Fig. 13 " in "Fig. 13 Figure 8.1").
SPHINX_NUMBER = re.compile(r"^(?:Fig\.|Table|Listing) \d+(?:\.\d+)* (?=(?:Fig\.|Figure|Table) )")
#: A caption's own number at its start: the paper's ("Fig. 5 (a)") or the book's ("Figure 6.1").
CAPTION_NUMBER = re.compile(r"^(?:Fig\. \d+|Figure \d+\.\d+)\b")
#: Tables longer than this (rows, header included) or taller (px) must be folded away.
LONG_TABLE_ROWS, TALL_TABLE_PX = 26, 1500
NUMBER = r"[-−]?\d+(?:,\d{3})*(?:\.\d+)?%?"
ORDERING = re.compile(rf"(?<![\w.,]){NUMBER}(?:\s*[<>]\s*{NUMBER})+(?![\w.])")


def chapter_of(page: str) -> int | None:
    match = re.match(r"(?:.*/)?(\d+)_", page)
    return int(match.group(1)) if match else None


def letters_value(letters: str) -> int:
    """A -> 1, Z -> 26, AA -> 27 (the table letters of paper_numbers._letters)."""
    value = 0
    for ch in letters:
        value = value * 26 + ord(ch) - ord("A") + 1
    return value


def defined_labels(page: dict[str, Any]) -> list[tuple[str, int, str]]:
    """The book's own figure and table labels that a page defines, in the order of the page:
    the label at the start of a caption or a folded table's title, and every label of a
    paragraph's leading bold text ("Figure 10.1 ... and Table 10.A.")."""
    found = []
    for name in page["names"]:
        text = SPHINX_NUMBER.sub("", name["text"])
        if name["kind"] == "strong":
            hits = list(OWN_LABEL.finditer(text))
        else:
            first = OWN_LABEL.match(text)
            hits = [first] if first else []
        found += [(m.group(1), int(m.group(2)), m.group(3)) for m in hits]
    return found


def label_problems(page: str, report: dict[str, Any]) -> list[str]:
    """Labels out of order: on chapter N's page the tables are N.A, N.B, ... and the figures
    N.1, N.2, ... in the order they appear, each once."""
    chapter = chapter_of(page)
    problems: list[str] = []
    expected = {"Table": 1, "Figure": 1}
    for kind, number, mark in defined_labels(report):
        value = letters_value(mark) if kind == "Table" else int(mark)
        name = f"{kind} {number}.{mark}"
        due = _letters(expected[kind]) if kind == "Table" else str(expected[kind])
        if chapter is not None and number != chapter:
            problems.append(f"{name} on the page of chapter {chapter}")
        elif value != expected[kind]:
            problems.append(f"{name} where {kind} {chapter}.{due} comes next")
        expected[kind] = value + 1
    return problems


def _letters(value: int) -> str:
    """1 -> A, 26 -> Z, 27 -> AA (the inverse of :func:`letters_value`)."""
    out = ""
    while value:
        value, r = divmod(value - 1, 26)
        out = chr(ord("A") + r) + out
    return out


def ordering_problems(texts: list[str]) -> list[str]:
    """Every printed chain "a < b < c" (or with ">") whose numbers do not stand in that order."""

    def number(text: str) -> float:
        return float(text.replace("−", "-").replace(",", "").rstrip("%"))

    problems = []
    for text in texts:
        for chain in ORDERING.finditer(text):
            parts = re.split(r"\s*([<>])\s*", chain.group(0))
            values, signs = [number(v) for v in parts[::2]], parts[1::2]
            for a, sign, b in zip(values, signs, values[1:]):
                if not (a < b if sign == "<" else a > b):
                    problems.append(f"{chain.group(0)!r} (in ...{text[:60]}...)")
                    break
    return problems


def test_no_caption_carries_two_numbers(site):
    # Sphinx's book-wide number before the book's own: "Fig. 13 Figure 8.1"
    found = {
        page: [
            f"{c['text']!r}" for c in r["captions"] if c["sphinx"] or SPHINX_NUMBER.match(c["text"])
        ]
        for page, r in site.pages.items()
    }
    count = sum(map(len, found.values()))
    assert not count, f"{count} captions with two numbers:\n" + failures(found)


def test_no_equation_is_wider_than_its_column(site):
    found = {
        page: [f"#{e['where']}: {e['width']} px in {e['room']} px" for e in r["equations"]]
        for page, r in site.pages.items()
    }
    count = sum(map(len, found.values()))
    assert not count, (
        f"{count} equations wider than their column (break them with aligned/split):\n"
        + failures(found)
    )


def test_figure_and_table_letters_run_in_order(site):
    found = {page: label_problems(page, r) for page, r in site.pages.items()}
    count = sum(map(len, found.values()))
    assert not count, f"{count} figure or table labels out of order:\n" + failures(found)


def test_every_figure_has_a_caption_of_its_own(site):
    found: dict[str, list[str]] = {}
    for page, r in site.pages.items():
        found[page] = [
            f"{f['src']}: "
            + (
                f"no caption (after {f['near']!r})"
                if not f["figure"] or not CAPTION_NUMBER.match(SPHINX_NUMBER.sub("", f["caption"]))
                else f"one caption for {f['images']} images"
            )
            for f in r["figures"]
            if not f["figure"]
            or f["images"] > 1
            or not CAPTION_NUMBER.match(SPHINX_NUMBER.sub("", f["caption"]))
        ]
    count = sum(map(len, found.values()))
    assert not count, f"{count} figures without a caption of their own:\n" + failures(found)


def test_long_tables_are_folded(site):
    found = {
        page: [
            f"#{t['section']}: {t['rows']} rows, {t['height']} px: {t['opening'][:40]!r}"
            for t in r["tables"]
            if not t["folded"] and (t["rows"] > LONG_TABLE_ROWS or t["height"] > TALL_TABLE_PX)
        ]
        for page, r in site.pages.items()
        if page.startswith("book/")  # not the index pages that extensions generate
    }
    count = sum(map(len, found.values()))
    assert not count, (
        f"{count} tables of more than {LONG_TABLE_ROWS - 1} rows or {TALL_TABLE_PX} px left "
        "open (fold them in a dropdown):\n" + failures(found)
    )


def test_printed_orderings_hold(site):
    found = {page: ordering_problems(r["orderings"]) for page, r in site.pages.items()}
    count = sum(map(len, found.values()))
    assert not count, f"{count} printed orderings that are false:\n" + failures(found)
