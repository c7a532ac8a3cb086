"""Plane maps for the flight bars: fields of a few hundred metres with about ten obstacles
(boxes, rotated blocks, triangles and circles) that a fixed-wing of 2 m wingspan flies round at
15 to 20 m/s, made from a seed:

    python benchmarks/make_plane_maps.py --out /tmp/plane-maps            # seeds 1, 2, 3
    python benchmarks/make_plane_maps.py --seeds 7 --size 700x450 --obstacles 10 --speed 18

Each map has two queries across the field and back (the second after a transit from the
first's goal). Obstacles keep a gap of ``--gap`` metres between them and from the queries'
ends, so that a plane turning at about 60 m finds its way; the layout is random otherwise.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import shapely
import yaml

ORIGIN = {"lat": -35.363262, "lon": 149.165237, "alt": 584.0}


def obstacle(rng: np.random.Generator, centre: np.ndarray) -> tuple[dict, shapely.Geometry]:
    kind = rng.choice(["box", "block", "triangle", "circle"])
    if kind == "circle":
        r = float(rng.uniform(10, 25))
        return {"circle": {"center": [round(float(centre[0]), 1), round(float(centre[1]), 1)], "radius": round(r, 1)}}, \
            shapely.Point(*centre).buffer(r)
    if kind == "triangle":
        r = rng.uniform(15, 30)
        a = rng.uniform(0, 2 * math.pi) + np.array([0, 2.1, 4.2]) + rng.uniform(-0.3, 0.3, 3)
        pts = centre + r * np.c_[np.cos(a), np.sin(a)]
    else:
        w, h = (rng.uniform(15, 45), rng.uniform(15, 45)) if kind == "box" else (rng.uniform(40, 70), rng.uniform(10, 18))
        t = rng.uniform(0, math.pi) if kind == "block" else 0.0
        corners = np.array([[-w, -h], [w, -h], [w, h], [-w, h]]) / 2
        rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
        pts = centre + corners @ rot.T
    poly = shapely.Polygon(pts)
    return {"polygon": [[round(float(x), 1), round(float(y), 1)] for x, y in pts]}, poly


def make_map(seed: int, size: tuple[float, float], count: int, speed: float, gap: float, altitude: float) -> dict:
    rng = np.random.default_rng(seed)
    w, h = size
    # goals far enough from the edges for a plane to turn or circle there
    ends = {"s0": np.array([60.0, h * rng.uniform(0.3, 0.7)]), "g0": np.array([w - 180.0, h * rng.uniform(0.35, 0.65)])}
    ends["s1"] = np.array([w - 200.0, h * rng.uniform(0.2, 0.3)])
    ends["g1"] = np.array([180.0, h * rng.uniform(0.6, 0.7)])
    keep_clear = [shapely.Point(*p).buffer(gap) for p in ends.values()]
    # the take-off runs east from the first start
    keep_clear.append(shapely.LineString([ends["s0"], ends["s0"] + [200.0, 0.0]]).buffer(gap / 2))
    shapes: list[shapely.Geometry] = []
    out: list[dict] = []
    tries = 0
    while len(out) < count and tries < 5000:
        tries += 1
        c = np.array([rng.uniform(90, w - 90), rng.uniform(50, h - 50)])
        item, geom = obstacle(rng, c)
        if any(geom.distance(s) < gap for s in shapes) or any(geom.intersects(k) for k in keep_clear):
            continue
        if not shapely.box(15, 15, w - 15, h - 15).contains(geom):
            continue
        shapes.append(geom)
        out.append(item)

    def pt(p):
        return [round(float(p[0]), 1), round(float(p[1]), 1)]

    return {"name": f"plane-field-{seed}",
            "origin": dict(ORIGIN),
            "area": [[0, 0], [w, 0], [w, h], [0, h]],
            "vehicle": {"type": "plane", "wingspan": 2.0, "altitude": altitude, "speed": speed, "autopilot": "ardupilot"},
            "obstacles": out,
            "queries": [{"start": pt(ends["s0"]), "goal": pt(ends["g0"])},
                        {"start": pt(ends["s1"]), "goal": pt(ends["g1"])}]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--size", default="700x450", help="WIDTHxHEIGHT in metres (default 700x450)")
    ap.add_argument("--obstacles", type=int, default=10)
    ap.add_argument("--speed", default="18", help="m/s, one, or one per seed (default 18)")
    ap.add_argument("--gap", type=float, default=55.0, help="metres between obstacles (default 55)")
    ap.add_argument("--altitude", type=float, default=40.0)
    ap.add_argument("--out", default="plane-maps")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    speeds = [float(s) for s in args.speed.split(",")]
    w, h = (float(v) for v in args.size.lower().split("x"))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for k, seed in enumerate(seeds):
        doc = make_map(seed, (w, h), args.obstacles, speeds[k % len(speeds)], args.gap, args.altitude)
        path = out / f"{doc['name']}.yaml"
        path.write_text(f"# made by benchmarks/make_plane_maps.py --seeds {seed} --size {args.size} "
                        f"--obstacles {args.obstacles} --speed {speeds[k % len(speeds)]:g} --gap {args.gap:g}\n"
                        + yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))
        print(path, f"{len(doc['obstacles'])} obstacles")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
