# A field sized for a fixed-wing aircraft: a no-fly circle and two blocks a few hundred metres
# apart, one crossing with a long first leg due east (the take-off heading). Local metres.
name: plane
origin: {lat: -35.363262, lon: 149.165237, alt: 584.0}
area: [[0, 0], [2200, 0], [2200, 1400], [0, 1400]]
vehicle: {type: plane, wingspan: 2.0, altitude: 80.0, speed: 20.0, autopilot: ardupilot}
obstacles:
  - circle: {center: [1050, 700], radius: 160}
  - polygon: [[550, 150], [750, 150], [750, 450], [550, 450]]
  - polygon: [[1350, 850], [1600, 850], [1600, 1150], [1350, 1150]]
queries:
  - {start: [250, 720], goal: [1950, 760]}
