# hand-made: a square field, three queries; starts in corners and one 20 m from an obstacle
name: plane-field-d
origin: {lat: -35.363262, lon: 149.165237, alt: 584.0}
area: [[0,0],[500,0],[500,500],[0,500]]
vehicle: {wingspan: 2.0, altitude: 45, speed: 16, type: plane, max_bank_deg: 45, autopilot: ardupilot}
obstacles:
  - polygon: [[100,100],[150,100],[150,150],[100,150]]
  - circle: {center: [250, 250], radius: 30}
  - polygon: [[350,80],[400,90],[390,150],[340,140]]
  - polygon: [[80,330],[130,320],[140,380],[90,390]]
  - circle: {center: [380, 380], radius: 20}
  - circle: {center: [230, 420], radius: 15}
  - polygon: [[420,230],[460,220],[470,280],[430,290]]
  - circle: {center: [250, 100], radius: 14}
  - polygon: [[30,200],[70,190],[60,250]]
  - circle: {center: [300, 330], radius: 10}
queries:
  - {start: [40, 460], goal: [460, 40]}
  - {start: [460, 460], goal: [40, 40]}
  - {start: [250, 300], goal: [460, 180]}
