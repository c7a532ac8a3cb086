name: field-a
origin: {lat: -35.363262, lon: 149.165237, alt: 584.0}
area: [[0,0],[600,0],[600,400],[0,400]]
vehicle: {wingspan: 2.0, altitude: 60, speed: 18, type: plane, max_bank_deg: 45, autopilot: ardupilot}
obstacles:
  - polygon: [[120,60],[170,60],[170,110],[120,110]]
  - circle: {center: [250, 200], radius: 22}
  - polygon: [[330,40],[390,55],[370,110],[320,95]]
  - polygon: [[450,150],[500,150],[500,230],[450,230]]
  - circle: {center: [150, 300], radius: 18}
  - polygon: [[280,300],[340,290],[350,340],[290,350]]
  - polygon: [[520,300],[560,330],[530,370]]
  - circle: {center: [400, 260], radius: 15}
  - polygon: [[60,180],[90,170],[100,220],[70,230]]
  - circle: {center: [230, 80], radius: 12}
queries:
  - {start: [40, 40], goal: [560, 100]}
  - {start: [560, 250], goal: [60, 360]}
