# made by benchmarks/make_plane_maps.py --seeds 17 --size 650x420 --obstacles 10 --speed 18 --gap 50
name: plane-field-17
origin: {lat: -35.363262, lon: 149.165237, alt: 584.0}
area:
- [0, 0]
- [650.0, 0]
- [650.0, 420.0]
- [0, 420.0]
vehicle: {type: plane, wingspan: 2.0, altitude: 40.0, speed: 18.0, autopilot: ardupilot}
obstacles:
- circle:
    center: [191.0, 173.5]
    radius: 19.2
- polygon:
  - [530.6, 308.3]
  - [587.6, 309.5]
  - [587.3, 324.4]
  - [530.3, 323.2]
- polygon:
  - [288.9, 333.8]
  - [315.9, 333.8]
  - [315.9, 354.9]
  - [288.9, 354.9]
- circle:
    center: [555.8, 231.0]
    radius: 19.9
- polygon:
  - [388.6, 197.7]
  - [412.0, 197.7]
  - [412.0, 231.6]
  - [388.6, 231.6]
- polygon:
  - [326.2, 246.3]
  - [317.9, 275.7]
  - [299.1, 254.3]
- circle:
    center: [334.3, 123.8]
    radius: 13.0
- polygon:
  - [242.6, 29.6]
  - [282.6, 69.4]
  - [275.1, 77.0]
  - [235.1, 37.2]
- polygon:
  - [404.3, 312.7]
  - [413.5, 341.8]
  - [383.7, 330.7]
- polygon:
  - [303.2, 195.7]
  - [263.3, 211.9]
  - [259.4, 202.3]
  - [299.3, 186.1]
queries:
- start: [60.0, 268.0]
  goal: [470.0, 167.3]
- start: [450.0, 107.4]
  goal: [180.0, 267.5]
