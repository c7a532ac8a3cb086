"""Mission Planner / ArduPilot ``QGC WPL 110`` .waypoints files.

Header ``QGC WPL 110``, then one line per item with 12 tab-separated fields
``INDEX CURRENT FRAME COMMAND P1 P2 P3 P4 LAT LON ALT AUTOCONTINUE`` (mavlink-devguide
file_formats); "110" means line 0 is home. Readers differ, so the writer meets the strictest
of each: MAVSDK's parse_mission_planner_line splits on tabs only, wants exactly 12 fields and
no trailing ``\\r``; QGC's MissionItem::load splits on tabs and needs 12 fields on every line
(so no comment lines); pymavlink's mavwp splits on any whitespace. Latitude and longitude get
8 decimals (about 1 mm), not pymavlink's ``%f`` (6 decimals, about 0.1 m). NaN parameters
are written as 0, as Mission Planner writes them (it refuses ``nan``), so reading a file back
gives 0 where the mission had NaN.

Line 0 is home for every autopilot. An ArduPilot mission already starts with its home
placeholder, so its items map to lines one to one; a PX4 mission gets a home line in front,
which the reader drops again for PX4.
"""

from __future__ import annotations

import math
from pathlib import Path

from mavplan.autopilots import MISSION_AUTOPILOTS
from mavplan.errors import read_text_file
from mavplan.formats.base import FormatError
from mavplan.frame import GeoPoint
from mavplan.mission.item_checks import ItemPlaces, Place, count_problem, item_problem
from mavplan.mission.model import MAV, MISSION, Mission, MissionItem, home_item, is_global, renumber

HEADER = "QGC WPL 110"
FIELDS = ("index", "current", "frame", "command", "param1", "param2", "param3", "param4",
          "latitude", "longitude", "altitude", "autocontinue")
# Each MissionItem attribute's column, named after the line: "line 4: frame" (docs/mavlink.md).
COLUMN_NAMES = {attr: f": {name}" for attr, name in (
    ("current", "current"), ("frame", "frame"), ("command", "command"), ("param1", "param1"), ("param2", "param2"),
    ("param3", "param3"), ("param4", "param4"), ("x", "latitude"), ("y", "longitude"), ("z", "altitude"),
    ("autocontinue", "autocontinue"))}
LATLON_DECIMALS = 8
VALUE_DECIMALS = 6


def _fmt(value: float, decimals: int) -> str:
    if math.isnan(value):
        # NaN ("no change", e.g. the yaw in param4) becomes 0: Mission Planner writes 0 there and
        # rejects lines with "nan" (pymavlink issue #1096), and ArduPilot's developers advise 0.
        # The Mission keeps its NaN, which MAVLink uploads and .plan files carry as they are.
        value = 0.0
    if math.isinf(value):
        raise FormatError("", "", f"{value} cannot be written to a .waypoints file")
    text = f"{value:.{decimals}f}"
    return "0." + "0" * decimals if text == "-0." + "0" * decimals else text


def waypoint_lines(mission: Mission) -> list[MissionItem]:
    """The items on lines 0..n: ArduPilot's own list, or home + the list for PX4."""
    if mission.has_home_item:
        return list(mission.mission)
    return [home_item(mission.home), *[it.replace(seq=it.seq + 1) for it in mission.mission]]


def dumps_waypoints(mission: Mission) -> str:
    lines = [HEADER]
    for i, it in enumerate(waypoint_lines(mission)):
        xy = LATLON_DECIMALS if is_global(it.frame) else VALUE_DECIMALS
        fields = [str(i), str(it.current), str(it.frame), str(it.command),
                  _fmt(it.param1, VALUE_DECIMALS), _fmt(it.param2, VALUE_DECIMALS),
                  _fmt(it.param3, VALUE_DECIMALS), _fmt(it.param4, VALUE_DECIMALS),
                  _fmt(it.x, xy), _fmt(it.y, xy), _fmt(it.z, VALUE_DECIMALS), str(it.autocontinue)]
        lines.append("\t".join(fields))
    return "\n".join(lines) + "\n"


def dumps_items(items: list[MissionItem]) -> str:
    """A fence or rally list as a ``QGC WPL 110`` file: one line per item, from seq 0, no home
    line. This is what MAVProxy's ``fence load`` / ``rally load`` read (pymavlink's
    MissionItemProtocol_Fence / _Rally, which fall back to QGC WPL 110 files) and what it
    writes with ``fence save`` / ``rally save``; Mission Planner saves and loads its fence and
    rally lists in the same layout. The legacy ``RALLY lat lon alt ...`` format is not written:
    pymavlink's loader for it multiplies the altitude by 1000 (MissionItemProtocol_Rally.load)."""
    lines = [HEADER]
    for i, it in enumerate(items):
        xy = LATLON_DECIMALS if is_global(it.frame) else VALUE_DECIMALS
        fields = [str(i), "0", str(it.frame), str(it.command),
                  _fmt(it.param1, VALUE_DECIMALS), _fmt(it.param2, VALUE_DECIMALS),
                  _fmt(it.param3, VALUE_DECIMALS), _fmt(it.param4, VALUE_DECIMALS),
                  _fmt(it.x, xy), _fmt(it.y, xy), _fmt(it.z, VALUE_DECIMALS), str(it.autocontinue)]
        lines.append("\t".join(fields))
    return "\n".join(lines) + "\n"


def dumps_fence(mission: Mission) -> str:
    return dumps_items(mission.fence)


def dumps_rally(mission: Mission) -> str:
    return dumps_items(mission.rally)


def _lines_after_header(text: str, label: str) -> list[str]:
    """The file's lines, its ``QGC WPL 110`` header checked (a byte-order mark before it is dropped)."""
    if text.startswith("\ufeff"):
        text = text[1:]
    lines = text.splitlines()
    if not lines or lines[0].strip() != HEADER:
        first = lines[0].strip() if lines else ""
        raise FormatError(label, "line 1", f"expected the header {HEADER!r}, got {first[:40]!r}")
    return lines


def loads_items(text: str, label: str, mission_type: int) -> list[MissionItem]:
    """Fence or rally items from a ``QGC WPL 110`` file written by dumps_items (or MAVProxy,
    or Mission Planner): every line is an item, numbered again from 0."""
    items, _ = _parse_lines(_lines_after_header(text, label), label)
    return renumber(items, mission_type)  # as Mission.assemble numbers a fence or rally list


def read_items(path: str | Path, mission_type: int) -> list[MissionItem]:
    label = str(path)
    return loads_items(read_text_file(Path(path), label, FormatError, encoding="utf-8", kind="waypoints"), label,
                       mission_type)


def loads_waypoints(text: str, label: str = "<waypoints>", autopilot: str = "ardupilot") -> Mission:
    """A Mission from .waypoints text. Line 0 is home: kept as ArduPilot's seq 0, dropped for PX4.

    Tolerates what other tools write: CRLF, blank lines, ``#`` comments (pymavlink), spaces
    instead of tabs, and Mission Planner's home written with command 0 (pymavlink turns it
    into NAV_WAYPOINT, as here). The index column must run 0, 1, 2, ... as the lines do.
    """
    items, places = _parse_lines(_lines_after_header(text, label), label, home_line=True)
    if not items:
        raise FormatError(label, "line 2", "no home line (a QGC WPL 110 file starts with home on its first line)")
    if autopilot not in MISSION_AUTOPILOTS:
        raise FormatError(label, "", f"unknown autopilot {autopilot!r} (expected {' or '.join(MISSION_AUTOPILOTS)})")
    # Line 0 becomes the planned home (QGC's _loadTextMissionFile does the same); for
    # ArduPilot, Mission.assemble puts the seq 0 placeholder back in front of the items.
    # Mission Planner sometimes writes it with command 0, which pymavlink also accepts.
    first = items[0]
    if not is_global(first.frame):
        raise FormatError(label, places[0].prefix, f"the home line must have a global frame (0, 3 or 10), got {first.frame}")
    home = GeoPoint(first.x, first.y, first.z)
    return Mission.assemble(autopilot, home, items[1:], places=ItemPlaces(label, places[0], {MISSION: places[1:]}))


def _parse_lines(lines: list[str], label: str, home_line: bool = False) -> tuple[list[MissionItem], list[Place]]:
    """The items of every line after the header (blank and ``#`` lines skipped), each checked
    (mavplan.mission.item_checks), with its place in the file. Mission Planner writes home with command
    0, which is taken for NAV_WAYPOINT on the home line."""
    items: list[MissionItem] = []
    places: list[Place] = []
    for number, line in enumerate(lines[1:], start=2):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        place = Place(f"line {number}", COLUMN_NAMES)
        it = _parse_line(stripped, label, number, len(items))
        home = home_line and not items
        found = item_problem(it.replace(command=MAV.MAV_CMD_NAV_WAYPOINT) if home and it.command == 0 else it)
        if found is not None:
            raise FormatError(label, place.field(found[0]), found[1])
        items.append(it)
        places.append(place)
    problem = count_problem(len(items))
    if problem is not None:
        raise FormatError(label, "", problem)
    return items, places


def _parse_line(line: str, label: str, number: int, index: int) -> MissionItem:
    """The item on one line, whose index column must be ``index``."""
    parts = line.split("\t") if "\t" in line else line.split()
    parts = [p.strip() for p in parts]
    if len(parts) != len(FIELDS):
        raise FormatError(label, f"line {number}", f"expected {len(FIELDS)} tab-separated fields "
                                                   f"({' '.join(FIELDS)}), got {len(parts)}")
    ints: dict[str, int] = {}
    for k in (0, 1, 2, 3, 11):
        try:
            ints[FIELDS[k]] = int(parts[k])
        except ValueError:
            raise FormatError(label, f"line {number}: {FIELDS[k]}", f"must be an integer, got {parts[k][:40]!r}") \
                from None
    if ints["index"] != index:
        raise FormatError(label, f"line {number}: index", f"{ints['index']} where {index} belongs (the indices run "
                                                          "0, 1, 2, ... in the order of the lines)")
    floats: dict[str, float] = {}
    for k in range(4, 11):
        try:
            floats[FIELDS[k]] = float(parts[k])
        except ValueError:
            raise FormatError(label, f"line {number}: {FIELDS[k]}", f"must be a number, got {parts[k][:40]!r}") \
                from None
    return MissionItem(seq=0, frame=ints["frame"], command=ints["command"], current=ints["current"],
                       autocontinue=ints["autocontinue"], param1=floats["param1"], param2=floats["param2"],
                       param3=floats["param3"], param4=floats["param4"], x=floats["latitude"],
                       y=floats["longitude"], z=floats["altitude"])


def read_waypoints(path: str | Path, autopilot: str = "ardupilot") -> Mission:
    label = str(path)
    text = read_text_file(Path(path), label, FormatError, encoding="utf-8", kind="waypoints")
    return loads_waypoints(text, label, autopilot)


__all__ = ["dumps_waypoints", "loads_waypoints", "read_waypoints", "waypoint_lines", "HEADER",
           "dumps_items", "dumps_fence", "dumps_rally", "loads_items", "read_items"]
