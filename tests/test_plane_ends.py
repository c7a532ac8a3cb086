"""`mavplan plan` for a plane on every map in missions/: the default end never fails where a
path exists (a loiter circle that is not free round the goal moves beside it, else the flight
lands), and an end asked for is kept."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from mavplan.cli import main
from mavplan.scenario.legs import LegSettings
from mavplan.mission.plane_ends import settle_default_end
from mavplan.scenario.files import load_scenario
from mavplan.world.free_space import World

MISSIONS = Path(__file__).resolve().parent.parent / "missions"


def as_plane(name: str, folder: Path) -> Path:
    doc = yaml.safe_load((MISSIONS / name).read_text())
    doc.setdefault("vehicle", {})["type"] = "plane"
    if doc.pop("fleet", None) is not None:  # a fleet is planned for multicopters only: its queries, one plane
        doc.pop("separation", None)
    out = folder / name
    out.write_text(yaml.safe_dump(doc))
    for extra in MISSIONS.glob("*.geojson"):
        (folder / extra.name).write_text(extra.read_text())
    return out


@pytest.mark.parametrize("name", sorted(p.name for p in MISSIONS.glob("*.yaml")))
def test_plan_for_a_plane_exits_0_on_every_map_with_its_default_end(name, tmp_path, capsys):
    path = as_plane(name, tmp_path)
    code = main(["plan", str(path), "--out", str(tmp_path / "out"), "--no-figures", "--formats", "plan", "-q"])
    assert code == 0, capsys.readouterr().err[-2000:]


def test_a_default_loiter_that_is_not_free_moves_beside_the_goal_and_an_asked_one_stays(tmp_path):
    paper = load_scenario(as_plane("paper.yaml", tmp_path))
    world = World.from_scenario(paper)
    goal = np.asarray(paper.queries[1].goal, float)  # 2.83 m from an obstacle
    path = np.array([goal - [30.0, 0.0], goal])
    last = LegSettings(altitude=20.0, speed=5.0, end="loiter", loiter_radius=3.8, end_default=True)
    moved, note = settle_default_end(world, path, last, paper.vehicle)
    assert note and moved.loiter_center is not None
    centre = np.asarray(moved.loiter_center)
    assert np.hypot(*(centre - goal)) == pytest.approx(3.8) and abs(np.dot(centre - goal, [1.0, 0.0])) < 1e-9
    t = np.linspace(0, 2 * np.pi, 73)
    assert world.path_free(centre + 3.8 * np.c_[np.cos(t), np.sin(t)])
    asked = LegSettings(altitude=20.0, speed=5.0, end="loiter", loiter_radius=3.8, end_default=False)
    assert settle_default_end(world, path, asked, paper.vehicle) == (asked, None)
