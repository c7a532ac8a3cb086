"""The layout shows the pipeline: one package per stage, imports only from earlier stages (or
within one), no import cycle, no module over 500 lines, few modules loose at the root.

Imports are read with ast from every module, those inside functions included (a lazy import is
still a dependency); those under ``if TYPE_CHECKING:`` are left out (annotations only).
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "mavplan"
# The stages in the order data flows; a module may import from its own stage and earlier ones.
# The root's shared modules come first; the command line last.
STAGES = ("<root>", "scenario", "world", "planners", "planning", "mission", "formats", "mavlink", "figures", "fly",
          "bench", "commands", "<cli>")
ROOT_MODULES = {"__init__", "atomic", "autopilots", "dialect", "errors", "frame", "humanize", "outputset", "progress",
                "resources"}
CLI_MODULES = {"cli", "__main__"}
MAX_LINES = 500
MAX_LOOSE = 12


def module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def stage_of(name: str) -> str:
    parts = name.split(".")
    if len(parts) == 1:
        return "<root>"
    if len(parts) == 2 and parts[1] in CLI_MODULES:
        return "<cli>"
    if len(parts) == 2 and parts[1] in ROOT_MODULES:
        return "<root>"
    return parts[1]


def _resolve(name: str, node: ast.ImportFrom) -> str:
    """The absolute module of a relative ``from . import x``."""
    base = name.split(".")
    if MODULES[name].name != "__init__.py":
        base = base[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports_of(name: str) -> set[str]:
    return imports_in(MODULES[name].read_text(), name)


def imports_in(source: str, name: str) -> set[str]:
    """The mavplan modules that the source of module ``name`` imports (a name imported from a
    package counts as its submodule when there is one)."""
    tree = ast.parse(source)
    typing_only: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            typing_only.update(id(n) for sub in node.body for n in ast.walk(sub))
    out: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            module = _resolve(name, node) if node.level else (node.module or "")
            targets = [f"{module}.{a.name}" if f"{module}.{a.name}" in MODULES else module for a in node.names]
        for t in targets:
            while t and t not in MODULES and "." in t:
                t = t.rsplit(".", 1)[0]
            if t in MODULES and t != name and t.startswith("mavplan"):
                out.add(t)
    return out


@functools.cache
def import_graph() -> dict[str, set[str]]:
    """Every module's mavplan imports (read when a test first asks: collection stays quick on
    every worker, though only one runs these tests)."""
    return {name: imports_of(name) for name in MODULES}


def test_every_module_belongs_to_a_stage():
    unknown = sorted(n for n in MODULES if stage_of(n) not in STAGES)
    assert not unknown, f"modules outside the stage packages: {unknown} (add the package to STAGES, in flow order)"


def test_no_import_cycle():
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in import_graph()[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in import_graph():
        if v not in index:
            visit(v)
    assert not cycles, f"import cycles: {cycles}"


def test_no_import_runs_against_the_flow():
    order = {s: i for i, s in enumerate(STAGES)}
    against = sorted(f"{a} ({stage_of(a)}) imports {b} ({stage_of(b)})" for a, deps in import_graph().items() for b in deps
                     if order[stage_of(b)] > order[stage_of(a)])
    assert not against, "imports against the stage order:\n" + "\n".join(against)


def test_no_module_over_500_lines():
    long = {n: len(p.read_text().splitlines()) for n, p in MODULES.items()}
    over = {n: k for n, k in long.items() if k > MAX_LINES}
    assert not over, f"modules over {MAX_LINES} lines: {over}"


def test_few_modules_lie_loose_at_the_root():
    loose = sorted(p.stem for p in PACKAGE.glob("*.py"))
    assert len(loose) <= MAX_LOOSE, loose
    assert set(loose) <= ROOT_MODULES | CLI_MODULES, set(loose) - ROOT_MODULES - CLI_MODULES


def test_commands_import_no_other_commands_names():
    """A command module imports from the shared command modules only, never from another command."""
    shared = {"mavplan.commands", "mavplan.commands.common", "mavplan.commands.flags", "mavplan.commands.arg_types",
              "mavplan.commands.mavlink_common", "mavplan.commands.mission_source", "mavplan.commands.survey_run"}
    wrong = sorted(f"{a} imports {b}" for a, deps in import_graph().items() if stage_of(a) == "commands"
                   for b in deps if stage_of(b) == "commands" and b not in shared)
    assert not wrong, wrong


def test_every_package_is_in_the_wheel():
    """pyproject.toml lists the packages a wheel holds: every one of mavplan's must be there."""
    import re

    text = (PACKAGE.parent / "pyproject.toml").read_text()
    listed = set(re.findall(r'"(mavplan(?:\.[a-z_]+)*)"', text[text.index("packages = ["):text.index("]", text.index("packages = ["))]))
    packages = {module_name(p.parent / "__init__.py") for p in PACKAGE.rglob("__init__.py")}
    assert packages <= listed, sorted(packages - listed)


@pytest.mark.parametrize("module, name", [("mavplan.autopilots", "MAV_AUTOPILOT_ARDUPILOTMEGA"),
                                          ("mavplan.autopilots", "MAV_AUTOPILOT_PX4")])
def test_numbers_spelled_out_to_stay_light_are_pymavlinks(module, name):
    import importlib

    from mavplan.dialect import MAV

    assert getattr(importlib.import_module(module), name) == getattr(MAV, name)


def test_the_checks_find_what_they_look_for():
    """The graph reader sees a lazy import inside a function, a submodule imported from its
    package and a relative import, and skips a TYPE_CHECKING one."""
    source = """
from typing import TYPE_CHECKING
from mavplan.world import free_space
from .options import MissionOptions
if TYPE_CHECKING:
    from mavplan.fly.flight_plan import FlightPlan
def f():
    from mavplan.planning.pipeline import run_planner
"""
    assert imports_in(source, "mavplan.mission.builder") == {
        "mavplan.world.free_space", "mavplan.mission.options", "mavplan.planning.pipeline"}
    assert stage_of("mavplan.cli") == "<cli>" and stage_of("mavplan.errors") == "<root>"
    assert stage_of("mavplan.world.free_space") == "world" and stage_of("mavplan") == "<root>"
