# An L-shaped field of about 40,000 m2 with a barn, a pylon, a tree line and a pond inside it,
# turned 23 degrees from north: the field of the survey bars (benchmarks/check_survey.py,
# benchmarks/check_survey_flight.py). Made for the bars; the survey code was not tuned on it.
name: l-field
origin: {lat: -35.1042, lon: 147.3671, alt: 182.0}
area: [[-119.87, -30.00], [269.33, -30.00], [269.33, 286.65], [-119.87, 286.65]]
vehicle: {wingspan: 2.0, altitude: 30.0, speed: 5.0, autopilot: ardupilot}
obstacles:
  - polygon: [[126.35, 86.22], [155.81, 98.73], [148.00, 117.14], [118.54, 104.63]]
    name: barn
  - circle: {center: [182.89, 144.99], radius: 3.0}
    name: pylon
  - polygon: [[-36.44, 134.84], [15.32, 217.65], [11.93, 219.77], [-39.83, 136.96]]
    name: tree line
  - polygon: [[50.49, 81.18], [45.05, 90.75], [31.44, 87.00], [19.69, 82.22], [11.09, 71.15], [21.85, 64.57], [29.58, 57.25], [42.04, 62.62], [48.92, 71.44]]
    name: pond
surveys:
  - name: field
    polygon: [[0.00, 0.00], [239.33, 101.59], [202.21, 189.04], [68.74, 132.38], [15.99, 256.65], [-89.87, 211.72]]
    spacing: 20
    start: [-7.95, -19.67]
