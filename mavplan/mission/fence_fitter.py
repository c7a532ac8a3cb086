"""The greedy coarsening of a fence's shapes until they fit the autopilot's items, never
coming within the margin of the route, never cutting an obstacle (mavplan.mission.fence_fit
says what the steps are and in which order they are taken)."""

from __future__ import annotations

import dataclasses
import heapq
import itertools
import math

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from mavplan.mission.fence_geometry import (FenceShape2D, ccw, circle_points, enclosing_circle, hull_ring, outline_of,
                                             turn_cross)
from mavplan.scenario.model import Scenario

NEAR_M = 50.0  # obstacles this close to the route must be fenced
# Beyond this, an obstacle is only ever left out, never simplified or merged: leaving it out
# costs (NEAR_M / d)^2 = 1/16 of its area per item or less, less than any step would add.
STEP_REACH_M = 4 * NEAR_M
MERGE_NEIGHBOURS = 6  # merges are tried with this many nearest groups


class Fitter:
    """Greedy coarsening of per-obstacle fence shapes until they fit ``budget`` items."""

    def __init__(self, scenario: Scenario, route, margin: float, budget: int, max_vertices: int,
                 raw: list[shapely.Geometry]):
        self.scenario = scenario
        self.route = route
        self.raw = raw  # the raw obstacles (circles as inscribed 128-gons): none may be cut by a shape
        self.raw_tree = shapely.STRtree(raw) if raw else None
        self.margin = margin
        self.budget = budget
        self.max_vertices = max_vertices
        self.groups: dict[int, FenceShape2D] = {}
        self.version: dict[int, int] = {}
        self.required: dict[int, bool] = {}
        self.distance: dict[int, float] = {}
        self.raw_area: dict[int, float] = {}
        self.neighbours: dict[int, set[int]] = {}
        self.left_out: list[tuple[int, float]] = []
        self.heap: list = []
        self.ids = itertools.count()
        self.seq = itertools.count()
        self.items = 0  # the fence items of all groups, kept up to date

    # --- measures
    def clearance(self, shape: FenceShape2D) -> float:
        if self.route.is_empty:
            return math.inf
        if shape.kind == "parts":
            return min(self.clearance(p) for p in shape.parts)
        if shape.kind == "circle":
            return float(self.route.distance(Point(shape.center))) - shape.radius
        return float(self.route.distance(Polygon(shape.ring)))

    def valid(self, shape: FenceShape2D) -> bool:
        """Keeps the margin from the route, is a simple polygon within the vertex limit, and
        touches no obstacle it does not contain whole (so that none is cut by the fence)."""
        if shape.kind == "parts":
            return all(self.valid(dataclasses.replace(p, members=shape.members)) for p in shape.parts)
        if shape.kind == "polygon":
            if len(shape.ring) < 3 or len(shape.ring) > self.max_vertices or not Polygon(shape.ring).is_valid:
                return False
        if self.clearance(shape) < self.margin - 1e-7:
            return False
        if self.raw_tree is not None:
            geom = shape.geometry()
            hits = self.raw_tree.query(geom, predicate="intersects")
            if len(set(map(int, hits)) - set(shape.members)):
                return False
        return True

    def total(self) -> int:
        return self.items

    # --- set-up
    def add(self, shape: FenceShape2D, required: bool, distance: float, raw_area: float) -> int:
        gid = next(self.ids)
        self.groups[gid] = shape
        self.items += shape.items
        self.version[gid] = 0
        self.required[gid] = required
        self.distance[gid] = distance
        self.raw_area[gid] = raw_area
        self.neighbours[gid] = set()
        return gid

    def link_neighbours(self) -> None:
        ids = list(self.groups)
        if len(ids) < 2:
            return
        centres = np.array([self._centre(self.groups[g]) for g in ids])
        k = min(MERGE_NEIGHBOURS + 1, len(ids))
        from scipy.spatial import cKDTree  # here: importing mavplan.mission.fence_fit stays light

        _, idx = cKDTree(centres).query(centres, k=k)
        for row, gid in zip(np.atleast_2d(idx), ids):
            for j in row[1:]:
                other = ids[int(j)]
                self.neighbours[gid].add(other)
                self.neighbours[other].add(gid)

    @classmethod
    def _centre(cls, shape: FenceShape2D) -> np.ndarray:
        return cls._points(shape).mean(axis=0)

    @classmethod
    def _points(cls, shape: FenceShape2D) -> np.ndarray:
        if shape.kind == "parts":
            return np.concatenate([cls._points(p) for p in shape.parts])
        return circle_points(shape.center, shape.radius) if shape.kind == "circle" else shape.ring

    # --- candidate steps
    def fewer_vertices(self, shape: FenceShape2D) -> tuple[FenceShape2D, float] | None:
        """The valid one-vertex reduction that adds the least area: fill a notch (remove a
        reflex vertex) or extend the edges next to a short edge until they meet."""
        ring = shape.ring
        n = len(ring)
        if n <= 3:
            return None
        prv, nxt, nxt2 = np.roll(ring, 1, 0), np.roll(ring, -1, 0), np.roll(ring, -2, 0)
        cand: list[tuple[float, int, int]] = []  # (added area, kind 0 notch / 1 extension, index)
        cross = turn_cross(prv, ring, nxt)
        for i in np.flatnonzero(cross < 0):  # reflex in a CCW ring: removing it adds the triangle
            cand.append((-0.5 * float(cross[i]), 0, int(i)))
        # edge i -> i+1 replaced by the meeting point p of lines (prv[i], ring[i]) and (nxt2[i], nxt[i])
        d1 = ring - prv
        d2 = nxt - nxt2
        den = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
        ok = np.abs(den) > 1e-12
        diff = nxt - ring
        t = np.where(ok, (diff[:, 0] * d2[:, 1] - diff[:, 1] * d2[:, 0]) / np.where(ok, den, 1), -1)
        s = np.where(ok, (diff[:, 0] * d1[:, 1] - diff[:, 1] * d1[:, 0]) / np.where(ok, den, 1), -1)
        p = ring + t[:, None] * d1
        area = 0.5 * np.abs(turn_cross(ring, p, nxt))
        for i in np.flatnonzero(ok & (t > 0) & (s > 0)):
            cand.append((float(area[i]), 1, int(i)))
        cand.sort()
        for added, kind, i in cand[:12]:
            if kind == 0:
                new = np.delete(ring, i, axis=0)
            else:
                new = ring.copy()
                new[i] = p[i]
                new = np.delete(new, (i + 1) % n, axis=0)
            trial = FenceShape2D("polygon", shape.members, ring=ccw(new))
            # a superset by construction when simple; checked on the old vertices all the same
            if self.valid(trial) and float(shapely.distance(Polygon(trial.ring), shapely.points(ring)).max()) <= 1e-7:
                return trial, added
        return None

    def as_circle(self, shape: FenceShape2D) -> tuple[FenceShape2D, float] | None:
        if shape.kind == "circle":
            return None
        center, radius = enclosing_circle(self._points(shape))
        trial = FenceShape2D("circle", shape.members, center=center, radius=radius)
        return (trial, trial.area - shape.area) if self.valid(trial) else None

    def asoutline_of(self, shape: FenceShape2D) -> tuple[FenceShape2D, float] | None:
        """Touching obstacles as one polygon: the outline of their union (holes filled), with
        vertices taken off (fewer_vertices) while it has more than a polygon may have."""
        outline = outline_of([self._points(p) if p.kind == "circle" else p.ring for p in shape.parts], shape.members)
        while outline is not None and outline.items > self.max_vertices:
            step = self.fewer_vertices(outline)
            outline = step[0] if step else None
        if outline is None or not self.valid(outline):
            return None
        return outline, outline.area - shape.area

    def merged(self, a: FenceShape2D, b: FenceShape2D) -> list[tuple[FenceShape2D, float]]:
        pts = np.concatenate([self._points(a), self._points(b)])
        members = tuple(sorted(a.members + b.members))
        out = []
        hull = FenceShape2D("polygon", members, ring=hull_ring(pts))
        if self.valid(hull):
            out.append((hull, hull.area - a.area - b.area))
        center, radius = enclosing_circle(pts)
        circle = FenceShape2D("circle", members, center=center, radius=radius)
        if self.valid(circle):
            out.append((circle, circle.area - a.area - b.area))
        return out

    # --- the queue
    def push(self, gid: int) -> None:
        """Queue every step that involves group ``gid`` (with the versions they depend on)."""
        g = self.groups[gid]
        steps = []
        if self.distance[gid] > STEP_REACH_M:
            self.push_drop(gid)
            return
        if g.kind == "polygon":
            for trial, added in filter(None, (self.fewer_vertices(g), self.as_circle(g))):
                steps.append((trial, added, g.items - trial.items, (gid,)))
        elif g.kind == "parts":
            hull = FenceShape2D("polygon", g.members, ring=hull_ring(self._points(g)))
            hull_step = (hull, hull.area - g.area) if self.valid(hull) else None
            for trial, added in filter(None, (self.asoutline_of(g), hull_step, self.as_circle(g))):
                steps.append((trial, added, g.items - trial.items, (gid,)))
        for other in self.neighbours[gid]:
            if other in self.groups and self.distance[other] <= STEP_REACH_M:
                for trial, added in self.merged(g, self.groups[other]):
                    steps.append((trial, added, g.items + self.groups[other].items - trial.items, (gid, other)))
        for trial, added, saved, gids in steps:
            if saved > 0:
                key = tuple((x, self.version[x]) for x in gids)
                heapq.heappush(self.heap, (max(added, 0.0) / saved, next(self.seq), "step", key, trial))
        self.push_drop(gid)

    def push_drop(self, gid: int) -> None:
        """Queue leaving the group out (never for one within NEAR_M of the route)."""
        if not self.required[gid]:
            weight = (NEAR_M / max(self.distance[gid], NEAR_M)) ** 2
            cost = self.raw_area[gid] * weight / self.groups[gid].items
            heapq.heappush(self.heap, (cost, next(self.seq), "drop", ((gid, self.version[gid]),), None))

    def run(self) -> None:
        if self.total() <= self.budget:
            return  # it fits as it is (most fences do): no step need be weighed
        for gid in list(self.groups):
            self.push(gid)
        while self.total() > self.budget and self.heap:
            _, _, kind, key, trial = heapq.heappop(self.heap)
            if any(gid not in self.groups or self.version[gid] != v for gid, v in key):
                continue  # stale: a group it involves has changed since
            gids = [gid for gid, _ in key]
            if kind == "drop":
                gid = gids[0]
                self.left_out.extend((m, self.distance[gid]) for m in self.groups[gid].members)
                self._remove(gid)
                continue
            keep = gids[0]
            for other in gids[1:]:
                self.required[keep] |= self.required[other]
                self.distance[keep] = min(self.distance[keep], self.distance[other])
                self.raw_area[keep] += self.raw_area[other]
                self.neighbours[keep] |= self.neighbours[other]
                self._remove(other)
            self.neighbours[keep].discard(keep)
            for other in self.neighbours[keep]:  # the merged group is their neighbour now
                self.neighbours[other].add(keep)
            self.items += trial.items - self.groups[keep].items
            self.groups[keep] = trial
            self.version[keep] += 1  # every queued step that involves it is stale now
            self.push(keep)

    def _remove(self, gid: int) -> None:
        self.items -= self.groups[gid].items
        del self.groups[gid]
        for other in self.neighbours.pop(gid):
            if other in self.neighbours:
                self.neighbours[other].discard(gid)


__all__ = ["Fitter", "NEAR_M"]
