"""docker/: checked statically (no Docker engine runs here): the compose file parses, its services
and ports are the documented ones and run `mavplan fly`, the script is valid bash, and the
README says that CI does not run them."""

from __future__ import annotations

import subprocess
from pathlib import Path

import yaml

DOCKER = Path(__file__).resolve().parent.parent / "docker"


def compose() -> dict:
    return yaml.safe_load((DOCKER / "docker-compose.yml").read_text())


def test_compose_has_an_ardupilot_and_a_px4_profile_each_with_a_fly_job():
    services = compose()["services"]
    assert {"ardupilot", "fly-ardupilot", "px4", "fly-px4"} <= set(services)
    assert services["ardupilot"]["profiles"] == ["ardupilot"] == services["fly-ardupilot"]["profiles"]
    assert services["px4"]["profiles"] == ["px4"] == services["fly-px4"]["profiles"]
    for job, autopilot in (("fly-ardupilot", "ardupilot"), ("fly-px4", "px4")):
        s = services[job]
        assert s["command"][0] == "fly" and "--report" in s["command"] and autopilot in s["depends_on"]
        assert s["image"] == "mavplan:latest" and s["build"]["dockerfile"] == "docker/Dockerfile"


def test_the_autopilots_use_their_usual_mavlink_ports():
    services = compose()["services"]
    assert "5760:5760/tcp" in services["ardupilot"]["ports"]
    assert "tcp:ardupilot:5760" in services["fly-ardupilot"]["command"]
    assert services["px4"]["environment"]["PX4_SIM_MODEL"] == "sihsim_quadx"
    assert services["px4"]["network_mode"] == "host" == services["fly-px4"]["network_mode"]
    assert "udpin:127.0.0.1:14540" in services["fly-px4"]["command"]


def test_both_autopilots_start_at_the_first_query_of_the_scenario_they_fly():
    from mavplan.fly.flight_plan import start_as_home
    from mavplan.scenario.files import load_scenario

    scenario = load_scenario(None)
    lat, lon, alt = start_as_home(scenario, scenario.queries[0]).split(",")
    services = compose()["services"]
    ap, px4 = services["ardupilot"]["environment"], services["px4"]["environment"]
    assert (ap["LAT"], ap["LON"], ap["ALT"]) == (lat, lon, alt)
    assert (px4["PX4_HOME_LAT"], px4["PX4_HOME_LON"], px4["PX4_HOME_ALT"]) == (lat, lon, alt)


def test_fly_script_is_valid_bash_and_dockerfile_installs_mavplan():
    subprocess.run(["bash", "-n", str(DOCKER / "fly.sh")], check=True)
    text = (DOCKER / "fly.sh").read_text()
    assert "docker compose" in text and "fly-$autopilot" in text
    dockerfile = (DOCKER / "Dockerfile").read_text()
    assert "pip install ." in dockerfile and 'ENTRYPOINT ["mavplan"]' in dockerfile


def test_readme_says_ci_does_not_run_them():
    text = (DOCKER / "README.md").read_text()
    assert "does not run them" in text and "checked statically" in text
