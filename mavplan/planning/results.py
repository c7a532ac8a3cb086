"""A planned path to build a mission from: read back from a result.json of `mavplan plan` (and
checked against the scenario as it is now), or planned on the spot from a scenario file."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from mavplan.errors import InputFileError, MavplanError, NoPathError, read_text_file
from mavplan.humanize import point
from mavplan.planning.inputs import load_world

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np

    from mavplan.scenario.model import Scenario
    from mavplan.world.free_space import World

BUILTIN_PREFIX = "<builtin>/"
# A path from result.json must begin and end at its query's start and goal (smoothing keeps them).
ENDPOINT_TOLERANCE_M = 1e-3


def load_path(source: str | Path | None, planner: str | None = None, query: int = 0, seed: int = 0,
              warn: Callable[[str], None] | None = None) -> tuple[Scenario, World, np.ndarray]:
    """The scenario, the world of the query's altitude and the smoothed path (local metres) of
    ``query``: read from a result.json (``planner``'s, or the only one's), or planned now with
    ``planner`` (default prm) from a scenario file (None: the built-in one)."""
    path = Path(source) if source else None
    doc = read_result_document(path) if path is not None else None
    if doc is not None:
        return _from_result(path, doc, planner, query, warn)
    return _from_scenario(None if source is None else str(source), planner or "prm", query, seed, warn)


def read_result_document(path: Path) -> dict | None:
    """The parsed file if it is a result.json (a JSON object with a "results" key), read as
    every input is: a regular file, within the size limit of a result file."""
    if path.suffix.lower() != ".json" or not path.exists():
        return None  # the scenario loader says what is wrong with it
    text = read_text_file(path, str(path), InputFileError, kind="result")
    try:
        doc = json.loads(text)
    except (json.JSONDecodeError, RecursionError):
        return None  # let the scenario loader report what is wrong with it
    return doc if isinstance(doc, dict) and "results" in doc else None


def _from_scenario(source: str | None, planner: str, query: int, seed: int,
                   warn: Callable[[str], None] | None) -> tuple[Scenario, World, np.ndarray]:
    import numpy as np

    from mavplan.world.worlds import Worlds
    from mavplan.planning.queries import plan_queries

    scenario, world = load_world(source, warn)
    if not 0 <= query < len(scenario.queries):
        raise MavplanError(f"{scenario.file}: queries: there is no query {query} "
                           f"(the scenario has {len(scenario.queries)}, numbered from 0)")
    result = plan_queries(scenario, Worlds(scenario, world), planner, [query], seed=seed).results[0]
    if not result.found or result.smoothed is None:
        reason = f": {result.reason}" if getattr(result, "reason", None) else ""
        raise NoPathError(f"{scenario.file}: planner {planner} found no path for query {query}{reason}")
    return scenario, result.world, np.asarray(result.smoothed, float)


def _from_result(path: Path, doc: dict[str, Any], planner: str | None, query: int,
                 warn: Callable[[str], None] | None) -> tuple[Scenario, World, np.ndarray]:
    import numpy as np

    label = str(path)
    results = doc.get("results")
    if not isinstance(results, list):
        raise MavplanError(f"{label}: results: expected a list")
    ref = doc.get("scenario_file")
    if not isinstance(ref, str) or not ref:
        raise MavplanError(f"{label}: scenario_file: missing (the result does not say which scenario it is for)")
    location = result_scenario_location(path, ref)
    if location is not None and not Path(location).exists():
        raise MavplanError(f"{label}: scenario_file: {location}: file not found (this path comes from the result "
                           "file; re-run mavplan plan, or export from the scenario file)")
    scenario, world = load_world(location, warn)
    chosen = [(i, r) for i, r in enumerate(results)
              if isinstance(r, dict) and r.get("query") == query and (planner is None or r.get("planner") == planner)]
    if not chosen:
        have = sorted({f"{r.get('planner')} query {r.get('query')}" for r in results if isinstance(r, dict)})
        want = f"planner {planner} query {query}" if planner else f"query {query}"
        raise MavplanError(f"{label}: results: no result for {want} (the file has: {', '.join(have) or 'none'})")
    planners = sorted({str(r.get("planner")) for _, r in chosen})
    if planner is None and len(planners) > 1:
        raise MavplanError(f"{label}: results: query {query} has results of several planners "
                           f"({', '.join(planners)}); choose one with --planner")
    i, r = chosen[0]
    smoothed = r.get("smoothed")
    if not r.get("found", smoothed is not None) or smoothed is None:
        reason = f": {r['reason']}" if r.get("reason") else ""
        raise NoPathError(f"{label}: results[{i}]: planner {r.get('planner')} found no path for query {query}{reason}")
    try:
        xy = np.asarray(smoothed, dtype=float)
    except (TypeError, ValueError):
        xy = np.zeros((0,))
    if xy.ndim != 2 or xy.shape[1:] != (2,) or len(xy) == 0 or not np.all(np.isfinite(xy)):
        raise MavplanError(f"{label}: results[{i}].smoothed: expected a list of [x, y] points in metres")
    world = _result_world(label, i, r, scenario, world, query)
    check_path_still_valid(xy, scenario, world, f"{label}: results[{i}].smoothed: planner {r.get('planner')} "
                                                f"query {query}", query)
    return scenario, world, xy


def _result_world(label: str, i: int, r: dict, scenario: Scenario, world: World, query: int) -> World:
    """The world the result was planned in: the obstacles its ``blocking`` list names (a
    plane's may block more than its altitude alone), else those of the query's altitude."""
    import numpy as np

    from mavplan.scenario.heights import blocking_mask

    from mavplan.world.worlds import Worlds

    worlds = Worlds(scenario, world)
    if not 0 <= query < len(scenario.queries):
        return world  # check_path_still_valid says what is wrong
    given = r.get("blocking")
    if given is None:
        return worlds.for_query(query)
    n = len(scenario.obstacles)
    if not isinstance(given, list) or not all(isinstance(k, int) and not isinstance(k, bool) and 0 <= k < n
                                              for k in given):
        raise MavplanError(f"{label}: results[{i}].blocking: expected a list of obstacle indices 0..{n - 1} "
                           "(scenario changed since planning?): re-run mavplan plan")
    mask = np.zeros(n, bool)
    mask[np.asarray(given, int)] = True
    low = blocking_mask(scenario, scenario.cruise_altitude(query))
    return worlds.at(scenario.cruise_altitude(query), extra=np.flatnonzero(mask & ~low))


def check_path_still_valid(xy: np.ndarray, scenario: Scenario, world: World, where: str, query: int) -> None:
    """A path read from a file is flown only if it is still right for the scenario as it is now:
    it starts and ends at the query's start and goal, stays in the area and is collision-free
    against the obstacles grown by the wingspan (World.path_free, as the planners check)."""
    import numpy as np
    import shapely

    again = "(scenario changed since planning?): re-run mavplan plan"
    if not 0 <= query < len(scenario.queries):
        raise MavplanError(f"{where}: {scenario.file} has no query {query} now "
                           f"({len(scenario.queries)} queries) {again}")
    q = scenario.queries[query]
    for name, want, got in (("start", q.start, xy[0]), ("goal", q.goal, xy[-1])):
        if float(np.hypot(*(np.subtract(got, want)))) > ENDPOINT_TOLERANCE_M:
            raise MavplanError(f"{where}: the path's {name} {point(got)} is not the query's {name} "
                               f"{point(want)} in {scenario.file} {again}")
    inside = shapely.covers(world.area, shapely.points(xy))
    if not np.all(inside):
        k = int(np.argmin(inside))
        raise MavplanError(f"{where}: point {k} {point(xy[k])} is outside the area of {scenario.file} {again}")
    if not world.path_free(xy):
        if len(xy) == 1:
            raise MavplanError(f"{where}: path no longer collision-free against {scenario.file} {again}")
        free = world.segments_free(xy[:-1], xy[1:])
        k = int(np.argmin(free))
        raise MavplanError(f"{where}: path no longer collision-free against {scenario.file} (leg {k} from "
                           f"{point(xy[k])} to {point(xy[k + 1])}) {again}")


def result_scenario_location(result_path: Path, ref: str) -> str | None:
    """"<builtin>/paper.yaml" -> None (the built-in default), other refs -> a path."""
    from mavplan.scenario.files import builtin_scenario_path
    from mavplan.scenario.model import DEFAULT_SCENARIO

    if ref.startswith(BUILTIN_PREFIX):
        name = ref[len(BUILTIN_PREFIX):]
        if Path(name).name != name or name.startswith("."):  # a name inside the package, no path
            raise MavplanError(f"{result_path}: scenario_file: no built-in scenario {name!r}")
        if name == DEFAULT_SCENARIO:
            return None
        builtin = builtin_scenario_path(name)
        if not builtin.is_file():
            raise MavplanError(f"{result_path}: scenario_file: no built-in scenario {name!r}")
        return str(builtin)
    p = Path(ref)
    if not p.is_absolute():
        p = result_path.parent / p
    return str(p)


__all__ = ["load_path", "read_result_document", "result_scenario_location", "check_path_still_valid"]
