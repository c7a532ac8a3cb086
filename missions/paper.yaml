# The paper's set-up: a 100 m square, a circle and two polygons, obstacles grown by the wingspan,
# and the five start/goal pairs of its Table 1. Local metres, x east and y north of `origin`.
name: paper
origin: {lat: -35.363262, lon: 149.165237, alt: 584.0}   # geodetic point of local (0, 0); alt in m AMSL
area: [[0, 0], [100, 0], [100, 100], [0, 100]]           # operating area polygon
vehicle: {wingspan: 2.0, altitude: 20.0, speed: 5.0, autopilot: ardupilot}   # altitude above home, m; speed m/s
obstacles:
  - circle: {center: [30, 40], radius: 12}
  - polygon: [[52, 62], [80, 66], [78, 86], [56, 82]]
  - polygon: [[60, 20], [85, 25], [80, 45], [62, 40]]
queries:
  - {start: [10, 90], goal: [90, 20]}
  - {start: [10, 10], goal: [50, 60]}
  - {start: [80, 5],  goal: [60, 90]}
  - {start: [70, 10], goal: [10, 80]}
  - {start: [5, 60],  goal: [95, 70]}
# The paper's own planner settings (section 2.1: 1500 uniform nodes; 2.2: 1000 random Voronoi
# sites); `mavplan planners` lists what preset paper sets. Without this section the planners'
# defaults apply.
planners:
  prm: {preset: paper, nodes: 1500}
  voronoi: {preset: paper, points: 1000}
