# hand-made: a long field split by two blocks with a 70 m gap between them; goals 40 m from the ends
name: plane-field-c
origin: {lat: -35.363262, lon: 149.165237, alt: 584.0}
area: [[0,0],[800,0],[800,350],[0,350]]
vehicle: {wingspan: 2.0, altitude: 60, speed: 20, type: plane, max_bank_deg: 45, autopilot: ardupilot}
obstacles:
  - polygon: [[380,20],[420,20],[420,140],[380,140]]
  - polygon: [[380,210],[420,210],[420,330],[380,330]]
  - circle: {center: [200, 90], radius: 20}
  - circle: {center: [230, 270], radius: 18}
  - polygon: [[560,60],[610,50],[620,100],[570,110]]
  - polygon: [[600,240],[660,230],[650,290]]
  - circle: {center: [100, 200], radius: 15}
  - polygon: [[700,150],[730,150],[730,200],[700,200]]
  - circle: {center: [300, 175], radius: 12}
  - circle: {center: [520, 175], radius: 12}
queries:
  - {start: [40, 175], goal: [760, 280]}
  - {start: [740, 60], goal: [50, 300]}
