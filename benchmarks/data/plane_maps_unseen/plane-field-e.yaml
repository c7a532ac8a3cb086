# hand-made: goals close beside obstacles, the second query starting near the first's goal and heading back
name: plane-field-e
origin: {lat: -35.363262, lon: 149.165237, alt: 584.0}
area: [[0,0],[650,0],[650,400],[0,400]]
vehicle: {wingspan: 2.0, altitude: 55, speed: 19, type: plane, max_bank_deg: 45, autopilot: ardupilot}
obstacles:
  - polygon: [[560,170],[600,170],[600,230],[560,230]]
  - circle: {center: [200, 200], radius: 28}
  - polygon: [[320,60],[380,70],[370,130],[310,120]]
  - polygon: [[330,270],[390,260],[400,320],[340,330]]
  - circle: {center: [480, 110], radius: 18}
  - circle: {center: [480, 300], radius: 15}
  - polygon: [[90,60],[140,50],[150,100],[100,110]]
  - polygon: [[80,300],[130,290],[120,350]]
  - circle: {center: [270, 350], radius: 12}
  - circle: {center: [590, 60], radius: 14}
queries:
  - {start: [50, 200], goal: [540, 200]}
  - {start: [590, 330], goal: [60, 40]}
