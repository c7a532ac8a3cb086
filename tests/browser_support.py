"""Headless Chromium for the tests and benchmarks of mavplan's HTML pages.

``find_chromium()`` finds the browser (Debian's ``chromium`` package, or Chrome), or gives
None; ``load(browser, page, screenshot)`` opens a page as a user would (its scripts run),
saves a screenshot and returns the DOM as the scripts left it (``--dump-dom``), which
``read_dom`` turns into what the page shows: its layers, queries, paths and waypoints.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path

CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
TIMEOUT_S = 90.0


def find_chromium() -> str | None:
    for name in CANDIDATES:
        found = shutil.which(name)
        if found:
            return found
    return None


def _run(browser: str, args: list[str], profile: str) -> subprocess.CompletedProcess:
    # --no-sandbox: the test machines run as root, where Chromium's sandbox refuses to start
    cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--hide-scrollbars",
           "--disable-extensions", f"--user-data-dir={profile}", *args]
    env = dict(os.environ, HOME=profile)
    return subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT_S, env=env)


def load(browser: str, page: Path, screenshot: Path | None = None, fragment: str = "",
         size: tuple[int, int] = (1400, 900)) -> str:
    """The page's DOM after its scripts ran (and a screenshot, if asked for)."""
    url = Path(page).resolve().as_uri() + (f"#{fragment}" if fragment else "")
    with tempfile.TemporaryDirectory(prefix="mavplan-chromium-") as profile:
        if screenshot is not None:
            shot = _run(browser, [f"--window-size={size[0]},{size[1]}", f"--screenshot={screenshot}", url], profile)
            if not Path(screenshot).exists():
                raise RuntimeError(f"chromium wrote no screenshot: {shot.stderr[-500:]}")
        dom = _run(browser, ["--virtual-time-budget=2000", "--dump-dom", url], profile)
    if dom.returncode != 0 or "<html" not in dom.stdout:
        raise RuntimeError(f"chromium did not load {url}: {dom.stderr[-500:]}")
    return dom.stdout


@dataclass
class Page:
    """What a dumped DOM holds, in mavplan's data attributes."""

    ready: bool = False
    layers: dict[str, bool] = field(default_factory=dict)  # name -> shown
    toggles: list[str] = field(default_factory=list)
    queries: list[int] = field(default_factory=list)
    paths: dict[tuple[str, int], list[int]] = field(default_factory=dict)  # (planner, query) -> waypoint seqs
    path_colours: set[str] = field(default_factory=set)


class _Reader(HTMLParser):
    def __init__(self):
        super().__init__()
        self.page = Page()
        self.path: tuple[str, int] | None = None
        self.depth = 0

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if self.path is not None:
            self.depth += 1
        if tag == "svg" and a.get("id") == "map":
            self.page.ready = a.get("data-ready") == "1"
        if "data-layer" in a:
            style = (a.get("style") or "").replace(" ", "")
            self.page.layers[a["data-layer"]] = "display:none" not in style
        if "data-layer-toggle" in a:
            self.page.toggles.append(a["data-layer-toggle"])
        kind = a.get("data-kind")
        if kind == "query":
            self.page.queries.append(int(a["data-query"]))
        elif kind == "path":
            self.path = (a["data-planner"], int(a["data-query"]))
            self.page.paths[self.path] = []
            self.depth = 0
        elif kind == "waypoint" and self.path is not None:
            self.page.paths[self.path].append(int(a["data-seq"]))
        if tag == "polyline" and self.path is not None and "smoothed" in (a.get("class") or ""):
            self.page.path_colours.add(a.get("stroke", ""))

    def handle_endtag(self, tag):
        if self.path is not None:
            if self.depth == 0 and tag == "g":
                self.path = None
            else:
                self.depth -= 1

    def handle_startendtag(self, tag, attrs):
        self.handle_starttag(tag, attrs)
        if self.path is not None:
            self.depth -= 1


def read_dom(dom: str) -> Page:
    reader = _Reader()
    reader.feed(dom)
    return reader.page


__all__ = ["find_chromium", "load", "read_dom", "Page"]
