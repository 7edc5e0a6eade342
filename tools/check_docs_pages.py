"""Check every page of the built documentation in headless Chromium, at a laptop's and a phone's width.

    sphinx-build -W -b html docs docs/_build/html
    python tools/check_docs_pages.py docs/_build/html --screenshots /tmp/docs-shots

For each page and each width (1366 and 390 CSS pixels by default) it loads the page in one
headless Chromium (driven over the DevTools protocol on a pipe: the standard library only), and
checks that

* nothing scrolls sideways: ``document.documentElement.scrollWidth <= innerWidth``;
* every image loaded (``complete`` and a natural width > 0);
* every link to a page of the build leads to a file that exists, and its ``#anchor`` to an id on it
  (links to other sites are counted, not followed: the check needs no network);
* at the phone's width the navigation is reachable: a visible button opens the sidebar.

With ``--screenshots DIR`` it saves ``DIR/<page>-<width>.png`` (the top ``--shot-height`` pixels of
the page).  It prints one line per problem and exits 1 if there is any, 0 otherwise.  Chromium is
Debian's ``chromium`` (``--chromium PATH`` for another).
"""

from __future__ import annotations

import argparse
import base64
import json
import os
import pathlib
import re
import shutil
import subprocess
import sys
import time
import urllib.parse

WIDTHS = (1366, 390)

MEASURE = r"""(() => {
  const doc = document.documentElement;
  const wide = [];
  if (doc.scrollWidth > window.innerWidth) {
    for (const el of document.querySelectorAll('body *')) {
      const r = el.getBoundingClientRect();
      if (r.right > window.innerWidth + 1 && r.width > 0 && getComputedStyle(el).position !== 'fixed') {
        wide.push(el.tagName.toLowerCase() + (el.id ? '#' + el.id : '') +
                  (el.className && typeof el.className === 'string' ? '.' + el.className.split(' ')[0] : ''));
        if (wide.length >= 5) break;
      }
    }
  }
  const broken = Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src);
  const links = Array.from(document.querySelectorAll('a[href]')).map(a => a.getAttribute('href'));
  const toggle = document.querySelector('.primary-toggle, label.sidebar-toggle, button.sidebar-toggle');
  const visible = !!toggle && toggle.getClientRects().length > 0 && getComputedStyle(toggle).visibility !== 'hidden';
  return {scrollWidth: doc.scrollWidth, innerWidth: window.innerWidth, wide, broken, links,
          navToggle: visible, height: doc.scrollHeight};
})()"""


class Chromium:
    """One headless Chromium, driven over ``--remote-debugging-pipe`` (fds 3 and 4, NUL-terminated JSON)."""

    def __init__(self, executable: str) -> None:
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()

        def wire():  # in the child: the protocol's fds 3 (commands in) and 4 (replies out)
            os.dup2(to_browser_r, 3)
            os.dup2(from_browser_w, 4)

        self.process = subprocess.Popen(
            [executable, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
             "--remote-debugging-pipe", "--no-first-run", "--mute-audio", "about:blank"],
            # fds are closed after preexec_fn runs: keep 3 and 4 (the dup'ed ends) open too
            pass_fds=tuple(sorted({3, 4, to_browser_r, from_browser_w})), preexec_fn=wire,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._buffer = b""
        self._id = 0
        self.events: list[dict] = []
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        self.session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        self.call("Page.enable", session=True)
        self.call("Runtime.enable", session=True)

    def _read(self) -> dict:
        while b"\0" not in self._buffer:
            chunk = os.read(self._from_browser, 1 << 16)
            if not chunk:
                raise RuntimeError("chromium closed the DevTools pipe")
            self._buffer += chunk
        message, _, self._buffer = self._buffer.partition(b"\0")
        return json.loads(message)

    def call(self, method: str, params: dict | None = None, *, session: bool = False) -> dict:
        self._id += 1
        message = {"id": self._id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = self.session
        os.write(self._to_browser, json.dumps(message).encode() + b"\0")
        while True:
            reply = self._read()
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def wait_for(self, event: str, timeout: float = 30.0) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for i, message in enumerate(self.events):
                if message.get("method") == event:
                    del self.events[: i + 1]
                    return
            self.events.append(self._read())
        raise TimeoutError(event)

    def load(self, url: str, width: int, height: int = 900) -> None:
        self.call("Emulation.setDeviceMetricsOverride",
                  {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": width < 600}, session=True)
        self.events.clear()
        self.call("Page.navigate", {"url": url}, session=True)
        self.wait_for("Page.loadEventFired")
        # fonts, MathJax and the theme's scripts settle after load
        self.call("Runtime.evaluate", {"expression": "new Promise(r => setTimeout(r, 300))", "awaitPromise": True},
                  session=True)

    def evaluate(self, expression: str):
        result = self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True}, session=True)
        return result["result"].get("value")

    def screenshot(self, path: pathlib.Path, width: int, height: int) -> None:
        shot = self.call("Page.captureScreenshot", {
            "format": "png", "captureBeyondViewport": True,
            "clip": {"x": 0, "y": 0, "width": width, "height": height, "scale": 1}}, session=True)
        path.write_bytes(base64.b64decode(shot["data"]))

    def close(self) -> None:
        try:
            self.call("Browser.close")
        except Exception:
            pass
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.process.kill()
        os.close(self._to_browser)
        os.close(self._from_browser)


_IDS = {}


def _ids(path: pathlib.Path) -> set[str]:
    if path not in _IDS:
        text = path.read_text(encoding="utf-8", errors="replace")
        _IDS[path] = set(re.findall(r"""\bid=["']([^"']+)["']""", text)) | set(
            re.findall(r"""\bname=["']([^"']+)["']""", text))
    return _IDS[path]


def check_link(page: pathlib.Path, href: str, root: pathlib.Path) -> str | None:
    """What is wrong with a link of ``page`` (None when it is fine or leaves the build)."""
    parts = urllib.parse.urlsplit(href)
    if parts.scheme in ("http", "https", "mailto", "data", "javascript") or parts.netloc:
        return None
    target = page if not parts.path else (page.parent / urllib.parse.unquote(parts.path)).resolve()
    if parts.path.endswith("/") or target.is_dir():
        target = target / "index.html"
    if not target.exists():
        return f"broken link {href!r} (no {target.relative_to(root) if target.is_relative_to(root) else target})"
    if parts.fragment and target.suffix == ".html" and urllib.parse.unquote(parts.fragment) not in _ids(target):
        return f"broken anchor {href!r}"
    return None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("html", type=pathlib.Path, help="the built HTML folder (sphinx-build -b html ... OUT)")
    parser.add_argument("--screenshots", type=pathlib.Path, help="save a PNG of each page at each width here")
    parser.add_argument("--widths", default=",".join(map(str, WIDTHS)), help="CSS widths, comma separated")
    parser.add_argument("--shot-height", type=int, default=1600, help="pixels of each screenshot from the top")
    parser.add_argument("--chromium", default=shutil.which("chromium") or shutil.which("chromium-browser")
                        or "chromium", help="the browser")
    parser.add_argument("--pages", default="", help="only pages whose path contains this text")
    args = parser.parse_args(argv)
    root = args.html.resolve()
    widths = [int(w) for w in args.widths.split(",")]
    skip = ("_static", "_sources", "_modules", "_downloads", "_images", "genindex", "search.html", "py-modindex")
    pages = sorted(p for p in root.rglob("*.html")
                   if not any(part in str(p.relative_to(root)) for part in skip) and args.pages in str(p))
    if args.screenshots:
        args.screenshots.mkdir(parents=True, exist_ok=True)
    problems: list[str] = []
    external = 0
    browser = Chromium(args.chromium)
    started = time.monotonic()
    try:
        for page in pages:
            name = str(page.relative_to(root))
            for width in widths:
                browser.load(page.as_uri(), width)
                seen = browser.evaluate(MEASURE)
                if seen["scrollWidth"] > seen["innerWidth"]:
                    problems.append(f"{name} @ {width}px: scrolls sideways, {seen['scrollWidth']} > "
                                    f"{seen['innerWidth']} px (too wide: {', '.join(seen['wide']) or '?'})")
                for src in seen["broken"]:
                    problems.append(f"{name} @ {width}px: broken image {src}")
                if width < 600 and not seen["navToggle"]:
                    problems.append(f"{name} @ {width}px: no visible button opens the navigation")
                if width == widths[0]:
                    for href in seen["links"]:
                        if urllib.parse.urlsplit(href).scheme in ("http", "https"):
                            external += 1
                        wrong = check_link(page, href, root)
                        if wrong:
                            problems.append(f"{name}: {wrong}")
                if args.screenshots:
                    shot = args.screenshots / f"{name.replace('/', '_').removesuffix('.html')}-{width}.png"
                    browser.screenshot(shot, width, min(seen["height"], args.shot_height))
    finally:
        browser.close()
    for line in dict.fromkeys(problems):
        print(line)
    print(f"checked {len(pages)} pages at {', '.join(f'{w} px' for w in widths)} in "
          f"{time.monotonic() - started:.0f} s: {len(set(problems))} problem(s); "
          f"{external} links to other sites not followed", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
