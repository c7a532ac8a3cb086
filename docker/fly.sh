#!/usr/bin/env bash
# Fly a scenario on a SITL autopilot in Docker and collect the flight report.
#   docker/fly.sh ardupilot|px4
# Starts the autopilot's compose services (docker-compose.yml beside this script), waits for the
# autopilot, lets `mavplan fly` fly every query of missions/paper.yaml, copies the report to
# docker/out/flight-<autopilot>/ and stops everything. Exit status: mavplan fly's.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
autopilot="${1:-}"
case "$autopilot" in
  ardupilot|px4) ;;
  *) echo "usage: $0 ardupilot|px4" >&2; exit 2 ;;
esac
compose=(docker compose -f "$here/docker-compose.yml" --profile "$autopilot")
cleanup() { "${compose[@]}" down --remove-orphans >/dev/null 2>&1 || true; }
trap cleanup EXIT

mkdir -p "$here/out"
"${compose[@]}" build
"${compose[@]}" up -d "$autopilot"

# Wait for the autopilot: ArduPilot's TCP port opens when the simulator is up; PX4 is found by
# mavplan itself (fly waits up to --wait seconds for its heartbeat).
if [ "$autopilot" = ardupilot ]; then
  for _ in $(seq 1 120); do
    if (exec 3<>/dev/tcp/127.0.0.1/5760) 2>/dev/null; then break; fi
    sleep 1
  done
fi

status=0
"${compose[@]}" run --rm "fly-$autopilot" || status=$?
echo "report: $here/out/flight-$autopilot/ (flight.json, track.geojson, flight.png)"
exit "$status"
