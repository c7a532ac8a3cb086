"""Defaults that never refuse a valid scenario: `mavplan plan FILE --planner P`, nothing else.

Every map in missions/, the generated maps the other benchmarks use (bench_cli's 150 and 500
obstacles, bench_fence's 300 buildings, bench_roadmaps' hard maps), each as written and with
its wingspan set to 0.5, 1.5, 2 and 5 m, planned by every planner. Each run is a process in a
fresh directory, as a user runs it. A run passes when it exits 0, or when the map really has
no answer: exit 3 with every failed query's `no_path_reason` "unreachable" (no path exists at
that wingspan), or exit 2 where `mavplan check` refuses the scenario itself (a start or goal
within the grown obstacles). Anything else (exit 2 from a fence or mission that a default
could not fit, exit 3 from a planner that missed a path, exit 1) fails.

    python benchmarks/bench_defaults.py [--quick] [--planners prm,voronoi,visibility]

--quick: the missions/ maps and the hard maps' seed 0 only.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

WINGSPANS = (None, 0.5, 1.5, 2.0, 5.0)  # None: as the file has it


def maps(quick: bool) -> list[tuple[str, dict, Path]]:
    """(label, document, directory its relative paths are read from)."""
    from mavplan.scenario.generate import generate_document
    from mavplan.scenario.hardmaps import HARD_KINDS, hard_document

    out = []
    for path in sorted((ROOT / "missions").glob("*.yaml")):
        out.append((path.stem, yaml.safe_load(path.read_text()), path.parent))
    for kind in HARD_KINDS:
        for seed in (0,) if quick else (0, 1, 2):
            out.append((f"{kind}-s{seed}", hard_document(kind, seed), ROOT))
    if not quick:
        out.append(("random-150x1000", generate_document(150, 1000.0, 5, 0), ROOT))
        out.append(("random-500x2000", generate_document(500, 2000.0, 5, 0), ROOT))
        out.append(("buildings-300", generate_document(300, 600.0, 1, 0, shapes="rectangles"), ROOT))
    return out


def run(label: str, doc: dict, base: Path, wingspan: float | None, planner: str, work: Path) -> dict:
    doc = json.loads(json.dumps(doc))
    if wingspan is not None:
        doc["vehicle"]["wingspan"] = wingspan
    for ob in doc.get("obstacles", []):  # a GeoJSON file named relative to the scenario
        if "geojson" in ob:
            ob["geojson"] = str((base / ob["geojson"]).resolve())
    name = f"{label}-w{wingspan if wingspan is not None else 'file'}"
    scenario = work / f"{name}.yaml"
    scenario.write_text(yaml.safe_dump(doc))
    cwd = work / f"{name}-{planner}"
    cwd.mkdir()
    t = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "mavplan", "plan", str(scenario), "--planner", planner], cwd=cwd,
                       capture_output=True, text=True)
    elapsed = time.perf_counter() - t
    verdict, why = "FAIL", p.stderr.strip().splitlines()[-1] if p.stderr.strip() else ""
    if p.returncode == 0:
        verdict, why = "ok", ""
    elif p.returncode == 3:
        results = list((cwd / "out").glob("*/result.json"))
        doc_out = json.loads(results[0].read_text()) if results else {"results": []}
        reasons = {r.get("no_path_reason") for r in doc_out["results"] if not r.get("found")}
        if reasons == {"unreachable"}:
            verdict, why = "no path exists", ""
    elif p.returncode == 2:
        check = subprocess.run([sys.executable, "-m", "mavplan", "check", str(scenario)], capture_output=True,
                               text=True)
        if check.returncode == 2:
            verdict, why = "invalid at this wingspan", check.stderr.strip().splitlines()[-1]
    return {"map": label, "wingspan": wingspan, "planner": planner, "exit": p.returncode, "verdict": verdict,
            "why": why, "s": elapsed}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--planners", default="prm,voronoi,visibility")
    args = parser.parse_args()
    planners = args.planners.split(",")
    rows = []
    with tempfile.TemporaryDirectory(prefix="mavplan-defaults-") as tmp:
        for label, doc, base in maps(args.quick):
            for wingspan in WINGSPANS:
                for planner in planners:
                    r = run(label, doc, base, wingspan, planner, Path(tmp))
                    rows.append(r)
                    w = "file" if wingspan is None else f"{wingspan:g}"
                    print(f"{label:<18} w={w:<5} {planner:<10} exit {r['exit']}  {r['s']:6.1f} s  {r['verdict']}"
                          + (f": {r['why']}" if r["why"] else ""), flush=True)
    failed = [r for r in rows if r["verdict"] == "FAIL"]
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["verdict"]] = counts.get(r["verdict"], 0) + 1
    print(f"{len(rows)} runs: " + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())))
    print("PASS" if not failed else f"FAIL: {len(failed)} runs refused a scenario that has an answer")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
