"""The HTML view (`plan --formats html`, `show -o FILE.html`), in a real browser.

Headless Chromium (Debian's ``chromium`` package) loads the page, runs its scripts and takes a
screenshot; the tests read the DOM the scripts leave. Without Chromium these tests skip and
say so; the checks of the file itself run anyway.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from pymavlink import mavutil

from browser_support import find_chromium, load, read_dom
from cli_run import mavplan
from mavplan.formats.qgc_plan import read_plan

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
M = mavutil.mavlink
CHROMIUM = find_chromium()
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium not found (Debian: apt-get install "
                                                              "chromium; .ci/run installs it where it can)")


@pytest.fixture(scope="module")
def paper_plan(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("paper")
    proc = mavplan("plan", "--planner", "all", "--formats", "html,plan", "--no-figures", "--out", out)
    assert proc.returncode == 0, proc.stderr
    return out


def test_the_page_needs_no_network(paper_plan):
    text = (paper_plan / "plan.html").read_text()
    urls = set(re.findall(r"https?://[^\s\"'<>)]+", text))
    assert urls <= {"http://www.w3.org/2000/svg"}, urls  # the SVG namespace is a name, not a fetch
    assert "<script src" not in text and "<link" not in text and "<img" not in text
    assert "<svg" in text and "data-layer-toggle" in text


def test_pointer_latitude_longitude_fit_matches_pyproj():
    from mavplan.figures.html import latlon_fit
    from mavplan.scenario.files import load_scenario

    for name in ("paper.yaml", "city.yaml", "plane.yaml"):
        s = load_scenario(MISSIONS / name)
        fit = latlon_fit(s, s.area_polygon.bounds)
        # evaluate the page's polynomial here, at points of our own
        rng = np.random.default_rng(1)
        lo, hi = np.asarray(s.area_polygon.bounds[:2]), np.asarray(s.area_polygon.bounds[2:])
        xy = rng.uniform(lo, hi, (50, 2))
        u = (xy[:, 0] - fit["c"][0]) / fit["s"][0]
        v = (xy[:, 1] - fit["c"][1]) / fit["s"][1]
        terms = np.stack([u ** i * v ** j for i, j in fit["terms"]], axis=1)
        lat, lon = s.frame.to_geodetic(xy)
        assert np.abs(terms @ fit["lat"] - lat).max() < 1e-7  # about a centimetre
        assert np.abs(terms @ fit["lon"] - lon).max() < 1e-7


@needs_chromium
def test_chromium_shows_every_planners_paths_with_their_mission_seq_numbers(paper_plan, tmp_path):
    shot = tmp_path / "shot.png"
    page = read_dom(load(CHROMIUM, paper_plan / "plan.html", shot))
    assert page.ready  # the page's script ran to its end
    assert sorted(set(page.queries)) == [0, 1, 2, 3, 4]
    doc = json.loads((paper_plan / "result.json").read_text())
    for r in doc["results"]:
        key = (r["planner"], r["query"])
        assert key in page.paths, key
        seqs = page.paths[key]
        assert len(seqs) == len(r["smoothed"])
        mission = read_plan(paper_plan / f"{r['planner']}_q{r['query']}.plan")
        waypoints = [it.seq for it in mission.mission if it.command == M.MAV_CMD_NAV_WAYPOINT and it.seq > 0]
        assert seqs == waypoints[:len(seqs)]  # then the path back before RTL, where there is one
    assert {p for p, _ in page.paths} == {"prm", "voronoi", "visibility"}
    assert {"raw", "grown", "fence", "queries", "planner:prm", "planner:voronoi", "planner:visibility"} <= \
        set(page.toggles)
    # the screenshot shows the obstacles and the paths
    px = np.asarray(Image.open(shot).convert("RGB")).reshape(-1, 3).astype(int)
    assert np.sum(np.all(np.abs(px - (139, 26, 26)) < 12, axis=1)) > 5000  # the raw obstacles' red
    for colour in page.path_colours:
        rgb = np.array([int(colour[k:k + 2], 16) for k in (1, 3, 5)])
        assert np.sum(np.all(np.abs(px - rgb) < 16, axis=1)) > 200, colour


@needs_chromium
def test_layers_switch_off(paper_plan, tmp_path):
    """The page's own switch code hides the layers a #hide= fragment names."""
    shown = read_dom(load(CHROMIUM, paper_plan / "plan.html"))
    hidden = read_dom(load(CHROMIUM, paper_plan / "plan.html", fragment="hide=raw,grown,planner:prm"))
    assert shown.layers["raw"] and shown.layers["grown"] and shown.layers["planner:prm"]
    assert not hidden.layers["raw"] and not hidden.layers["grown"] and not hidden.layers["planner:prm"]
    assert hidden.layers["planner:voronoi"] and hidden.layers["queries"]
    # ... and the screenshot no longer shows the obstacles' red
    shot = tmp_path / "hidden.png"
    load(CHROMIUM, paper_plan / "plan.html", shot, fragment="hide=raw,grown,fence")
    px = np.asarray(Image.open(shot).convert("RGB")).reshape(-1, 3).astype(int)
    assert np.sum(np.all(np.abs(px - (139, 26, 26)) < 12, axis=1)) < 50


@needs_chromium
def test_show_html_of_a_map_with_heights(tmp_path):
    out = tmp_path / "city.html"
    proc = mavplan("show", MISSIONS / "city.yaml", "-o", out)
    assert proc.returncode == 0, proc.stderr
    page = read_dom(load(CHROMIUM, out))
    assert page.ready and page.layers.get("overflown") and "rally" in page.toggles
    assert sorted(page.queries) == [0, 1, 2, 3, 4] and not page.paths
