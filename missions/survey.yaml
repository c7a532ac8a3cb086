# A survey: a field with a notch in its edge, a shed, a pylon and a pond in it, photographed from
# 60 m with a 24 MP camera (0.98 cm/px; 70 % side and 75 % front overlap: lanes 17.6 m apart, a
# photo every 9.8 m). `mavplan survey missions/survey.yaml` plans it; `mavplan fly missions/survey.yaml
# --survey 0 --connect URL` flies it. Local metres, x east and y north of `origin`.
name: survey
origin: {lat: -35.363262, lon: 149.165237, alt: 584.0}
area: [[-40, -40], [260, -40], [260, 170], [-40, 170]]
vehicle: {wingspan: 2.0, altitude: 60.0, speed: 6.0, autopilot: ardupilot}
obstacles:
  - polygon: [[40, 30], [62, 30], [62, 46], [40, 46]]
    name: shed
  - circle: {center: [150, 70], radius: 3}
    name: pylon
  - polygon: [[170, 10], [190, 6], [204, 18], [198, 34], [178, 36], [166, 24]]
    name: pond
surveys:
  - name: field
    polygon: [[0, 0], [220, 0], [220, 130], [120, 130], [100, 100], [80, 130], [0, 130]]
    camera: {sensor_width_mm: 23.5, sensor_height_mm: 15.6, focal_mm: 24, image_width_px: 6000, image_height_px: 4000}
    side_overlap: 70
    front_overlap: 75
    start: [-20, -20]
