# A second L-shaped field of about 40,000 m2 with a barn, a pylon, a tree line and a pond inside it,
# turned 31 degrees the other way: made once the first (l-field.yaml) had been measured and looked
# at while the survey code was improved, and measured itself only with the code as it was then.
name: l-field-2
origin: {lat: -34.9871, lon: 138.6012, alt: 41.0}
area: [[-30.00, -153.61], [364.48, -153.61], [364.48, 177.34], [-30.00, 177.34]]
vehicle: {wingspan: 2.0, altitude: 30.0, speed: 5.0, autopilot: ardupilot}
obstacles:
  - polygon: [[232.41, 47.02], [258.13, 31.56], [269.46, 50.42], [243.74, 65.87]]
    name: barn
  - circle: {center: [76.15, 10.24], radius: 2.5}
    name: pylon
  - polygon: [[244.79, 118.79], [281.62, 44.16], [286.10, 46.37], [249.28, 121.00]]
    name: tree line
  - polygon: [[129.81, -25.50], [134.03, -18.78], [127.33, -11.03], [119.43, -3.29], [111.31, -7.59], [103.06, -9.43], [104.21, -17.52], [106.08, -26.22], [115.87, -30.10], [124.18, -29.52]]
    name: pond
surveys:
  - name: field
    polygon: [[0.00, 0.00], [205.72, -123.61], [334.48, 90.68], [240.19, 147.34], [162.94, 18.76], [51.50, 85.72]]
    spacing: 20
    start: [-16.47, -4.11]
