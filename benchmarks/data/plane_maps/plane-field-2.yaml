# made by benchmarks/make_plane_maps.py --seeds 2 --size 700x450 --obstacles 10 --speed 18 --gap 55
name: plane-field-2
origin: {lat: -35.363262, lon: 149.165237, alt: 584.0}
area:
- [0, 0]
- [700.0, 0]
- [700.0, 450.0]
- [0, 450.0]
vehicle: {type: plane, wingspan: 2.0, altitude: 40.0, speed: 18.0, autopilot: ardupilot}
obstacles:
- circle:
    center: [402.1, 305.0]
    radius: 10.8
- circle:
    center: [315.0, 284.3]
    radius: 19.5
- polygon:
  - [586.1, 263.5]
  - [610.2, 309.3]
  - [600.0, 314.7]
  - [575.9, 268.8]
- circle:
    center: [145.7, 86.6]
    radius: 23.3
- circle:
    center: [290.2, 390.8]
    radius: 21.5
- polygon:
  - [308.1, 135.0]
  - [284.3, 121.0]
  - [307.6, 102.1]
- polygon:
  - [575.8, 121.2]
  - [607.5, 121.2]
  - [607.5, 137.4]
  - [575.8, 137.4]
- circle:
    center: [362.2, 52.4]
    radius: 12.2
- polygon:
  - [513.2, 315.7]
  - [519.3, 358.9]
  - [485.6, 342.6]
- circle:
    center: [375.3, 151.2]
    radius: 11.6
queries:
- start: [60.0, 182.1]
  goal: [520.0, 197.8]
- start: [500.0, 126.6]
  goal: [180.0, 274.1]
