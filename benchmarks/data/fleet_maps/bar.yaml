# The fleet bar's map: three copters whose shortest routes cross near the middle of a 200 m
# square with three obstacles, kept 5 m apart. Made for the bar, not tuned on.
name: fleet-bar
origin: {lat: -35.363262, lon: 149.165237, alt: 584.0}
area: [[0, 0], [200, 0], [200, 200], [0, 200]]
vehicle: {wingspan: 1.5, altitude: 15.0, speed: 5.0, autopilot: ardupilot}
obstacles:
  - circle: {center: [60, 95], radius: 12}
  - polygon: [[120, 115], [140, 112], [145, 132], [122, 136]]
  - polygon: [[88, 145], [108, 148], [104, 162], [90, 160]]
queries:
  - {start: [10, 100], goal: [190, 110]}
  - {start: [100, 10], goal: [95, 190]}
  - {start: [20, 25], goal: [180, 175]}
mission: {end: land}
fleet:
  - {name: alpha, queries: [0], sysid: 1}
  - {name: bravo, queries: [1], sysid: 2}
  - {name: charlie, queries: [2], sysid: 3}
separation: {horizontal_m: 5}
