"""Defaults that never refuse a valid scenario: every map in missions/, with its own wingspan
and with 0.5, 1.5, 2 and 5 m, plans with `mavplan plan FILE --planner P` alone (figures off,
output to a temporary directory). The only refusals allowed are the scenario's own: a start or
goal within the grown obstacles (`mavplan check` refuses it too, exit 2) or no path at all at
that wingspan (exit 3, every failure "unreachable"). benchmarks/bench_defaults.py runs the same
over the generated maps too, as processes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from mavplan.cli import main

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
WINGSPANS = (None, 0.5, 1.5, 2.0, 5.0)
# Every planner on each map as written (the maze's 43 obstacles and 6.5 m gap: the exact planner
# alone); the other wingspans with the exact planner, which answers for whether a path exists
# (benchmarks/bench_defaults.py runs every planner at every wingspan, as processes).
PLANNERS = {"maze": "visibility", "fleet": "visibility"}  # (a fleet is planned with one planner)


def _variant(tmp_path: Path, name: str, wingspan: float | None) -> Path:
    doc = yaml.safe_load((MISSIONS / f"{name}.yaml").read_text())
    if wingspan is not None:
        doc["vehicle"]["wingspan"] = wingspan
    for ob in doc.get("obstacles", []):
        if "geojson" in ob:
            ob["geojson"] = str(MISSIONS / ob["geojson"])
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.mark.parametrize("wingspan", WINGSPANS, ids=lambda w: "file" if w is None else f"w{w:g}")
@pytest.mark.parametrize("name", sorted(p.stem for p in MISSIONS.glob("*.yaml")))
def test_every_map_plans_with_the_defaults(name, wingspan, tmp_path, capsys):
    scenario = _variant(tmp_path, name, wingspan)
    out = tmp_path / "out"
    planner = PLANNERS.get(name, "all") if wingspan is None else "visibility"
    doc = yaml.safe_load(scenario.read_text())
    survey = "surveys" in doc and not doc.get("queries")  # plan plans its surveys, as mavplan survey does
    code = main(["plan", str(scenario), "--planner", planner, "--no-figures", "--out", str(out)])
    err = capsys.readouterr().err
    assert "internal error" not in err and "Traceback" not in err
    if code == 2:  # only a scenario that is itself invalid at this wingspan
        assert main(["check", str(scenario)]) == 2, err
        assert wingspan is not None, f"{name} as written is refused: {err}"
        return
    doc = json.loads((out / "result.json").read_text())
    if code == 3:
        reasons = {r["no_path_reason"] for r in doc["results"] if not r["found"]}
        assert reasons == {"unreachable"}, err
        assert wingspan is not None, f"{name} as written has no path: {err}"
        return
    assert code == 0, err
    if survey:
        for entry in doc["surveys"]:
            assert entry["coverage"] >= 0.98 and entry["min_clearance_m"] >= entry["wingspan_m"] - 1e-6, entry["name"]
            assert 0 < entry["fence"]["margin_m"] <= 2.0
        return
    assert all(r["found"] for r in doc["results"])
    assert 0 < doc["fence"]["margin_m"] <= 2.0 and doc["fence"]["margin"] == "auto"
    if (wingspan or 2.0) >= 2.0:
        assert doc["fence"]["margin_m"] == 2.0  # the plan keeps the wingspan, so 2 m fits
