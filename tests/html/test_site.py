"""Browser test of the built book (``make test-html``; collected only with HY51_HTML=1).

Serves ``_build/html`` on 127.0.0.1 from a thread and opens every page in headless
Debian Chromium through Playwright (its bundled driver; no browser download).  Checks:

* every page answers 200 and loads with no console error, no uncaught exception, no
  failed or >= 400 sub-request, and no request off the local server (the book must
  work offline);
* every image has loaded (``naturalWidth > 0``);
* every internal link answers 200 on the local server, and its anchor exists there;
* MathJax typesets the pages that use it, without TeX errors;
* the reproduction table on the landing page has every row of ``REPRODUCTION.md``,
  table by table, with the same statuses.

Without Chromium, Playwright or a built site the tests fail and say why: a browser
test that cannot run must not look like one that passed.
"""

from __future__ import annotations

import functools
import http.server
import importlib.util
import os
import pathlib
import re
import threading
import urllib.error
import urllib.parse
import urllib.request

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SITE = pathlib.Path(os.environ.get("HY51_HTML_DIR", ROOT / "_build" / "html"))
CHROMIUM = os.environ.get("HY51_CHROMIUM", "/usr/bin/chromium")
SCREENSHOTS = os.environ.get("HY51_SCREENSHOTS")      # a directory: save PNGs there
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run"]


def _load_build():
    spec = importlib.util.spec_from_file_location("hy51_docs_build", ROOT / "docs" / "build.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def server():
    if not (SITE / "index.html").is_file():
        pytest.fail(f"no built site at {SITE}: run `make html` first")
    handler = functools.partial(_QuietHandler, directory=str(SITE))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{httpd.server_address[1]}/"
    finally:
        httpd.shutdown()
        httpd.server_close()
        thread.join(timeout=10)


@pytest.fixture(scope="module")
def browser():
    if not (os.path.isfile(CHROMIUM) and os.access(CHROMIUM, os.X_OK)):
        pytest.fail(f"Chromium not found at {CHROMIUM} (set HY51_CHROMIUM, or install "
                    "Debian's package: apt-get install -y chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("Playwright is not installed: pip install -e '.[docs]'")
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        try:
            yield b
        finally:
            b.close()


_IMAGES_JS = """async () => {
  for (const img of document.images) img.loading = 'eager';
  await Promise.all(Array.from(document.images, img => img.complete ? null :
      new Promise(done => { img.addEventListener('load', done);
                            img.addEventListener('error', done); })));
  return Array.from(document.images, img => ({src: img.currentSrc || img.src,
      complete: img.complete, width: img.naturalWidth}));
}"""

_MATH_JS = """async () => {
  if (!document.querySelector('script[src*="mathjax"]')) return null;
  for (let i = 0; i < 200 && !(window.MathJax && MathJax.startup
                                && MathJax.startup.promise); i++)
    await new Promise(r => setTimeout(r, 50));
  if (!(window.MathJax && MathJax.startup)) return {loaded: false};
  await MathJax.startup.promise;
  return {loaded: true,
          typeset: document.querySelectorAll('mjx-container').length,
          errors: document.querySelectorAll('mjx-merror').length,
          sources: document.querySelectorAll('.math').length};
}"""

_LINKS_JS = """() => Array.from(document.querySelectorAll('a[href]'), a => a.href)"""
_IDS_JS = """() => Array.from(document.querySelectorAll('[id], a[name]'),
                               e => e.id || e.getAttribute('name'))"""

_REPRO_JS = """() => Array.from(document.querySelectorAll('div.reproduction table'), t =>
    Array.from(t.querySelectorAll('tbody tr'), tr =>
        Array.from(tr.querySelectorAll('td'), td => td.innerText.trim())))"""


@pytest.fixture(scope="module")
def crawl(server, browser):
    """Visit every HTML page of the site once and record what the checks need."""
    pages = sorted(p.relative_to(SITE).as_posix() for p in SITE.rglob("*.html"))
    context = browser.new_context(viewport={"width": 1280, "height": 900})
    offsite = []

    def route(r):
        if r.request.url.startswith(server) or r.request.url.startswith("data:"):
            r.continue_()
        else:
            offsite.append(r.request.url)
            r.abort()

    context.route("**/*", route)
    result = {}
    for rel in pages:
        page = context.new_page()
        problems = []
        page.on("console", lambda m, p=problems: p.append(f"console {m.type}: {m.text}")
                if m.type == "error" else None)
        page.on("pageerror", lambda e, p=problems: p.append(f"uncaught: {e}"))
        page.on("requestfailed", lambda r, p=problems: p.append(
            f"request failed: {r.url} ({r.failure})"))
        page.on("response", lambda r, p=problems: p.append(
            f"HTTP {r.status}: {r.url}") if r.status >= 400 else None)
        response = page.goto(server + rel, wait_until="load")
        status = response.status if response else None
        images = page.evaluate(_IMAGES_JS)
        math = page.evaluate(_MATH_JS)
        page.wait_for_load_state("networkidle")
        info = {"status": status, "problems": problems, "images": images, "math": math,
                "links": page.evaluate(_LINKS_JS), "ids": set(page.evaluate(_IDS_JS))}
        if rel == "index.html":
            info["reproduction"] = page.evaluate(_REPRO_JS)
        if SCREENSHOTS and rel in ("index.html", "gallery.html", "physics.html"):
            pathlib.Path(SCREENSHOTS).mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(pathlib.Path(SCREENSHOTS) / rel.replace(".html", ".png")),
                            full_page=True)
        result[rel] = info
        page.close()
    context.close()
    return {"pages": result, "offsite": offsite, "base": server}


def test_the_site_has_the_book_pages(crawl):
    pages = crawl["pages"]
    for required in ("index.html", "gallery.html", "physics.html", "sections/index.html",
                     "api/index.html"):
        assert required in pages, f"{required} was not built"
    sections = [p for p in pages if p.startswith("sections/") and p != "sections/index.html"]
    notebooks = sorted(p.stem for p in (ROOT / "results" / "paper" / "notebooks").glob("*.ipynb")
                       if not p.name.startswith("."))     # a run in progress
    assert sorted(pathlib.Path(p).stem for p in sections) == notebooks
    assert any(p.startswith("api/generated/") for p in pages), "no API pages"


def test_every_page_loads_cleanly(crawl):
    bad = [f"{rel}: HTTP {info['status']}" for rel, info in crawl["pages"].items()
           if info["status"] != 200]
    bad += [f"{rel}: {p}" for rel, info in crawl["pages"].items() for p in info["problems"]]
    bad += [f"request off the local server: {u}" for u in crawl["offsite"]]
    assert not bad, f"{len(bad)} problems:\n" + "\n".join(bad)


def test_every_image_has_loaded(crawl):
    n = sum(len(info["images"]) for info in crawl["pages"].values())
    bad = [f"{rel}: {img['src']}" for rel, info in crawl["pages"].items()
           for img in info["images"] if not (img["complete"] and img["width"] > 0)]
    assert not bad, "images not loaded:\n" + "\n".join(bad)
    assert len(crawl["pages"]["gallery.html"]["images"]) >= 9, "the gallery lost figures"
    assert n > 0


def _fetch_ids(url, cache):
    """(HTTP status, ids on the page) of an internal URL without its fragment."""
    if url not in cache:
        try:
            with urllib.request.urlopen(url, timeout=30) as resp:
                body = resp.read().decode("utf-8", "replace")
                cache[url] = (resp.status, set(re.findall(r'\b(?:id|name)="([^"]+)"', body)))
        except urllib.error.HTTPError as exc:
            cache[url] = (exc.code, set())
    return cache[url]


def test_every_internal_link_resolves(crawl):
    base = crawl["base"]
    pages = crawl["pages"]
    cache, bad, n = {}, [], 0
    for rel, info in pages.items():
        for href in info["links"]:
            if not href.startswith(base):
                continue                     # external (not reachable offline) or mailto:
            n += 1
            url, _, frag = href.partition("#")
            target = urllib.parse.unquote(url[len(base):]) or "index.html"
            if target.endswith("/"):
                target += "index.html"
            if target in pages:
                status, ids = pages[target]["status"], pages[target]["ids"]
            else:
                status, ids = _fetch_ids(url, cache)
            if status != 200:
                bad.append(f"{rel}: {href} -> HTTP {status}")
            elif frag and urllib.parse.unquote(frag) not in ids:
                bad.append(f"{rel}: {href} -> no anchor #{frag}")
    assert not bad, f"{len(bad)} broken internal links:\n" + "\n".join(sorted(set(bad)))
    assert n > 100, f"only {n} internal links found"


def test_math_is_typeset(crawl):
    with_math = {rel: info["math"] for rel, info in crawl["pages"].items() if info["math"]}
    assert "physics.html" in with_math, "the physics note loads no MathJax"
    bad = [f"{rel}: {m}" for rel, m in with_math.items()
           if not m["loaded"] or m["errors"] or m["typeset"] < m["sources"]]
    assert not bad, "math not typeset:\n" + "\n".join(bad)
    assert with_math["physics.html"]["typeset"] >= 10


def test_reproduction_table_has_every_row(crawl):
    expected = _load_build()._tables((ROOT / "REPRODUCTION.md").read_text(encoding="utf-8"))
    shown = crawl["pages"]["index.html"].get("reproduction")
    assert shown, "no reproduction table (div.reproduction) on the landing page"
    assert [len(t) for t in shown] == [len(t) for t in expected], \
        "rows per table on the landing page vs REPRODUCTION.md"
    for k, (rows_html, rows_md) in enumerate(zip(shown, expected)):
        for i, (h, m) in enumerate(zip(rows_html, rows_md)):
            assert len(h) == len(m), f"table {k}, row {i}: {len(h)} cells, expected {len(m)}"
            assert h[-1] == m[-1].strip("*`"), f"table {k}, row {i}: {h[-1]!r} != {m[-1]!r}"
