"""The report of a fleet's flight: one section per vehicle (mavplan.fly.report's, with its own
clearance, area and goals), and a table of every pair: the closest they came, when, where,
and whether the separation held, from the flown tracks side by side.

The tracks are put on one clock, the ground's: telemetry is recorded there as it arrives; a
vehicle's own log (``--log NAME=DIR``) is mapped onto it by a straight-line fit of the
vehicle's clock (time_boot_ms) against the ground's over the flight, whose slope is the rate
its clock ran at (its SITL's speedup), reported per vehicle. Two vehicles whose clocks ran at
different rates are said to (their tracks are still compared on the ground's clock).
The tracks are compared every GRID_S of the ground's clock, each interpolated between its samples.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

GRID_S = 0.05  # seconds of the ground's clock between compared positions
CLOCK_SPREAD = 0.01  # rates that differ by more than this fraction are reported


def clock_fit(ground: list, since: float | None = None) -> tuple[float, float]:
    """(rate, offset) with ground time = offset + vehicle time / rate, through the messages that
    came soonest: a message is late by what its link and the ground's threads delay it, never
    early, so the line is fitted to the earliest arrival in each of 20 spans of vehicle time
    (from ``since`` on the ground's clock: before the flight, the links wait while the fleet is
    planned)."""
    rows = [(t, s.t) for t, s in ground if since is None or t >= since]
    if len(rows) < 4:
        return 1.0, 0.0
    g, v = np.array(rows).T
    bins = np.digitize(v, np.linspace(v.min(), v.max() + 1e-9, 21)) - 1
    slope, offset = np.polyfit(v, g, 1)
    for _ in range(3):  # the least late message of each span, against the line so far
        late = g - (offset + slope * v)
        keep = [idx[np.argmin(late[idx])] for b in range(20) if len(idx := np.flatnonzero(bins == b))]
        if len(keep) < 2:
            break
        slope, offset = np.polyfit(v[keep], g[keep], 1)
    return float(1.0 / slope) if slope > 0 else 1.0, float(offset)


def aligned_track(name: str, result, scenario, logs: dict[str, str] | None):
    """(ground times, x, y, altitude) of a vehicle's track, from its log where given (mapped to
    the ground's clock), else from the telemetry recorded on the ground; and its source."""
    ground = result.ground[name]
    rate, offset = clock_fit(ground, result.started_at)
    if logs and name in logs:
        from mavplan.fly.logs import newest_log, read_track

        log = newest_log(logs[name])
        samples = read_track(log)
        t = offset + np.array([s.t for s in samples]) / rate
        source = f"log {log}"
    else:
        samples = [s for _, s in ground]
        t = np.array([g for g, _ in ground])
        source = "telemetry"
    if not samples:
        return np.zeros(0), np.zeros((0, 3)), source, rate
    xy = np.asarray(scenario.frame.to_local(np.array([s.lat for s in samples]), np.array([s.lon for s in samples])),
                    float).reshape(-1, 2)
    return t, np.c_[xy, [s.alt_rel for s in samples]], source, rate


def pair_table(names: list[str], tracks: dict, t0: float, t1: float, separation, rate: float = 1.0) -> list[dict[str, Any]]:
    """Closest approach of every pair over [t0, t1] (ground clock), on a common grid; when, in
    seconds since ``t0`` at the vehicles' ``rate`` (their time, as the other figures are)."""
    grid = np.arange(t0, t1 + GRID_S, GRID_S)
    pos = {}
    for n in names:
        t, p, _, _ = tracks[n]
        if len(t) < 2:
            continue
        order = np.argsort(t)
        pos[n] = np.stack([np.interp(grid, t[order], p[order, k]) for k in range(3)], axis=1)
    rows = []
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            if a not in pos or b not in pos:
                rows.append({"pair": [a, b], "closest_m": None, "held": False, "why": "no track"})
                continue
            d = np.hypot(pos[a][:, 0] - pos[b][:, 0], pos[a][:, 1] - pos[b][:, 1])
            dz = np.abs(pos[a][:, 2] - pos[b][:, 2])
            counted = d if separation.vertical_m is None else np.where(dz >= separation.vertical_m, np.inf, d)
            k = int(np.argmin(counted))
            closest = float(counted[k])
            rows.append({"pair": [a, b], "closest_m": round(closest, 3) if np.isfinite(closest) else None,
                         "t": round(float(grid[k] - t0) * rate, 2), "vertical_m": round(float(dz[k]), 2),
                         "where": [[round(float(v), 2) for v in pos[a][k, :2]], [round(float(v), 2) for v in pos[b][k, :2]]],
                         "held": bool(closest >= separation.horizontal_m - 1e-9)})
    return rows


def fleet_report(result, scenario, logs: dict[str, str] | None = None) -> dict[str, Any]:
    """The fleet.json document: per vehicle, per pair, the holds, the clocks, the verdict."""
    from mavplan.fly.report import build_report
    from mavplan.scenario.fleet import member_scenario

    names = [m.name for m in scenario.fleet]
    vehicles, tracks = {}, {}
    for m in scenario.fleet:
        r = result.results.get(m.name)
        if r is None:
            continue
        own = member_scenario(scenario, m)
        track, source, truth = None, "telemetry", None
        if logs and m.name in logs:
            from mavplan.fly.logs import newest_log, read_track, read_truth

            log = newest_log(logs[m.name])
            track, source, truth = read_track(log), f"log {log}", read_truth(log)
        vehicles[m.name] = build_report(r, own, track, source, truth)
        tracks[m.name] = aligned_track(m.name, result, scenario, logs)
    t0 = result.started_at if result.started_at is not None else min((t[0] for t, *_ in tracks.values() if len(t)),
                                                                     default=0.0)
    t1 = result.ended_at if result.ended_at is not None else max((t[-1] for t, *_ in tracks.values() if len(t)),
                                                                 default=t0)
    rates = {n: round(tracks[n][3], 4) for n in tracks}
    rate = float(np.median(list(rates.values()))) if rates else 1.0
    pairs = pair_table(names, tracks, t0, t1, scenario.separation, rate)
    spread = (max(rates.values()) - min(rates.values())) / max(min(rates.values()), 1e-9) if rates else 0.0
    times = [v["flight_time_s"] for v in vehicles.values() if v.get("flight_time_s") is not None]
    ok = result.flown and all(v["ok"] for v in vehicles.values()) and all(p["held"] for p in pairs) and \
        len(vehicles) == len(names)
    return {
        "ok": bool(ok), "error": result.error, "separation": {"horizontal_m": scenario.separation.horizontal_m,
                                                             "vertical_m": scenario.separation.vertical_m},
        "separation_held": all(p["held"] for p in pairs), "pairs": pairs,
        "track_sources": {n: tracks[n][2] for n in tracks},
        "clocks": {"rates": rates, "spread": round(spread, 4), "together": bool(spread <= CLOCK_SPREAD)},
        "makespan_s": round(max(times), 2) if times else None,
        "holds": [{**e.__dict__, "t": round(e.t * rate, 2)} for e in result.events],
        "planned": result.plan.to_json() if result.plan is not None else None,
        "vehicles": vehicles,
    }


def write_fleet_report(doc: dict[str, Any], result, scenario, out_dir: str | Path) -> list[Path]:
    """fleet.json, fleet.png and each vehicle's flight.json, track.geojson and flight.png in DIR/NAME/."""
    from mavplan.atomic import write_text
    from mavplan.fly.report import write_report
    from mavplan.scenario.fleet import member_scenario

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for m in scenario.fleet:
        r = result.results.get(m.name)
        if m.name in doc["vehicles"] and r is not None and r.plan is not None:
            written += write_report(doc["vehicles"][m.name], member_scenario(scenario, m), r.plan.world, out / m.name)
    summary = {**doc, "vehicles": {n: {k: v for k, v in d.items() if k not in ("track", "planned_path_xy", "statustext")}
                                   for n, d in doc["vehicles"].items()}}
    write_text(out / "fleet.json", json.dumps(summary, indent=1) + "\n")
    written.append(out / "fleet.json")
    if result.plan is not None:
        _figure(doc, result, scenario, out / "fleet.png")
        written.append(out / "fleet.png")
    return written


def _figure(doc, result, scenario, target: Path) -> None:
    from mavplan.figures.fleet import Closest, FleetLine, fleet_figure
    from mavplan.fly.fleet_files import figure_lines

    lines = []
    for name, v in doc["vehicles"].items():
        if v["track"]:
            lat = np.array([r[1] for r in v["track"]])
            lon = np.array([r[2] for r in v["track"]])
            xy = np.asarray(scenario.frame.to_local(lat, lon), float).reshape(-1, 2)
            lines.append(FleetLine(name, xy, label=f"{name}: flown, {v['distance_m']:.0f} m"))
    worst = min((p for p in doc["pairs"] if p["closest_m"] is not None), key=lambda p: p["closest_m"], default=None)
    closest = None if worst is None else Closest(worst["closest_m"], tuple(map(tuple, worst["where"])),
                                                 f"closest: {worst['pair'][0]} and {worst['pair'][1]}, "
                                                 f"{worst['closest_m']:.2f} m")
    world = result.plan.members[0].flight.world
    verdict = "separation held" if doc["separation_held"] else "SEPARATION LOST"
    fleet_figure(f"{scenario.name}: flown tracks, {verdict}", scenario, world, lines, target, closest,
                 planned=figure_lines(result.plan))


__all__ = ["fleet_report", "write_fleet_report", "pair_table", "clock_fit", "aligned_track"]
