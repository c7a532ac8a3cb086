# mavplan beside a SITL autopilot: plan and fly a scenario, and collect the flight report.
#   docker compose --profile ardupilot up --build --abort-on-container-exit   # ArduCopter SITL
#   docker compose --profile px4 up --build --abort-on-container-exit         # PX4 SITL (SIH), Linux hosts
# or let ./fly.sh do it. Both SITLs start at the built-in paper scenario's query 0 start, so
# `mavplan fly` flies every query from there; reports land in ./out/.
name: mavplan

x-home: &home
  # query 0's start of missions/paper.yaml (mavplan prints it when a vehicle stands elsewhere)
  LAT: "-35.3624508"
  LON: "149.1653470"
  ALT: "584"

services:
  mavplan:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: mavplan:latest
    profiles: ["build"]

  ardupilot:
    # ArduCopter SITL with its built-in physics; MAVLink on TCP 5760 (SERIAL0), the simulator
    # waits for its first client there. Any ArduPilot SITL image serving TCP 5760 will do.
    image: radarku/ardupilot-sitl
    profiles: ["ardupilot"]
    environment:
      <<: *home
      VEHICLE: ArduCopter
      MODEL: "+"
      DIR: "0"
      SPEEDUP: "10"
    ports:
      - "5760:5760/tcp"   # MAVLink over TCP: tcp:localhost:5760 from the host

  fly-ardupilot:
    image: mavplan:latest
    build:
      context: ..
      dockerfile: docker/Dockerfile
    profiles: ["ardupilot"]
    depends_on: [ardupilot]
    working_dir: /work
    volumes:
      - ../missions:/work/missions:ro
      - ./out:/work/out
    command: ["fly", "missions/paper.yaml", "--connect", "tcp:ardupilot:5760", "--planner", "visibility",
              "--query", "all", "--wait", "120", "--report", "out/flight-ardupilot", "--json"]

  px4:
    # PX4 SITL with SIH, PX4's built-in physics (no Gazebo), headless. PX4 sends MAVLink to
    # 127.0.0.1 only (its API link to UDP 14540, its GCS link to 14550), so it shares the
    # host's network with the mavplan service below: Linux hosts only.
    image: px4io/px4-sitl:v1.15.4
    profiles: ["px4"]
    network_mode: host
    environment:
      PX4_SIM_MODEL: sihsim_quadx
      PX4_HOME_LAT: "-35.3624508"
      PX4_HOME_LON: "149.1653470"
      PX4_HOME_ALT: "584"
      PX4_SIM_SPEED_FACTOR: "5"
      HEADLESS: "1"

  fly-px4:
    image: mavplan:latest
    build:
      context: ..
      dockerfile: docker/Dockerfile
    profiles: ["px4"]
    depends_on: [px4]
    network_mode: host
    working_dir: /work
    volumes:
      - ../missions:/work/missions:ro
      - ./out:/work/out
    command: ["fly", "missions/paper.yaml", "--connect", "udpin:127.0.0.1:14540", "--planner", "visibility",
              "--query", "all", "--wait", "120", "--report", "out/flight-px4", "--json"]
