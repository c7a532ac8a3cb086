"""QGroundControl .plan files (JSON), written the way QGC's own reader wants them.

What QGC reads, from its sources (src/MissionManager/*.cc):
- PlanMasterController::loadFromFile: ``fileType`` "Plan", top ``version`` 1, and ``mission``,
  ``geoFence`` and ``rallyPoints`` objects, all three required.
- MissionController::_loadJsonMissionFileV2: ``plannedHomePosition`` [lat, lon, alt AMSL],
  ``items`` and ``firmwareType`` required; ``vehicleType``, ``cruiseSpeed``, ``hoverSpeed``,
  ``globalPlanAltitudeMode`` optional; items are numbered from 1 ("home is in 0") and DO_JUMP
  param1 is a ``doJumpId`` that load turns into a sequence number.
- MissionItem / SimpleMissionItem: ``type`` "SimpleItem", ``frame``, ``command``,
  ``autoContinue``, ``params`` [p1..p4, lat, lon, alt] with NaN as null; if any of
  ``AltitudeMode``, ``Altitude``, ``AMSLAltAboveTerrain`` is present all three must be
  (AMSLAltAboveTerrain may be null; QGC itself writes null when it is NaN).
- GeoFenceController::load: ``version`` 2 with ``polygons`` and ``circles`` arrays (version 1
  or none is silently ignored); QGCFencePolygon: ``version`` 1, ``inclusion``, ``polygon``
  [[lat, lon], ...]; QGCFenceCircle: ``inclusion`` and ``circle`` {``center`` [lat, lon],
  ``radius``}.
- RallyPointController::load: ``version`` 2 and ``points`` [[lat, lon, alt], ...].
MAVSDK's importer (mission_raw/mission_import.cpp) additionally insists on mission ``version``
2 and copies ``frame`` as written; it prepends a home item only for an ArduPilot vehicle,
which is why mavplan leaves ArduPilot's home placeholder out of ``items``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from mavplan.atomic import write_text
from mavplan.autopilots import BY_MAV_AUTOPILOT, autopilot as autopilot_rules
from mavplan.errors import read_text_file
from mavplan.formats.base import FormatError
from mavplan.frame import GeoPoint
from mavplan.mission.item_checks import ItemPlaces, Place, count_problem, enum_name, item_problem
from mavplan.mission.fence_items import FenceShape, fence_items_from_shapes, fence_shapes
from mavplan.mission.model import FENCE, LOCATION_COMMANDS, MAV, MISSION, RALLY, Mission, MissionItem, home_item
from mavplan.mission.rally import rally_item

PLAN_FILE_TYPE = "Plan"
PLAN_VERSION = 1
MISSION_VERSION = 2
GEOFENCE_VERSION = 2
FENCE_POLYGON_VERSION = 1
FENCE_CIRCLE_VERSION = 1
RALLY_VERSION = 2
GROUND_STATION = "QGroundControl"
FENCE_MARGIN_KEY = "margin_m"  # in geoFence: mavplan's fence margin, m

# QGroundControlQmlGlobal AltitudeFrame (formerly AltMode) values, and the MAV_FRAME each
# stands for (MissionControllerTest::_testGlobalAltFrame).
ALT_MODE_RELATIVE = 1
ALT_MODE_ABSOLUTE = 2
ALT_MODE_TERRAIN_FRAME = 4
ALT_MODE_BY_FRAME = {
    MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT: ALT_MODE_RELATIVE, MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: ALT_MODE_RELATIVE,
    MAV.MAV_FRAME_GLOBAL: ALT_MODE_ABSOLUTE, MAV.MAV_FRAME_GLOBAL_INT: ALT_MODE_ABSOLUTE,
    MAV.MAV_FRAME_GLOBAL_TERRAIN_ALT: ALT_MODE_TERRAIN_FRAME, MAV.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT: ALT_MODE_TERRAIN_FRAME,
}
# Complex items whose expanded SimpleItems QGC stores in TransectStyleComplexItem.Items.
TRANSECT_COMPLEX_TYPES = ("survey", "CorridorScan")
# Each MissionItem attribute's place in a .plan, after the JSON path of what holds the item:
# params[4..6] are latitude, longitude and altitude (docs/mavlink.md).
_PARAMS = {f"param{k}": f".params[{k - 1}]" for k in range(1, 5)}
ITEM_NAMES = {"command": ".command", "frame": ".frame", "autocontinue": ".autoContinue", **_PARAMS,
              "x": ".params[4]", "y": ".params[5]", "z": ".params[6]"}
COORDINATE_ITEM_NAMES = {**ITEM_NAMES, **{f"param{k}": f".param{k}" for k in range(1, 5)},
                         "x": ".coordinate[0]", "y": ".coordinate[1]", "z": ".coordinate[2]"}
POINT_NAMES = {"x": "[0]", "y": "[1]", "z": "[2]"}  # [lat, lon, alt]: home, fence vertices, rally points
CIRCLE_NAMES = {"x": ".center[0]", "y": ".center[1]", "param1": ".radius"}


def _json_num(value: float) -> float | int | None:
    """A JSON number, null for NaN (QGC JsonHelper::possibleNaNJsonValue reads it back as NaN)."""
    if value is None or math.isnan(value):
        return None
    if math.isinf(value):
        raise FormatError("", "params", f"{value} cannot be written to a .plan file")
    return int(value) if float(value).is_integer() and abs(value) < 2**53 else float(value)


# --------------------------------------------------------------------------- writing


def plan_document(mission: Mission) -> dict[str, Any]:
    """The .plan JSON object for a mission, its fence and its rally points."""
    planned = mission.planned_items()
    # doJumpId numbers items from 1, as QGC's "nextSequenceNumber = 1; // home is in 0".
    jump_id = {it.seq: i + 1 for i, it in enumerate(planned)}
    items = [_simple_item(it, i + 1, jump_id) for i, it in enumerate(planned)]
    modes = {ALT_MODE_BY_FRAME[it.frame] for it in planned if it.frame in ALT_MODE_BY_FRAME}
    mission_obj: dict[str, Any] = {
        "version": MISSION_VERSION,
        "firmwareType": mission.firmware_type,
        "vehicleType": mission.vehicle_type,
        "plannedHomePosition": [mission.home.lat, mission.home.lon, mission.home.alt],
        "items": items,
    }
    if mission.cruise_speed is not None:
        mission_obj["cruiseSpeed"] = mission.cruise_speed
    if mission.hover_speed is not None:
        mission_obj["hoverSpeed"] = mission.hover_speed
    if len(modes) == 1:
        mission_obj["globalPlanAltitudeMode"] = modes.pop()
    polygons, circles = [], []
    for shape in fence_shapes(mission.fence):
        if shape.kind == "polygon":
            polygons.append({"version": FENCE_POLYGON_VERSION, "inclusion": shape.inclusion,
                             "polygon": [[lat, lon] for lat, lon in shape.points]})
        else:
            assert shape.center is not None
            circles.append({"version": FENCE_CIRCLE_VERSION, "inclusion": shape.inclusion,
                            "circle": {"center": [shape.center[0], shape.center[1]], "radius": shape.radius}})
    geofence: dict[str, Any] = {"version": GEOFENCE_VERSION, "polygons": polygons, "circles": circles}
    if mission.fence and mission.fence_margin is not None:
        # mavplan's own key (QGC and MAVSDK ignore keys they do not know): what every fence edge
        # keeps from the route, so that an upload can hold ArduPilot's FENCE_MARGIN to it
        geofence[FENCE_MARGIN_KEY] = mission.fence_margin
    return {
        "fileType": PLAN_FILE_TYPE,
        "version": PLAN_VERSION,
        "groundStation": GROUND_STATION,
        "mission": mission_obj,
        # Always present, even empty: PlanMasterController requires both objects.
        "geoFence": geofence,
        "rallyPoints": {"version": RALLY_VERSION, "points": [[r.x, r.y, r.z] for r in mission.rally]},
    }


def _simple_item(it: MissionItem, jump_id_self: int, jump_id: dict[int, int]) -> dict[str, Any]:
    params = list(it.params)
    if it.command == MAV.MAV_CMD_DO_JUMP:
        target = int(round(it.param1))
        if target not in jump_id:
            raise FormatError("", f"mission.items[{jump_id_self - 1}]", f"DO_JUMP target {target} is not an item")
        params[0] = float(jump_id[target])
    out: dict[str, Any] = {
        "type": "SimpleItem",
        "autoContinue": bool(it.autocontinue),
        "command": it.command,
        "doJumpId": jump_id_self,
        "frame": it.frame,
        "params": [_json_num(p) for p in params],
    }
    if it.command in LOCATION_COMMANDS and it.frame in ALT_MODE_BY_FRAME:
        # SimpleMissionItem::save writes these three together for items with an altitude.
        out["AltitudeMode"] = ALT_MODE_BY_FRAME[it.frame]
        out["Altitude"] = _json_num(it.z)
        out["AMSLAltAboveTerrain"] = None
    return out


def dumps_plan(mission: Mission) -> str:
    # Sorted keys and 4-space indent: how QJsonDocument::toJson lays a .plan out.
    return json.dumps(plan_document(mission), indent=4, sort_keys=True, allow_nan=False) + "\n"


def write_plan(mission: Mission, path: str | Path) -> None:
    write_text(path, dumps_plan(mission))


# --------------------------------------------------------------------------- reading


class _Reader:
    """Walks a parsed .plan, failing with the JSON path of the offending value."""

    def __init__(self, label: str):
        self.label = label

    def fail(self, where: str, problem: str) -> None:
        raise FormatError(self.label, where, problem)

    def obj(self, value: Any, where: str) -> dict:
        if not isinstance(value, dict):
            self.fail(where, f"expected an object, got {_kind(value)}")
        return value

    def arr(self, value: Any, where: str) -> list:
        if not isinstance(value, list):
            self.fail(where, f"expected an array, got {_kind(value)}")
        return value

    def key(self, obj: dict, key: str, where: str) -> Any:
        if key not in obj:
            self.fail(_join(where, key), "missing required key")
        return obj[key]

    def num(self, value: Any, where: str, nullable: bool = False) -> float:
        if value is None and nullable:
            return math.nan
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(where, f"expected a number{' or null' if nullable else ''}, got {_kind(value)}")
        return float(value)

    def integer(self, value: Any, where: str) -> int:
        x = self.num(value, where)
        if not x.is_integer():
            self.fail(where, f"expected an integer, got {value!r}")
        return int(x)

    def boolean(self, value: Any, where: str) -> bool:
        if not isinstance(value, bool):
            self.fail(where, f"expected true or false, got {_kind(value)}")
        return value

    def version(self, obj: dict, where: str, required: bool = True) -> int | None:
        if "version" not in obj:
            if required:
                self.fail(_join(where, "version"), "missing required key")
            return None
        return self.integer(obj["version"], _join(where, "version"))

    def check(self, it: MissionItem, place: Place) -> MissionItem:
        """The item, if MISSION_ITEM_INT can carry it (mavplan.mission.item_checks); else fail at its field."""
        found = item_problem(it)
        if found is not None:
            self.fail(place.field(found[0]), found[1])
        return it

    def count(self, n: int, where: str, home_item: bool = False) -> None:
        problem = count_problem(n, home_item)
        if problem is not None:
            self.fail(where, problem)

    def coord(self, value: Any, where: str, n: int) -> list[float]:
        a = self.arr(value, where)
        if len(a) < n:
            self.fail(where, f"expected [lat, lon{', alt' if n == 3 else ''}], got {len(a)} values")
        return [self.num(a[i], f"{where}[{i}]") for i in range(n)]


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def _kind(value: Any) -> str:
    if value is None:
        return "null"
    return {bool: "a boolean", int: "a number", float: "a number", str: "a string", list: "an array",
            dict: "an object"}.get(type(value), type(value).__name__)


def loads_plan(text: str, label: str = "<plan>", autopilot: str | None = None) -> Mission:
    """A Mission from .plan text; ``autopilot`` overrides the file's firmwareType."""
    r = _Reader(label)

    def bad_constant(name: str) -> None:
        r.fail("", f"malformed JSON: {name} is not JSON (write NaN as null)")

    try:
        doc = json.loads(text, parse_constant=bad_constant)
    except json.JSONDecodeError as exc:
        raise FormatError(label, f"line {exc.lineno} column {exc.colno}", f"malformed JSON: {exc.msg}") from None
    except RecursionError:
        raise FormatError(label, "", "malformed JSON: arrays or objects nested too deeply to read") from None
    top = r.obj(doc, "(top level)")
    file_type = r.key(top, "fileType", "")
    if file_type != PLAN_FILE_TYPE:
        r.fail("fileType", f"expected \"{PLAN_FILE_TYPE}\", got {file_type!r}")
    if r.integer(r.key(top, "version", ""), "version") != PLAN_VERSION:
        r.fail("version", f"only version {PLAN_VERSION} is supported, got {top['version']!r}")
    m = r.obj(r.key(top, "mission", ""), "mission")
    mv = r.version(m, "mission", required=False)
    if mv is not None and mv != MISSION_VERSION:
        r.fail("mission.version", f"only version {MISSION_VERSION} is supported, got {mv}")
    firmware = r.integer(r.key(m, "firmwareType", "mission"), "mission.firmwareType")
    if enum_name("MAV_AUTOPILOT", firmware) is None:
        r.fail("mission.firmwareType", f"{firmware} is not a MAV_AUTOPILOT (3 ArduPilot, 12 PX4)")
    if autopilot is None:
        autopilot = BY_MAV_AUTOPILOT[firmware].name if firmware in BY_MAV_AUTOPILOT else "px4"
    offset = 1 if autopilot_rules(autopilot).home_at_seq0 else 0
    h = r.coord(r.key(m, "plannedHomePosition", "mission"), "mission.plannedHomePosition", 3)
    home = GeoPoint(h[0], h[1], h[2])
    places = ItemPlaces(label, Place("mission.plannedHomePosition", POINT_NAMES),
                        count_field={MISSION: "mission.items", FENCE: "geoFence", RALLY: "rallyPoints.points"})
    r.check(home_item(home), places.home)
    raw_items = r.arr(r.key(m, "items", "mission"), "mission.items")
    r.count(len(raw_items) + offset, "mission.items", bool(offset))  # before reading 70 000 items one by one
    planned: list[MissionItem] = []
    jump_ids: list[int | None] = []
    item_places: list[Place] = []
    for i, item in enumerate(raw_items):
        where = f"mission.items[{i}]"
        obj = r.obj(item, where)
        kind = r.key(obj, "type", where)
        if kind == "SimpleItem":
            it, jid, place = _read_simple(r, obj, where)
            planned.append(it)
            jump_ids.append(jid)
            item_places.append(place)
        elif kind == "ComplexItem":
            ctype = r.key(obj, "complexItemType", where)
            if ctype not in TRANSECT_COMPLEX_TYPES:
                r.fail(_join(where, "complexItemType"), f"complex item {ctype!r} is not supported "
                                                       f"(supported: {', '.join(TRANSECT_COMPLEX_TYPES)})")
            ts = r.obj(r.key(obj, "TransectStyleComplexItem", where), _join(where, "TransectStyleComplexItem"))
            sub = r.arr(r.key(ts, "Items", _join(where, "TransectStyleComplexItem")),
                        _join(where, "TransectStyleComplexItem.Items"))
            for j, s in enumerate(sub):
                swhere = f"{where}.TransectStyleComplexItem.Items[{j}]"
                it, jid, place = _read_simple(r, r.obj(s, swhere), swhere)
                planned.append(it)
                jump_ids.append(jid)
                item_places.append(place)
            r.count(len(planned) + offset, "mission.items", bool(offset))
        else:
            r.fail(_join(where, "type"), f"unknown item type {kind!r} (expected SimpleItem or ComplexItem)")
    planned = _resolve_jumps(r, planned, jump_ids, offset)
    places.lists[MISSION] = item_places
    fence = _read_fence(r, top.get("geoFence"), places)
    rally = _read_rally(r, top.get("rallyPoints"), places)
    extra: dict[str, Any] = {}
    for key, name in (("cruiseSpeed", "cruise_speed"), ("hoverSpeed", "hover_speed")):
        if key in m:
            extra[name] = r.num(m[key], f"mission.{key}")
    if "vehicleType" in m:
        extra["vehicle_type"] = r.integer(m["vehicleType"], "mission.vehicleType")
        if enum_name("MAV_TYPE", extra["vehicle_type"]) is None:
            r.fail("mission.vehicleType", f"{extra['vehicle_type']} is not a MAV_TYPE (2 quadrotor, 1 fixed wing)")
    geofence = top.get("geoFence")
    if isinstance(geofence, dict) and FENCE_MARGIN_KEY in geofence:
        margin = r.num(geofence[FENCE_MARGIN_KEY], f"geoFence.{FENCE_MARGIN_KEY}")
        if not 0 <= margin < 1e6:
            r.fail(f"geoFence.{FENCE_MARGIN_KEY}", f"must be 0 or more metres, got {margin:g}")
        extra["fence_margin"] = margin
    return Mission.assemble(autopilot, home, planned, fence, rally, places=places, **extra)


def _read_simple(r: _Reader, obj: dict, where: str) -> tuple[MissionItem, int | None, Place]:
    command = r.integer(r.key(obj, "command", where), _join(where, "command"))
    frame = r.integer(r.key(obj, "frame", where), _join(where, "frame"))
    auto = r.boolean(r.key(obj, "autoContinue", where), _join(where, "autoContinue"))
    if "params" in obj:
        params = r.arr(obj["params"], _join(where, "params"))
        if len(params) != 7:
            r.fail(_join(where, "params"), f"expected 7 values, got {len(params)}")
        p = [r.num(v, f"{where}.params[{k}]", nullable=True) for k, v in enumerate(params)]
        place = Place(where, ITEM_NAMES)
    elif "coordinate" in obj:
        # Older QGC items: param1..param4 keys (V1) or a 4-value params array (V2) plus a
        # "coordinate" [lat, lon, alt]; QGC converts both on load (_convertJsonV1ToV2/V2ToV3).
        c = r.coord(obj["coordinate"], _join(where, "coordinate"), 3)
        p4 = [r.num(obj.get(f"param{k}", 0.0), f"{where}.param{k}", nullable=True) for k in range(1, 5)]
        p = p4 + c
        place = Place(where, COORDINATE_ITEM_NAMES)
    else:
        r.fail(_join(where, "params"), "missing required key")
    jid = None
    if "doJumpId" in obj:
        jid = r.integer(obj["doJumpId"], _join(where, "doJumpId"))
    it = MissionItem(seq=0, frame=frame, command=command, autocontinue=int(auto), param1=p[0], param2=p[1],
                     param3=p[2], param4=p[3], x=p[4], y=p[5], z=p[6])
    return r.check(it, place), jid, place


def _resolve_jumps(r: _Reader, planned: list[MissionItem], jump_ids: list[int | None], offset: int) -> list[MissionItem]:
    """DO_JUMP param1 holds a doJumpId in a .plan; on the vehicle it is a sequence number."""
    seq_of = {jid: i + offset for i, jid in enumerate(jump_ids) if jid is not None}
    out = []
    for i, it in enumerate(planned):
        if it.command == MAV.MAV_CMD_DO_JUMP:
            target = int(round(it.param1))
            if target not in seq_of:
                r.fail(f"mission.items[{i}].params[0]", f"could not find doJumpId {target}")
            it = it.replace(param1=float(seq_of[target]))
        out.append(it)
    return out


def _section(r: _Reader, value: Any, where: str, current: int, version_required: bool) -> dict | None:
    """A fence or rally section to read, or None: absent, or of an old version 1 (or of none,
    where the version may be left out), which QGC's loaders skip too; any other version than
    the current one is an error."""
    if value is None:
        return None
    obj = r.obj(value, where)
    version = r.version(obj, where, required=version_required)
    if version is None or version == 1:
        return None
    if version != current:
        r.fail(f"{where}.version", f"only version {current} is supported, got {version}")
    return obj


def _read_fence(r: _Reader, value: Any, places: ItemPlaces) -> list[MissionItem]:
    g = _section(r, value, "geoFence", GEOFENCE_VERSION, version_required=False)  # GeoFenceController::load
    if g is None:
        return []
    items: list[MissionItem] = []
    fence_places: list[Place] = []

    def add(shape: FenceShape, shape_places: list[Place]) -> None:
        for it, place in zip(fence_items_from_shapes([shape]), shape_places):
            items.append(r.check(it.replace(mission_type=FENCE), place))
            fence_places.append(place)
        r.count(len(items), "geoFence")

    for i, poly in enumerate(r.arr(r.key(g, "polygons", "geoFence"), "geoFence.polygons")):
        where = f"geoFence.polygons[{i}]"
        p = r.obj(poly, where)
        inclusion = r.boolean(r.key(p, "inclusion", where), _join(where, "inclusion"))
        pts = r.arr(r.key(p, "polygon", where), _join(where, "polygon"))
        if len(pts) < 3:
            r.fail(_join(where, "polygon"), f"a fence polygon needs at least 3 vertices, got {len(pts)}")
        verts = [tuple(r.coord(v, f"{where}.polygon[{k}]", 2)) for k, v in enumerate(pts)]
        add(FenceShape("polygon", inclusion, points=tuple(verts)),  # type: ignore[arg-type]
            [Place(f"{where}.polygon[{k}]", POINT_NAMES) for k in range(len(verts))])
    for i, circ in enumerate(r.arr(r.key(g, "circles", "geoFence"), "geoFence.circles")):
        where = f"geoFence.circles[{i}]"
        c = r.obj(circ, where)
        inclusion = r.boolean(r.key(c, "inclusion", where), _join(where, "inclusion"))
        body = r.obj(r.key(c, "circle", where), _join(where, "circle"))
        center = r.coord(r.key(body, "center", _join(where, "circle")), f"{where}.circle.center", 2)
        radius = r.num(r.key(body, "radius", _join(where, "circle")), f"{where}.circle.radius")
        if not radius > 0:
            r.fail(f"{where}.circle.radius", f"must be positive, got {radius:g}")
        add(FenceShape("circle", inclusion, center=(center[0], center[1]), radius=radius),
            [Place(f"{where}.circle", CIRCLE_NAMES)])
    places.lists[FENCE] = fence_places
    return items


def _read_rally(r: _Reader, value: Any, places: ItemPlaces) -> list[MissionItem]:
    obj = _section(r, value, "rallyPoints", RALLY_VERSION, version_required=True)  # RallyPointController::load
    if obj is None:
        return []
    points = r.arr(r.key(obj, "points", "rallyPoints"), "rallyPoints.points")
    r.count(len(points), "rallyPoints.points")
    out = []
    places.lists[RALLY] = [Place(f"rallyPoints.points[{i}]", POINT_NAMES) for i in range(len(points))]
    for pt, place in zip(points, places.lists[RALLY]):
        lat, lon, alt = r.coord(pt, place.prefix, 3)
        out.append(r.check(rally_item(lat, lon, alt), place))
    return out


def read_plan(path: str | Path, autopilot: str | None = None) -> Mission:
    label = str(path)
    text = read_text_file(Path(path), label, FormatError, encoding="utf-8-sig", kind="plan")
    return loads_plan(text, label, autopilot)


__all__ = ["plan_document", "dumps_plan", "write_plan", "loads_plan", "read_plan"]
