# A small airfield in lon/lat: buildings and a no-fly zone from a GeoJSON file, every point geodetic.
# Local frame: x east, y north in metres from `origin`; the file itself gives only degrees.
name: city_plane
origin: {lat: -35.3632, lon: 149.1652, alt: 585.0}   # m AMSL
area:
  - {lat: -35.3642816, lon: 149.1635495}
  - {lat: -35.3643266, lon: 149.1679508}
  - {lat: -35.3615325, lon: 149.1680828}
  - {lat: -35.3614694, lon: 149.1636596}
vehicle: {type: plane, wingspan: 2.0, altitude: 30.0, speed: 12.0, autopilot: ardupilot}
obstacles:
  - geojson: city_buildings.geojson   # 7 buildings (one a MultiPolygon, one with a courtyard) and a no-fly zone
  - circle: {center: {lat: -35.3639211, lon: 149.1649799}, radius: 9}   # tree stand
queries:
  - {start: {lat: -35.3641013, lon: 149.1637696}, goal: {lat: -35.3617128, lon: 149.1677857}}
  - {start: {lat: -35.3616677, lon: 149.1638246}, goal: {lat: -35.3641013, lon: 149.1676757}}
  - {start: {lat: -35.3641464, lon: 149.1662453}, goal: {lat: -35.3616677, lon: 149.165365}}
  - {start: {lat: -35.3630197, lon: 149.1637146}, goal: {lat: -35.3627944, lon: 149.1678407}}
  - {start: {lat: -35.3617579, lon: 149.1668504}, goal: {lat: -35.3641013, lon: 149.1647599}}
rally:
  - {lat: -35.3633803, lon: 149.1638796}
  - {lat: -35.3630197, lon: 149.1676207}
  - {lat: -35.3617128, lon: 149.1663003}
mission: {end: land}
planners:
  prm: {nodes: 2500}
