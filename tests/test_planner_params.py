"""Planner parameters: whole numbers written as 1e3 are whole numbers, every numeric
parameter is bounded, and a setting whose build would not fit the machine's memory is
refused before anything is allocated, with the estimate."""

from __future__ import annotations

import dataclasses

import pytest

import mavplan.resources as resources
from mavplan.bench.ompl import OmplParams
from mavplan.cli import main
from mavplan.planners import available, get_planner
from mavplan.planners.base import PlannerError, check_memory, parse_params
from mavplan.planners.prm import PRMPlanner
from mavplan.scenario.files import load_scenario
from mavplan.world.free_space import World


@pytest.fixture(scope="module")
def world():
    return World.from_scenario(load_scenario())


@pytest.mark.parametrize("owner", [*available(), "ompl"])
def test_every_numeric_parameter_has_a_maximum(owner):
    params = OmplParams if owner == "ompl" else get_planner(owner).Params
    for f in dataclasses.fields(params):
        if isinstance(f.default, bool) or f.metadata.get("choices"):
            continue
        if isinstance(f.default, (int, float)) or f.metadata.get("minimum") is not None:
            assert f.metadata.get("maximum") is not None, f"{owner}.{f.name} has no upper bound"


@pytest.mark.parametrize("value, expected", [("1e3", 1000), ("1000", 1000), ("2.5e3", 2500), (1e3, 1000),
                                             ("1E+3", 1000)])
def test_integral_values_are_whole_numbers(value, expected):
    p = parse_params(PRMPlanner, {"nodes": value}, "--param prm")
    assert p.nodes == expected and isinstance(p.nodes, int)


@pytest.mark.parametrize("value, message", [
    ("1.5", "--param prm.nodes: expected a whole number, got 1.5"),
    (1.5, "--param prm.nodes: expected a whole number, got 1.5"),
    ("abc", "--param prm.nodes: expected a whole number, got 'abc'"),
    ("99999999999999999999999", "--param prm.nodes: must be at most 1e+09, got 1e+23"),
    (10 ** 400, "--param prm.nodes: must be at most 1e+09, got 1e+400 (about)"),
    ("1", "--param prm.nodes: must be at least 2, got 1"),
])
def test_bad_whole_numbers(value, message):
    with pytest.raises(PlannerError) as exc:
        parse_params(PRMPlanner, {"nodes": value}, "--param prm")
    assert str(exc.value) == message


def test_float_parameters_must_be_finite_and_bounded():
    with pytest.raises(PlannerError, match=r"max_edge: expected a finite number, got inf"):
        parse_params(PRMPlanner, {"max_edge": "1e400"}, "p")
    with pytest.raises(PlannerError, match=r"max_edge: must be at most 1000000, got 1e\+07"):
        parse_params(PRMPlanner, {"max_edge": 1e7}, "p")
    assert parse_params(PRMPlanner, {"max_edge": "2.5"}, "p").max_edge == 2.5


def test_ompl_milestones_are_whole_numbers():
    from mavplan.bench.ompl import _ParamsOwner

    assert parse_params(_ParamsOwner("ompl:PRM"), {"milestones": "1e3"}, "p").milestones == 1000


def test_memory_estimate_refuses_what_does_not_fit(world, monkeypatch):
    monkeypatch.setattr(resources, "available_memory", lambda: 1 << 30)  # a 1 GB machine
    params = parse_params(PRMPlanner, {"nodes": 1_000_000}, "p")
    with pytest.raises(PlannerError) as exc:
        check_memory(PRMPlanner, params, world, "--param prm")
    text = str(exc.value)
    estimate = PRMPlanner.memory_estimate(params, world)
    assert text.startswith("--param prm: nodes=1000000 (with expand=0.25 and neighbors=15) needs about 2.09 GB of "
                           "memory, more than the 819 MB a build may use here (80% of the 1 GB this machine has "
                           "available); about ")
    fit = estimate.fitting(int(0.8 * (1 << 30)))
    assert text.endswith(f"about {fit:,} nodes would fit")
    check_memory(PRMPlanner, parse_params(PRMPlanner, {"nodes": fit}, "p"), world, "--param prm")  # and it does
    with pytest.raises(PlannerError, match="needs about"):
        check_memory(PRMPlanner, parse_params(PRMPlanner, {"nodes": fit + 2000}, "p"), world, "--param prm")


def test_memory_grows_with_neighbours_and_expansion(world):
    small = PRMPlanner.memory_estimate(parse_params(PRMPlanner, {"nodes": 10_000}, "p"), world).bytes
    wide = PRMPlanner.memory_estimate(parse_params(PRMPlanner, {"nodes": 10_000, "neighbors": 60}, "p"), world).bytes
    grown = PRMPlanner.memory_estimate(parse_params(PRMPlanner, {"nodes": 10_000, "expand": 2}, "p"), world).bytes
    assert wide == pytest.approx(small * 61 / 16) and grown == pytest.approx(small * 4)


def test_boundary_voronoi_sites_are_counted_from_the_outlines(world, monkeypatch):
    voronoi = get_planner("voronoi")
    monkeypatch.setattr(resources, "available_memory", lambda: 1 << 30)
    params = parse_params(voronoi, {"sites": "boundary", "spacing": 1e-3}, "p")
    with pytest.raises(PlannerError, match=r"sites=boundary with spacing=0.001 m \([\d,]+ sites\) needs about"):
        check_memory(voronoi, params, world, "planners.voronoi")


def test_from_dict_checks_memory_too(world, monkeypatch):
    """bench and export build planners through from_dict: the same check applies there."""
    monkeypatch.setattr(resources, "available_memory", lambda: 1 << 28)
    with pytest.raises(PlannerError, match="needs about"):
        PRMPlanner.from_dict(world, {"nodes": 1_000_000})


def test_plan_refuses_a_huge_roadmap_with_the_estimate(tmp_path, capsys):
    code = main(["plan", "--param", "prm.nodes=100000000", "--out", str(tmp_path / "o"), "--no-figures"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert err.startswith("mavplan: error: --param prm: nodes=100000000 (with expand=0.25 and neighbors=15) needs "
                          "about 209 GB of memory, more than the ")
    assert not (tmp_path / "o").exists()


def test_a_scenario_setting_names_the_scenario(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(resources, "available_memory", lambda: 1 << 28)
    scen = tmp_path / "s.yaml"
    scen.write_text("origin: {lat: 0, lon: 0}\narea: [[0,0],[100,0],[100,100],[0,100]]\nvehicle: {wingspan: 2}\n"
                    "queries: [{start: [10, 10], goal: [90, 90]}]\nplanners: {prm: {nodes: 1e6}}\n")
    assert main(["plan", str(scen), "--out", str(tmp_path / "o"), "--no-figures"]) == 2
    assert capsys.readouterr().err.startswith(f"mavplan: error: {scen}: planners.prm: nodes=1000000 ")
