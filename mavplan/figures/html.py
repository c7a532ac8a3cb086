"""One self-contained HTML page of a scenario or a plan, for any browser, offline.

The map is inline SVG in local metres (y flipped to point up), no map tiles and no network:
the area, the obstacles raw, grown and flown over, the fence, the rally points, the queries,
and every planner's raw and smoothed paths with their waypoints numbered by mission sequence
number. Every layer can be switched on and off; the mouse wheel zooms, dragging pans, and the
pointer's latitude and longitude are shown (from a cubic fit of the local frame, computed here
with pyproj; its error is given in the page). A URL fragment ``#hide=raw,grown`` hides layers
when the page opens.

Elements carry ``data-`` attributes (``data-layer``, ``data-kind="path"`` with
``data-planner`` and ``data-query``, ``data-kind="waypoint"`` with ``data-seq``,
``data-kind="query"``) so that a script or a test can read the page.
"""

from __future__ import annotations

import html
import json
from typing import Any, Iterable, Sequence

import numpy as np
import shapely

from mavplan.figures.map import GROWN_COLOUR, OVERFLOWN_COLOUR, RAW_COLOUR, query_colour

FIT_GRID = 12  # points per side of the grid the lat/lon fit is made on


_U = [1.0]  # metres per screen pixel of the whole map, set per page (markers and text scale with it)


def _u(k: float) -> str:
    return _f(k * _U[0])


def _f(v: float) -> str:
    return f"{v:.2f}".rstrip("0").rstrip(".")


def _pts(xy: np.ndarray) -> str:
    """SVG points of local metres: y up becomes y down."""
    xy = np.asarray(xy, float).reshape(-1, 2)
    return " ".join(f"{_f(x)},{_f(-y)}" for x, y in xy)


def _path_d(geoms: Iterable) -> str:
    """One SVG path of every ring of the polygons in ``geoms`` (holes kept, even-odd fill)."""
    parts = []
    for poly in shapely.get_parts(np.asarray(list(geoms), dtype=object).ravel()):
        if poly.geom_type != "Polygon" or poly.is_empty:
            continue
        for ring in shapely.get_rings(poly):
            xy = shapely.get_coordinates(ring)[:-1]
            if len(xy):
                parts.append("M" + " L".join(f"{_f(x)},{_f(-y)}" for x, y in xy) + " Z")
    return " ".join(parts)


def _layer(name: str, label: str, body: str, checked: bool = True) -> tuple[str, str, bool, str]:
    """(name, label in the switches, shown at first, the SVG group)."""
    return name, label, checked, f'<g data-layer="{html.escape(name)}" class="layer">{body}</g>'


def latlon_fit(scenario, bounds: Sequence[float]) -> dict[str, Any]:
    """Cubic polynomials lat(x, y) and lon(x, y) over the map, and their largest error (deg)."""
    xmin, ymin, xmax, ymax = bounds
    cx, cy = 0.5 * (xmin + xmax), 0.5 * (ymin + ymax)
    sx, sy = max(0.5 * (xmax - xmin), 1.0), max(0.5 * (ymax - ymin), 1.0)
    gx, gy = np.meshgrid(np.linspace(xmin, xmax, FIT_GRID), np.linspace(ymin, ymax, FIT_GRID))
    x, y = gx.ravel(), gy.ravel()
    lat, lon = scenario.frame.to_geodetic(np.c_[x, y])
    u, v = (x - cx) / sx, (y - cy) / sy
    terms = [(i, j) for i in range(4) for j in range(4 - i)]
    a = np.stack([u ** i * v ** j for i, j in terms], axis=1)
    c_lat = np.linalg.lstsq(a, np.asarray(lat), rcond=None)[0]
    c_lon = np.linalg.lstsq(a, np.asarray(lon), rcond=None)[0]
    # the error on a finer grid than the fit's
    fx, fy = np.meshgrid(np.linspace(xmin, xmax, 3 * FIT_GRID), np.linspace(ymin, ymax, 3 * FIT_GRID))
    fx, fy = fx.ravel(), fy.ravel()
    t_lat, t_lon = scenario.frame.to_geodetic(np.c_[fx, fy])
    fu, fv = (fx - cx) / sx, (fy - cy) / sy
    b = np.stack([fu ** i * fv ** j for i, j in terms], axis=1)
    err = float(max(np.abs(b @ c_lat - t_lat).max(), np.abs(b @ c_lon - t_lon).max()))
    return {"c": [cx, cy], "s": [sx, sy], "terms": terms, "lat": c_lat.tolist(), "lon": c_lon.tolist(), "err": err}


def _world_layers(scenario, world) -> list:
    xmin, ymin, xmax, ymax = world.area.bounds
    layers = [_layer("area", "area", f'<path d="{_path_d([world.area])}" fill="none" stroke="black" '
                                     'stroke-width="1.5"/>')]
    layers.append(_layer("grown", f"grown by the wingspan ({world.inflation:g} m)",
                         f'<path d="{_path_d(world.inflated)}" fill="{GROWN_COLOUR}" fill-rule="nonzero" '
                         'stroke="none"/>'))
    layers.append(_layer("raw", "obstacles that block",
                         f'<path d="{_path_d([ob.polygon() for ob in world.obstacles])}" fill="{RAW_COLOUR}" '
                         'stroke="none"/>'))
    if world.overflown:
        v = scenario.vehicle
        layers.append(_layer("overflown", f"flown over at {v.altitude:g} m (tops {v.vertical_clearance:g} m or "
                                          "more below)",
                             f'<path d="{_path_d([ob.polygon() for ob in world.overflown])}" '
                             f'fill="{OVERFLOWN_COLOUR}" fill-opacity="0.8" stroke="#8a7a5c" stroke-width="0.6"/>'))
    layers.append(_layer("free", "free-space boundary", f'<path d="{_path_d([world.free])}" fill="none" '
                                                        'stroke="#b03030" stroke-width="0.6" stroke-dasharray="2 2"/>',
                         checked=False))
    return layers


def _fence_layer(fences) -> tuple | None:
    """The fences of the missions, each distinct shape once (dashed: the inclusion ring)."""
    seen, body = set(), []
    for _, fitted, _ in fences:
        if fitted is None:
            continue
        shapes = [("inclusion", np.asarray(fitted.inclusion, float))]
        shapes += [("exclusion", np.asarray(s.ring, float)) if s.kind == "polygon" else
                   ("circle", np.array([*s.center, s.radius], float)) for s in fitted.shapes]
        for kind, data in shapes:
            key = (kind, tuple(np.round(data, 2).ravel()))
            if key in seen:
                continue
            seen.add(key)
            if kind == "circle":
                body.append(f'<circle cx="{_f(data[0])}" cy="{_f(-data[1])}" r="{_f(data[2])}" fill="none" '
                            'stroke="#d000d0" stroke-width="1"/>')
            else:
                dash = ' stroke-dasharray="6 3"' if kind == "inclusion" else ""
                body.append(f'<polygon points="{_pts(data)}" fill="none" stroke="#d000d0" stroke-width="1"{dash}/>')
    if not body:
        return None
    return _layer("fence", "geofence (dashed: inclusion)", "".join(body))


def _queries_layer(scenario) -> tuple:
    body = []
    for i, q in enumerate(scenario.queries):
        c = query_colour(i)
        body.append(f'<g data-kind="query" data-query="{i}">'
                    f'<circle cx="{_f(q.start[0])}" cy="{_f(-q.start[1])}" r="{_u(5)}" fill="{c}" stroke="black" '
                    f'stroke-width="1"/><text x="{_f(q.start[0])}" y="{_f(-q.start[1])}" dx="{_u(6)}" dy="{_u(-6)}" '
                    f'class="label">S{i}</text>'
                    f'<rect x="{_f(q.goal[0] - 5 * _U[0])}" y="{_f(-q.goal[1] - 5 * _U[0])}" width="{_u(10)}" '
                    f'height="{_u(10)}" fill="{c}" stroke="black" stroke-width="1" '
                    f'transform="rotate(45 {_f(q.goal[0])} {_f(-q.goal[1])})"/>'
                    f'<text x="{_f(q.goal[0])}" y="{_f(-q.goal[1])}" dx="{_u(7)}" dy="{_u(-7)}" class="label">F{i}'
                    '</text></g>')
    return _layer("queries", "starts (S) and goals (F)", "".join(body))


def _rally_layer(scenario) -> tuple | None:
    if not scenario.rally:
        return None
    u = _U[0]
    body = "".join(f'<polygon data-kind="rally" points="{_f(x)},{_f(-y - 7 * u)} {_f(x - 6 * u)},{_f(-y + 5 * u)} '
                   f'{_f(x + 6 * u)},{_f(-y + 5 * u)}" fill="white" stroke="black" stroke-width="1.2"/>'
                   for x, y in scenario.rally)
    return _layer("rally", "rally points", body)


def _planner_layer(name: str, results, seqs: dict) -> tuple:
    body = []
    for r in results:
        if not r.found:
            continue
        c = query_colour(r.query)
        seq = seqs.get((name, r.query))
        wps = []
        for k, (x, y) in enumerate(np.asarray(r.smoothed, float)):
            s = int(seq[k]) if seq is not None and k < len(seq) else -1
            label = (f'<text x="{_f(x)}" y="{_f(-y)}" dx="{_u(3)}" dy="{_u(10)}" class="seq">{s}</text>'
                     if s >= 0 else "")
            wps.append(f'<g data-kind="waypoint" data-seq="{s}"><circle cx="{_f(x)}" cy="{_f(-y)}" r="{_u(2.5)}" '
                       f'fill="{c}" stroke="black" stroke-width="0.6"/>{label}</g>')
        body.append(f'<g data-kind="path" data-planner="{html.escape(name)}" data-query="{r.query}" '
                    f'data-length="{r.smoothed_length_m:.2f}">'
                    f'<title>{html.escape(name)} q{r.query}: {r.smoothed_length_m:.1f} m</title>'
                    f'<polyline class="raw" points="{_pts(r.path)}" fill="none" stroke="{c}" stroke-width="1" '
                    f'stroke-dasharray="4 3" opacity="0.8"/>'
                    f'<polyline class="smoothed" points="{_pts(r.smoothed)}" fill="none" stroke="{c}" '
                    f'stroke-width="2.4"/>{"".join(wps)}</g>')
    found = sum(r.found for r in results)
    return _layer(f"planner:{name}", f"{name}: {found} path{'s' if found != 1 else ''}, waypoints (mission seq)",
                  "".join(body))


def _set_unit(world) -> None:
    """Markers and text are sized for the whole map on a screen about 800 pixels across."""
    xmin, ymin, xmax, ymax = world.area.bounds
    _U[0] = 1.08 * max(xmax - xmin, ymax - ymin) / 800.0


def page(scenario, world, layers: list, title: str) -> str:
    """The HTML document: the SVG map, the layer switches, and the pointer readout."""
    xmin, ymin, xmax, ymax = world.area.bounds
    pad = 0.04 * max(xmax - xmin, ymax - ymin)
    view = [xmin - pad, -(ymax + pad), (xmax - xmin) + 2 * pad, (ymax - ymin) + 2 * pad]
    unit = _U[0]
    fit = latlon_fit(scenario, world.area.bounds)
    toggles = "".join(f'<label><input type="checkbox" data-layer-toggle="{html.escape(n)}"'
                      f'{" checked" if on else ""}> {html.escape(label)}</label>' for n, label, on, _ in layers)
    groups = "".join(body if on else body.replace('class="layer">', 'class="layer" style="display:none">', 1)
                     for _, _, on, body in layers)
    return _TEMPLATE.format(
        title=html.escape(title), view=" ".join(_f(v) for v in view), groups=groups, toggles=toggles,
        fit=json.dumps(fit), err_m=f"{fit['err'] * 111_320:.2g}", label_size=_f(12 * unit), seq_size=_f(9 * unit),
        origin=f"{scenario.origin.lat:.7f}, {scenario.origin.lon:.7f}")


def scenario_page(scenario, world) -> str:
    """`mavplan show -o FILE.html`: the scenario's map."""
    _set_unit(world)
    layers = _world_layers(scenario, world) + [_queries_layer(scenario)]
    rally = _rally_layer(scenario)
    if rally:
        layers.append(rally)
    return page(scenario, world, layers, f"{scenario.name}: area, obstacles and queries")


def plan_page(scenario, world, runs, seqs: dict, fences) -> str:
    """`mavplan plan --formats html`: the map, the fence and every planner's paths."""
    _set_unit(world)
    layers = _world_layers(scenario, world)
    fence = _fence_layer(fences)
    if fence:
        layers.append(fence)
    rally = _rally_layer(scenario)
    if rally:
        layers.append(rally)
    layers.append(_queries_layer(scenario))
    for run in runs:
        if run.results:
            layers.append(_planner_layer(run.results[0].planner, run.results, seqs))
    names = ", ".join(run.results[0].planner for run in runs if run.results)
    return page(scenario, world, layers, f"{scenario.name}: {names}")


_TEMPLATE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; font: 13px sans-serif; display: flex; height: 100vh; }}
#map {{ flex: 1; background: #fafafa; cursor: grab; }}
#map.dragging {{ cursor: grabbing; }}
#side {{ width: 300px; padding: 10px; overflow: auto; border-left: 1px solid #ccc; }}
#side label {{ display: block; margin: 3px 0; }}
#pointer {{ font-family: monospace; margin-top: 10px; white-space: pre; }}
svg path, svg polyline, svg polygon, svg circle, svg rect {{ vector-effect: non-scaling-stroke; }}
.label {{ font-size: {label_size}px; }}
.seq {{ font-size: {seq_size}px; fill: #222; }}
</style></head>
<body>
<svg id="map" xmlns="http://www.w3.org/2000/svg" viewBox="{view}" preserveAspectRatio="xMidYMid meet">
{groups}
</svg>
<div id="side"><b>{title}</b>
<p>Layers</p>{toggles}
<p>Wheel: zoom. Drag: pan. Double click: whole map.</p>
<div id="pointer">move the pointer over the map</div>
<p style="color:#666">Local metres: x east, y north of the origin ({origin}). Latitude and longitude from a
fit of the local frame, within {err_m} m.</p></div>
<script>
(function () {{
  const svg = document.getElementById('map');
  const fit = {fit};
  const whole = svg.getAttribute('viewBox').split(' ').map(Number);
  let view = whole.slice();
  const show = () => svg.setAttribute('viewBox', view.join(' '));
  function poly(c, x, y) {{
    const u = (x - fit.c[0]) / fit.s[0], v = (y - fit.c[1]) / fit.s[1];
    let s = 0;
    fit.terms.forEach((t, k) => {{ s += c[k] * Math.pow(u, t[0]) * Math.pow(v, t[1]); }});
    return s;
  }}
  function local(evt) {{
    const p = svg.createSVGPoint(); p.x = evt.clientX; p.y = evt.clientY;
    const q = p.matrixTransform(svg.getScreenCTM().inverse());
    return [q.x, -q.y];
  }}
  svg.addEventListener('mousemove', evt => {{
    const [x, y] = local(evt);
    document.getElementById('pointer').textContent =
      'lat ' + poly(fit.lat, x, y).toFixed(7) + '\\nlon ' + poly(fit.lon, x, y).toFixed(7) +
      '\\nx ' + x.toFixed(1) + ' m, y ' + y.toFixed(1) + ' m';
  }});
  svg.addEventListener('wheel', evt => {{
    evt.preventDefault();
    const p = svg.createSVGPoint(); p.x = evt.clientX; p.y = evt.clientY;
    const q = p.matrixTransform(svg.getScreenCTM().inverse());
    const k = evt.deltaY > 0 ? 1.2 : 1 / 1.2;
    view = [q.x - (q.x - view[0]) * k, q.y - (q.y - view[1]) * k, view[2] * k, view[3] * k];
    show();
  }}, {{passive: false}});
  let drag = null;
  svg.addEventListener('mousedown', evt => {{ drag = [evt.clientX, evt.clientY, view.slice()];
    svg.classList.add('dragging'); }});
  window.addEventListener('mouseup', () => {{ drag = null; svg.classList.remove('dragging'); }});
  window.addEventListener('mousemove', evt => {{
    if (!drag) return;
    const scale = view[2] / svg.clientWidth;
    view = [drag[2][0] - (evt.clientX - drag[0]) * scale, drag[2][1] - (evt.clientY - drag[1]) * scale,
            view[2], view[3]];
    show();
  }});
  svg.addEventListener('dblclick', () => {{ view = whole.slice(); show(); }});
  const layer = name => svg.querySelector('[data-layer="' + name + '"]');
  document.querySelectorAll('[data-layer-toggle]').forEach(box => {{
    box.addEventListener('change', () => {{
      const g = layer(box.dataset.layerToggle);
      if (g) g.style.display = box.checked ? '' : 'none';
    }});
  }});
  const hide = (location.hash.match(/hide=([^&]*)/) || [])[1];
  if (hide) decodeURIComponent(hide).split(',').forEach(name => {{
    const box = document.querySelector('[data-layer-toggle="' + name + '"]');
    if (box && box.checked) {{ box.checked = false; box.dispatchEvent(new Event('change')); }}
  }});
  svg.dataset.ready = '1';
}})();
</script>
</body></html>
"""

__all__ = ["plan_page", "scenario_page", "latlon_fit"]
