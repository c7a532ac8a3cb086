"""Obstacles from GeoJSON files (RFC 7946: FeatureCollection or Feature, positions [lon, lat]):
Polygon and MultiPolygon outer rings, Points with a radius, heights from the properties."""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from mavplan.errors import ScenarioError
from mavplan.frame import LocalFrame
from mavplan.humanize import number
from mavplan.scenario.fields import PointBudget, join, short
from mavplan.scenario.model import (DEFAULT_LEVEL_HEIGHT_M, MAX_ALTITUDE_M, MAX_RADIUS_M, CircleObstacle, Obstacle, PolygonObstacle)
from mavplan.scenario.rings import polygon_ring


class GeoJsonReader:
    """Obstacles from a GeoJSON FeatureCollection in lon/lat (RFC 7946 axis order)."""

    def __init__(self, label: str, frame: LocalFrame, budget: "PointBudget | None" = None,
                 level_height: float = DEFAULT_LEVEL_HEIGHT_M):
        self.label = label
        self.frame = frame
        self.budget = budget or PointBudget(label)
        self.level_height = level_height

    def fail(self, fld: str, problem: str) -> None:
        raise ScenarioError(self.label, fld, problem)

    def obstacles(self, doc: Any) -> list[Obstacle]:
        if not isinstance(doc, dict) or "type" not in doc:
            self.fail("type", "expected a GeoJSON object with a 'type'")
        kind = doc["type"]
        if kind == "FeatureCollection":
            feats = doc.get("features")
            if not isinstance(feats, list):
                self.fail("features", "expected a list of features")
            items = [(f"features[{i}]", f) for i, f in enumerate(feats)]
        elif kind == "Feature":
            items = [("", doc)]
        else:
            self.fail("type", f"expected FeatureCollection or Feature, got {short(kind)}")
        out: list[Obstacle] = []
        for fld, feat in items:
            out.extend(self.feature(feat, fld))
        if not out:
            self.fail("features", "no obstacle geometry in file")
        return out

    def feature(self, feat: Any, fld: str) -> list[Obstacle]:
        if not isinstance(feat, dict) or feat.get("type") != "Feature":
            self.fail(fld or "(top level)", "expected a Feature")
        geom = feat.get("geometry")
        props = feat.get("properties") or {}
        gfld = join(fld, "geometry")
        if not isinstance(geom, dict):
            self.fail(gfld, "missing geometry")
        gtype = geom.get("type")
        coords = geom.get("coordinates")
        cfld = join(gfld, "coordinates")
        height = self.height(props, join(fld, "properties")) if isinstance(props, dict) else None
        if gtype == "Polygon":
            return [PolygonObstacle(self.ring(coords, f"{cfld}[0]", outer=coords), cfld, height)]
        if gtype == "MultiPolygon":
            if not isinstance(coords, list) or not coords:
                self.fail(cfld, "expected a list of polygons")
            return [PolygonObstacle(self.ring(p, f"{cfld}[{i}][0]", outer=p), f"{cfld}[{i}]", height)
                    for i, p in enumerate(coords)]
        if gtype == "Point":
            if not isinstance(props, dict) or "radius_m" not in props:
                self.fail(join(fld, "properties.radius_m"), "a Point obstacle needs a radius_m property")
            radius = self.num(props["radius_m"], join(fld, "properties.radius_m"))
            if radius <= 0:
                self.fail(join(fld, "properties.radius_m"), f"must be positive, got {number(radius)}")
            if radius > MAX_RADIUS_M:
                self.fail(join(fld, "properties.radius_m"), f"must be at most {number(MAX_RADIUS_M)}, "
                                                             f"got {number(radius)}")
            xy = self.lonlat(coords, cfld)
            return [CircleObstacle((float(xy[0]), float(xy[1])), radius, cfld, height)]
        self.fail(join(gfld, "type"), f"unsupported geometry {short(gtype)} (use Polygon, MultiPolygon or Point)")
        return []

    def height(self, props: dict, fld: str) -> float | None:
        """A feature's height in metres: ``height_m``, else OpenStreetMap's ``height`` (metres,
        a number or text such as "12", "12.5 m"), else ``building:levels`` times the level
        height; None when it gives none (the obstacle then blocks at every altitude)."""
        if "height_m" in props:
            value = self.num(props["height_m"], join(fld, "height_m"))
            key = "height_m"
        elif "height" in props:
            key = "height"
            value = self.osm_number(props, fld, key, "a height in metres (a number, or text like \"12\" or "
                                                     "\"12.5 m\")")
        elif "building:levels" in props:
            key = "building:levels"
            value = self.osm_number(props, fld, key, "a number of levels") * self.level_height
        else:
            return None
        if not 0 < value < MAX_ALTITUDE_M:  # type: ignore[operator]
            self.fail(join(fld, key), f"a height must be positive and below {number(MAX_ALTITUDE_M)} m, "
                                       f"got {number(value)}")
        return float(value)  # type: ignore[arg-type]

    def osm_number(self, props: dict, fld: str, key: str, what: str) -> float:
        """An OpenStreetMap number property (``height``, ``building:levels``), or the error."""
        value = _osm_metres(props[key])
        if value is None:
            self.fail(join(fld, key), f"expected {what}, got {short(props[key])}")
        return value  # type: ignore[return-value]

    def num(self, v: Any, fld: str) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
            self.fail(fld, f"expected a finite number, got {short(v)}")
        return float(v)

    def lonlat(self, pos: Any, fld: str) -> np.ndarray:
        self.budget.take(fld, self.label)
        if not isinstance(pos, list) or len(pos) < 2:
            self.fail(fld, f"expected a position [lon, lat], got {short(pos)}")
        lon, lat = self.num(pos[0], f"{fld}[0]"), self.num(pos[1], f"{fld}[1]")
        if not -180 <= lon <= 180:
            self.fail(f"{fld}[0]", f"longitude must be between -180 and 180, got {number(lon)}")
        if not -90 <= lat <= 90:
            self.fail(f"{fld}[1]", f"latitude must be between -90 and 90, got {number(lat)}")
        return self.frame.to_local(lat, lon)

    def ring(self, rings: Any, fld: str, outer: Any) -> np.ndarray:
        # Only the outer ring matters: holes (courtyards) are conservatively treated as solid.
        if not isinstance(outer, list) or not outer or not isinstance(outer[0], list):
            self.fail(fld[:-3], "expected a list of linear rings")
        return polygon_ring([self.lonlat(p, f"{fld}[{i}]") for i, p in enumerate(outer[0])], fld, self.fail)


_OSM_NUMBER = re.compile(r"^\s*([0-9]+(?:\.[0-9]+)?)\s*(?:m)?\s*$")


def _osm_metres(value: Any) -> float | None:
    """An OpenStreetMap height or level count: a finite number, or text "12", "12.5", "12 m"."""
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, str):
        m = _OSM_NUMBER.match(value)
        return float(m.group(1)) if m else None
    return None
