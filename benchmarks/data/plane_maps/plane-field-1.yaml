# made by benchmarks/make_plane_maps.py --seeds 1 --size 700x450 --obstacles 10 --speed 15 --gap 55
name: plane-field-1
origin: {lat: -35.363262, lon: 149.165237, alt: 584.0}
area:
- [0, 0]
- [700.0, 0]
- [700.0, 450.0]
- [0, 450.0]
vehicle: {type: plane, wingspan: 2.0, altitude: 40.0, speed: 15.0, autopilot: ardupilot}
obstacles:
- polygon:
  - [200.5, 110.3]
  - [203.4, 172.7]
  - [191.1, 173.3]
  - [188.2, 110.9]
- polygon:
  - [584.4, 374.9]
  - [615.6, 374.9]
  - [615.6, 398.2]
  - [584.4, 398.2]
- circle:
    center: [445.3, 325.5]
    radius: 22.0
- polygon:
  - [538.3, 202.1]
  - [560.9, 216.3]
  - [541.7, 229.7]
- circle:
    center: [340.8, 363.2]
    radius: 18.8
- polygon:
  - [437.9, 118.3]
  - [439.4, 153.1]
  - [415.6, 139.6]
- circle:
    center: [285.1, 160.9]
    radius: 20.4
- polygon:
  - [294.7, 72.6]
  - [275.0, 52.2]
  - [304.8, 49.3]
- circle:
    center: [102.4, 72.9]
    radius: 24.5
- polygon:
  - [285.7, 238.6]
  - [338.6, 248.0]
  - [335.7, 264.4]
  - [282.8, 255.0]
queries:
- start: [60.0, 227.1]
  goal: [520.0, 285.8]
- start: [500.0, 96.5]
  goal: [180.0, 312.7]
