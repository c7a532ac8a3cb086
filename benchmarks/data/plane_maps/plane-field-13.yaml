# made by benchmarks/make_plane_maps.py --seeds 13 --size 650x420 --obstacles 10 --speed 20 --gap 50
name: plane-field-13
origin: {lat: -35.363262, lon: 149.165237, alt: 584.0}
area:
- [0, 0]
- [650.0, 0]
- [650.0, 420.0]
- [0, 420.0]
vehicle: {type: plane, wingspan: 2.0, altitude: 40.0, speed: 20.0, autopilot: ardupilot}
obstacles:
- polygon:
  - [140.8, 348.8]
  - [128.7, 367.7]
  - [114.6, 343.4]
- polygon:
  - [105.7, 204.8]
  - [121.4, 164.0]
  - [150.0, 207.3]
- polygon:
  - [352.8, 108.8]
  - [305.7, 159.8]
  - [295.2, 150.1]
  - [342.3, 99.1]
- circle:
    center: [556.6, 59.6]
    radius: 19.0
- polygon:
  - [414.0, 171.9]
  - [396.5, 223.3]
  - [386.1, 219.8]
  - [403.6, 168.4]
- polygon:
  - [293.4, 355.1]
  - [275.7, 373.9]
  - [263.5, 351.8]
- polygon:
  - [413.5, 298.6]
  - [427.8, 329.4]
  - [394.6, 326.4]
- circle:
    center: [211.2, 60.1]
    radius: 23.9
- circle:
    center: [108.0, 85.9]
    radius: 24.0
- polygon:
  - [310.9, 211.3]
  - [341.4, 245.0]
  - [332.6, 252.9]
  - [302.2, 219.2]
queries:
- start: [60.0, 271.3]
  goal: [470.0, 254.8]
- start: [450.0, 118.1]
  goal: [180.0, 263.0]
