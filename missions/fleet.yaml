# Three copters in one 120 m square, their straight lines crossing in the middle: a fleet
# planned and flown together, kept 5 m apart (mavplan plan / mavplan fly with --connect NAME=URL).
name: fleet
origin: {lat: -35.363262, lon: 149.165237, alt: 584.0}
area: [[0, 0], [120, 0], [120, 120], [0, 120]]
vehicle: {wingspan: 1.0, altitude: 15.0, speed: 5.0, autopilot: ardupilot}
obstacles:
  - circle: {center: [35, 80], radius: 8}
  - polygon: [[75, 30], [92, 34], [88, 50], [72, 46]]
queries:
  - {start: [10, 60], goal: [110, 60]}
  - {start: [60, 10], goal: [60, 110]}
  - {start: [15, 15], goal: [105, 105]}
mission: {end: land}
fleet:
  - {name: alpha, queries: [0], sysid: 1}
  - {name: bravo, queries: [1], sysid: 2}
  - {name: charlie, queries: [2], sysid: 3}
separation: {horizontal_m: 5}
