"""The planner interface and the registry that maps names to planners.

A planner is built once for a world (the learning stage: a roadmap, a Voronoi graph, a
visibility graph) and then answers any number of start/goal queries. Both steps take a numpy
Generator, so a seed makes a run reproducible. A new planner is a subclass decorated with
``@register``; the CLI, ``mavplan plan --planner NAME`` and the benchmark find it through
the registry and need no edits. Third-party planners can register through the
``mavplan.planners`` entry-point group.

Planner modules import scipy inside ``build`` and ``query``, not at the top: the registry (names
and parameters) then loads without it, and `mavplan check` and `mavplan planners` start fast.
"""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any, ClassVar

import numpy as np

from mavplan.errors import MavplanError
from mavplan.humanize import number, short_repr
from mavplan.world.free_space import World


class PlannerError(MavplanError):
    """Unknown planner or bad planner parameter (exit code 2)."""


@dataclass(frozen=True)
class Roadmap:
    """A planner's graph, for figures and statistics: node coordinates and index pairs."""

    nodes: np.ndarray  # (N, 2)
    edges: np.ndarray  # (E, 2) int

    def stats(self) -> dict[str, int]:
        return {"nodes": int(len(self.nodes)), "edges": int(len(self.edges))}


@dataclass(frozen=True)
class QueryOutcome:
    """A raw path from start to goal (local XY, (K, 2)) or the reason there is none."""

    path: np.ndarray | None
    reason: str | None = None
    # Raw paths round other sides of obstacles, nearly as short: the pipeline smooths each
    # and keeps the shortest, since smoothing never changes which way a path goes round.
    alternatives: tuple[np.ndarray, ...] = ()

    @property
    def found(self) -> bool:
        return self.path is not None

    @classmethod
    def none(cls, reason: str) -> "QueryOutcome":
        return cls(None, reason)


def param(default: Any, *, minimum: float | None = None, maximum: float | None = None,
          choices: tuple | None = None, doc: str = "", whole: bool = False) -> Any:
    """A planner parameter with its default, range and one-line description. Every numeric
    parameter has a ``maximum`` (tests/test_planners.py checks it), so that no value can ask
    for unbounded work; ``whole`` marks a whole-number parameter whose default is None."""
    return dataclasses.field(default=default, metadata={"minimum": minimum, "maximum": maximum,
                                                         "choices": choices, "doc": doc, "whole": whole})


@dataclass(frozen=True)
class AlternativeRoutes:
    """Parameters shared by the roadmap planners: besides the shortest route, the routes round
    other sides of the obstacles (mavplan.planners.graph.find_routes), which are smoothed too, since a
    longer route may smooth shorter. A planner's ``Params`` subclasses this to take them."""
    alternatives: int = param(4, minimum=0, maximum=1000, doc="routes round other sides of the obstacles, smoothed too")
    alternative_ratio: float = param(1.5, minimum=1.0, maximum=1e3, doc="longest alternative, times the shortest route")
    alternative_search: str = param("classes", choices=("classes", "via"),
                                    doc="the shortest route of each homotopy class, or the first via nodes "
                                        "off the shortest route")
    alternative_tries: int = param(6, minimum=0, maximum=1000, doc="via nodes tried (alternative_search: via)")


class Planner(ABC):
    """Base class of every planner. Subclasses set ``name`` and a ``Params`` dataclass."""

    name: ClassVar[str]
    summary: ClassVar[str] = ""
    Params: ClassVar[type]
    # True for planners whose paths are already the shortest of their homotopy class, so
    # shortcutting and tautening could not improve them.
    taut_paths: ClassVar[bool] = False
    # What to change when a query's path exists but the planner missed it (e.g. more nodes).
    missed_path_advice: ClassVar[str] = ""
    # Named sets of parameters, chosen with ``preset: NAME``; parameters given beside it win.
    presets: ClassVar[dict[str, dict[str, Any]]] = {}

    def __init__(self, world: World, params: Any):
        self.world = world
        self.params = params

    @classmethod
    def from_dict(cls, world: World, values: dict[str, Any] | None = None, where: str = "") -> "Planner":
        """A planner for ``world`` with validated parameters that fit the machine's memory."""
        where = where or f"planners.{cls.name}"
        params = parse_params(cls, values or {}, where)
        check_memory(cls, params, world, where)
        return cls(world, params)

    @abstractmethod
    def build(self, rng: np.random.Generator) -> None:
        """Learning stage: everything that does not depend on the query."""

    @abstractmethod
    def query(self, start: np.ndarray, goal: np.ndarray, rng: np.random.Generator) -> QueryOutcome:
        """A collision-free raw path from start to goal, or why there is none."""

    @property
    def roadmap(self) -> Roadmap | None:
        """The graph the planner searched, if it has one worth reporting."""
        return None

    @classmethod
    def memory_estimate(cls, params: Any, world: World) -> "MemoryEstimate | None":
        """The peak memory a build with these parameters needs (None: small, or not known).

        Measured, not derived: a planner fits its formula to peak-RSS measurements of its
        builds (benchmarks/bench_params.py checks them) and errs on the high side."""
        return None


@dataclass(frozen=True)
class MemoryEstimate:
    """Bytes a build needs, what drives them (for the message), and the one parameter they
    grow in proportion to, so that a message can say how much of it would fit."""

    bytes: int
    what: str  # e.g. "nodes=100000000 (with 16 neighbours each)"
    scale_param: str | None = None  # memory is proportional to this parameter
    scale_value: float | None = None  # ... whose value here is this

    def fitting(self, budget: int) -> int | None:
        """The largest value of ``scale_param`` that fits ``budget``, if it scales."""
        if self.scale_param is None or not self.scale_value or self.bytes <= 0:
            return None
        return int(self.scale_value * budget / self.bytes)


def check_memory(cls: type[Planner], params: Any, world: World, where: str) -> None:
    """Refuse parameters whose build would need more memory than this machine can give
    (resources.memory_budget), before anything is allocated; the message gives the estimate."""
    from mavplan.humanize import size
    from mavplan.resources import MEMORY_SHARE, available_memory

    estimate = cls.memory_estimate(params, world)
    if estimate is None:
        return
    available = available_memory()
    budget = int(MEMORY_SHARE * available)
    if estimate.bytes <= budget:
        return
    fit = estimate.fitting(budget)
    hint = f"; about {fit:,} {estimate.scale_param} would fit" if fit else ""
    raise PlannerError(f"{where}: {estimate.what} needs about {size(estimate.bytes)} of memory, more than the "
                       f"{size(budget)} a build may use here ({MEMORY_SHARE:.0%} of the {size(available)} this "
                       f"machine has available){hint}")


def parse_params(cls: type[Planner], values: dict[str, Any], where: str):
    """Validate a planner's parameter mapping against its Params dataclass (types, ranges).
    ``preset: NAME`` stands for the planner's named set of parameters; others given beside it win."""
    fields = {f.name: f for f in dataclasses.fields(cls.Params)}
    values = dict(values)
    if "preset" in values:
        name = values.pop("preset")
        if name not in cls.presets:
            known = ", ".join(cls.presets) or "none"
            raise PlannerError(f"{where}.preset: unknown preset {name!r} for planner {cls.name} (presets: {known})")
        values = {**cls.presets[name], **values}
    out = {}
    for key, value in values.items():
        if key not in fields:
            raise PlannerError(f"{where}.{key}: unknown parameter for planner {cls.name} "
                               f"(allowed: {', '.join(['preset', *fields] if cls.presets else fields)})")
        out[key] = _coerce(fields[key], value, f"{where}.{key}")
    return cls.Params(**out)


def _coerce(f: dataclasses.Field, value: Any, where: str) -> Any:
    default = f.default
    meta = f.metadata
    whole = isinstance(default, int) and not isinstance(default, bool) or meta.get("whole", False)
    if isinstance(value, str) and not isinstance(default, str):
        value = _parse_text(value, default, whole, where)
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise PlannerError(f"{where}: expected true or false, got {_quote(value)}")
    elif whole:
        if value is None and default is None:
            return None
        # 1e3 (YAML or the command line) is the whole number 1000; 1.5 is not a whole number.
        if isinstance(value, bool) or not (isinstance(value, int) or isinstance(value, float) and value.is_integer()):
            raise PlannerError(f"{where}: expected a whole number, got {_quote(value)}")
        value = int(value)
    elif isinstance(default, float) or default is None and meta.get("minimum") is not None:
        if value is None and default is None:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(_as_float(value)):
            raise PlannerError(f"{where}: expected a finite number, got {_quote(value)}")
        value = float(value)
    if meta.get("choices") and value not in meta["choices"]:
        raise PlannerError(f"{where}: expected one of {', '.join(map(str, meta['choices']))}, got {_quote(value)}")
    if meta.get("minimum") is not None and value is not None and value < meta["minimum"]:
        raise PlannerError(f"{where}: must be at least {number(meta['minimum'])}, got {number(value)}")
    if meta.get("maximum") is not None and value is not None and value > meta["maximum"]:
        raise PlannerError(f"{where}: must be at most {number(meta['maximum'])}, got {number(value)}")
    return value


def _as_float(value: int | float) -> float:
    try:
        return float(value)
    except OverflowError:  # an int beyond float range
        return math.inf


def _quote(value: Any) -> str:
    return number(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else short_repr(value)


def _parse_text(text: str, default: Any, whole: bool, where: str) -> Any:
    low = text.strip().lower()
    if isinstance(default, bool):
        if low in ("true", "yes", "1", "on"):
            return True
        if low in ("false", "no", "0", "off"):
            return False
        raise PlannerError(f"{where}: expected true or false, got {short_repr(text)}")
    if low in ("none", "null", "auto") and default is None:
        return None
    try:
        return int(low)
    except ValueError:
        pass
    try:
        return float(low)
    except ValueError:
        raise PlannerError(f"{where}: expected a {'whole number' if whole else 'number'}, "
                           f"got {short_repr(text)}") from None


# ------------------------------------------------------------------------------ registry

_REGISTRY: dict[str, type[Planner]] = {}
_PLUGINS_LOADED = False


def register(cls: type[Planner]) -> type[Planner]:
    """Class decorator: make a planner available by its ``name``."""
    if cls.name in _REGISTRY and _REGISTRY[cls.name] is not cls:
        raise ValueError(f"planner name {cls.name!r} registered twice")
    _REGISTRY[cls.name] = cls
    return cls


def _load_plugins() -> None:
    global _PLUGINS_LOADED
    if _PLUGINS_LOADED:
        return
    _PLUGINS_LOADED = True
    for ep in entry_points(group="mavplan.planners"):
        ep.load()


def available() -> list[str]:
    _load_plugins()
    return sorted(_REGISTRY)


def get_planner(name: str) -> type[Planner]:
    _load_plugins()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise PlannerError(f"unknown planner {name!r} (available: {', '.join(available())})") from None
