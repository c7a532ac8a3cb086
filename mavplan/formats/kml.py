"""KML (OGC KML 2.2) view of a mission, for Google Earth.

Coordinates are ``lon,lat,alt``. The path and waypoints use ``relativeToGround`` for
relative and terrain altitudes (relative-to-home equals above-ground only where the ground is
as high as home, which is the assumption a fixed mission altitude already makes) and
``absolute`` for AMSL ones; obstacles and fence shapes are clamped to the ground.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from mavplan.formats.base import geodesic_circle
from mavplan.formats.geojson import obstacle_rings, path_latlon
from mavplan.mission.fence_items import fence_shapes
from mavplan.dialect import command_name
from mavplan.mission.model import LOCATION_COMMANDS, MAV, Mission, is_global
from mavplan.scenario.model import Scenario

KML_NS = "http://www.opengis.net/kml/2.2"
STYLES = {  # id: (line colour aabbggrr, width, fill colour)
    "path": ("ff00ffff", 3, None),
    "obstacle": ("ff0000ff", 2, "660000ff"),
    "fence-in": ("ff00ff00", 2, "1400ff00"),
    "fence-out": ("ff0080ff", 2, "440080ff"),
}


def _altitude_mode(frame: int) -> str:
    return "absolute" if frame in (MAV.MAV_FRAME_GLOBAL, MAV.MAV_FRAME_GLOBAL_INT) else "relativeToGround"


def _coords(points: list[tuple[float, float, float]]) -> str:
    return " ".join(f"{lon:.8f},{lat:.8f},{alt:.2f}" for lat, lon, alt in points)


def _sub(parent: ET.Element, tag: str, text: str | None = None) -> ET.Element:
    el = ET.SubElement(parent, tag)
    if text is not None:
        el.text = text
    return el


def _polygon(folder: ET.Element, name: str, style: str, ring: list[tuple[float, float]]) -> None:
    pm = _sub(folder, "Placemark")
    _sub(pm, "name", name)
    _sub(pm, "styleUrl", f"#{style}")
    poly = _sub(pm, "Polygon")
    _sub(poly, "altitudeMode", "clampToGround")
    closed = list(ring) if ring[0] == ring[-1] else [*ring, ring[0]]
    _sub(_sub(_sub(poly, "outerBoundaryIs"), "LinearRing"), "coordinates", _coords([(a, b, 0.0) for a, b in closed]))


def kml_document(mission: Mission, scenario: Scenario | None = None, path_xy: np.ndarray | None = None) -> ET.Element:
    root = ET.Element("kml", xmlns=KML_NS)
    doc = _sub(root, "Document")
    _sub(doc, "name", f"mavplan: {scenario.name}" if scenario is not None else "mavplan mission")
    for sid, (line, width, fill) in STYLES.items():
        st = _sub(doc, "Style", None)
        st.set("id", sid)
        ls = _sub(st, "LineStyle")
        _sub(ls, "color", line)
        _sub(ls, "width", str(width))
        ps = _sub(st, "PolyStyle")
        _sub(ps, "color", fill or "00000000")
        _sub(ps, "fill", "1" if fill else "0")

    located = [it for it in mission.planned_items() if it.command in LOCATION_COMMANDS and is_global(it.frame)]
    frame = located[0].frame if located else MAV.MAV_FRAME_GLOBAL_RELATIVE_ALT
    alt = max((it.z for it in located if it.command != MAV.MAV_CMD_NAV_LAND), default=0.0)
    line = path_latlon(mission, scenario, path_xy)
    if len(line) >= 2:
        pm = _sub(doc, "Placemark")
        _sub(pm, "name", "planned path")
        _sub(pm, "styleUrl", "#path")
        ls = _sub(pm, "LineString")
        _sub(ls, "altitudeMode", _altitude_mode(frame))
        _sub(ls, "coordinates", _coords([(a, b, alt) for a, b in line]))

    wps = _sub(doc, "Folder")
    _sub(wps, "name", "mission items")
    home = _sub(wps, "Placemark")
    _sub(home, "name", "home")
    hp = _sub(home, "Point")
    _sub(hp, "altitudeMode", "absolute")
    _sub(hp, "coordinates", _coords([(mission.home.lat, mission.home.lon, mission.home.alt)]))
    for it in located:
        pm = _sub(wps, "Placemark")
        _sub(pm, "name", f"{it.seq} {command_name(it.command).replace('MAV_CMD_', '')}")
        pt = _sub(pm, "Point")
        _sub(pt, "altitudeMode", _altitude_mode(it.frame))
        _sub(pt, "coordinates", _coords([(it.x, it.y, it.z)]))

    if scenario is not None and scenario.obstacles:
        obs = _sub(doc, "Folder")
        _sub(obs, "name", "obstacles")
        for source, ring, _extra in obstacle_rings(scenario):
            _polygon(obs, source, "obstacle", ring)

    shapes = fence_shapes(mission.fence)
    if shapes:
        fen = _sub(doc, "Folder")
        _sub(fen, "name", "geofence")
        for s in shapes:
            style = "fence-in" if s.inclusion else "fence-out"
            label = f"{'inclusion' if s.inclusion else 'exclusion'} {s.kind} (item {s.first_seq})"
            if s.kind == "polygon":
                _polygon(fen, label, style, list(s.points))
            else:
                assert s.center is not None and s.radius is not None
                _polygon(fen, label, style, geodesic_circle(s.center[0], s.center[1], s.radius))

    if mission.rally:
        ral = _sub(doc, "Folder")
        _sub(ral, "name", "rally points")
        for it in mission.rally:
            pm = _sub(ral, "Placemark")
            _sub(pm, "name", f"rally {it.seq}")
            pt = _sub(pm, "Point")
            _sub(pt, "altitudeMode", "relativeToGround")
            _sub(pt, "coordinates", _coords([(it.x, it.y, it.z)]))
    return root


def dumps_kml(mission: Mission, scenario: Scenario | None = None, path_xy: np.ndarray | None = None) -> str:
    root = kml_document(mission, scenario, path_xy)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


__all__ = ["kml_document", "dumps_kml"]
