# hand-made: three queries from corner to corner, starts and goals 30 to 50 m from the edges
name: plane-field-b
origin: {lat: -35.363262, lon: 149.165237, alt: 584.0}
area: [[0,0],[700,0],[700,450],[0,450]]
vehicle: {wingspan: 2.0, altitude: 50, speed: 15, type: plane, max_bank_deg: 45, autopilot: ardupilot}
obstacles:
  - polygon: [[150,120],[210,120],[210,170],[150,170]]
  - circle: {center: [330, 230], radius: 25}
  - polygon: [[450,60],[520,80],[500,130],[440,115]]
  - polygon: [[560,250],[610,250],[610,320],[560,320]]
  - circle: {center: [120, 330], radius: 20}
  - polygon: [[250,360],[310,350],[320,400],[260,410]]
  - circle: {center: [480, 380], radius: 16}
  - polygon: [[60,220],[100,210],[110,260],[70,270]]
  - circle: {center: [640, 150], radius: 14}
  - polygon: [[380,320],[420,300],[430,340]]
queries:
  - {start: [40, 60], goal: [650, 400]}
  - {start: [620, 50], goal: [80, 400]}
  - {start: [350, 420], goal: [350, 40]}
