"""No field of a mission file causes an internal error: property tests that change the fields of
real .plan, .waypoints and fence files (written by `mavplan export`) and read them as `mavplan
upload` does. Each changed file is either refused with one line (a MavplanError, exit 2) or read
into items that pymavlink can pack, that the vehicle check then passes or refuses with one line.

Most examples call the readers in-process (about a millisecond each); a smaller set runs the
whole `mavplan upload` in-process against a UDP port nothing listens on (exit 2 for a broken
file, 4 for a good one that no vehicle answers), and asserts one line on stderr, never exit 1.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mavplan.cli import main
from mavplan.errors import MavplanError
from mavplan.formats.qgc_plan import loads_plan
from mavplan.formats.waypoints import loads_items, loads_waypoints
from mavplan.dialect import MAV
from mavplan.mavlink.refusals import check_for_vehicle
from mavplan.mission.model import FENCE, MISSION, RALLY

from mavlink_helpers import free_udp_port

MISSIONS = Path(__file__).resolve().parent.parent / "missions"
BIG = "1e400"  # JSON text that Python reads as inf
FUZZ = settings(deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                         HealthCheck.too_slow])


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> dict[str, str]:
    """The paper scenario's .plan (ArduPilot, and PX4), .waypoints and fence file, as written."""
    out = tmp_path_factory.mktemp("exported")
    texts = {}
    for name in ("paper.plan", "paper.waypoints", "paper.fence.txt"):
        assert main(["export", str(MISSIONS / "paper.yaml"), "-o", str(out / name), "-q"]) == 0
        texts[name] = (out / name).read_text()
    city = out / "city.plan"
    assert main(["export", str(MISSIONS / "city.yaml"), "-o", str(city), "-q"]) == 0  # with rally points
    texts["city.plan"] = city.read_text()
    return texts


def packs(mission) -> None:
    """Every item as the MISSION_ITEM_INT bytes an upload sends (pymavlink's struct packing)."""
    mav = MAV.MAVLink(None, 255, 190)
    for mtype in (MISSION, FENCE, RALLY):
        for it in mission.items(mtype):
            it.to_mavlink(1, 1, MAV).pack(mav)


def read_as_upload(read) -> str:
    """``ok`` or ``refused``; anything else than a one-line MavplanError fails the test."""
    try:
        mission = read()
        packs(mission)
        for flavour in ("ardupilot", "px4", "generic"):
            try:
                check_for_vehicle(mission, flavour, (MISSION, FENCE, RALLY))
            except MavplanError as exc:
                assert "\n" not in str(exc)
    except MavplanError as exc:
        assert "\n" not in str(exc) and str(exc)
        return "refused"
    return "ok"


# --------------------------------------------------------------------------- .plan


def leaves(value: Any, path: tuple = ()) -> list[tuple]:
    """The path of every value in a JSON document, containers included."""
    out = [path] if path else []
    if isinstance(value, dict):
        for k, v in value.items():
            out += leaves(v, path + (k,))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out += leaves(v, path + (i,))
    return out


# Strings made of what a reader trips on: digits and signs (a number written as text), quotes,
# backslashes, control and non-ASCII characters (drawn from a fixed alphabet: hypothesis's full
# one is worked out afresh in every process where its cache is absent, 2 s of a cold run).
TEXT = st.text(alphabet=st.sampled_from(list("0123456789.-+eE aZ_\"\\\t\n\x00\x7f\u00e9\u202e\U0001f600")), max_size=4)
JSON_VALUES = st.one_of(
    st.none(), st.booleans(), st.integers(-2**70, 2**70), st.sampled_from([0, 1, 2, -1, 77, 99999, 65535, 70000, 2**31]),
    st.floats(allow_nan=False, allow_infinity=False), st.sampled_from([91.0, -400.0, 123.0, 1e39, 3e38, 83000.0]),
    st.just(BIG), TEXT, st.lists(st.integers(-3, 3), max_size=8), st.just({}), st.just([]),
)


def mutate(doc: Any, path: tuple, value: Any, delete: bool) -> None:
    holder = doc
    for k in path[:-1]:
        holder = holder[k]
    key = path[-1]
    if delete:
        holder.pop(key) if isinstance(holder, dict) else holder.pop(key)
    else:
        holder[key] = value


@st.composite
def plan_mutations(draw, n_paths: int):
    k = draw(st.integers(1, 3))
    return [(draw(st.integers(0, n_paths - 1)), draw(JSON_VALUES), draw(st.booleans()) and draw(st.booleans()))
            for _ in range(k)]


def plan_text(base: str, changes) -> str:
    doc = json.loads(base)
    for index, value, delete in changes:
        paths = leaves(doc)
        if not paths:
            break
        mutate(doc, paths[index % len(paths)], value, delete)
    return json.dumps(doc).replace(f'"{BIG}"', BIG)


@pytest.mark.parametrize("name", ["paper.plan", "city.plan"])
def test_any_changed_plan_field_is_read_or_refused_in_one_line(exported, name):
    base = exported[name]
    n = len(leaves(json.loads(base)))
    outcomes = []

    @settings(FUZZ, max_examples=700)
    @given(plan_mutations(n), st.integers(0, len(base)))
    def run(changes, cut):
        text = plan_text(base, changes)
        if cut % 7 == 0:
            text = text[:cut % len(text)]  # a truncated file
        outcomes.append(read_as_upload(lambda: loads_plan(text, name)))

    run()
    assert {"ok", "refused"} <= set(outcomes)  # the strategy reaches both


# --------------------------------------------------------------------------- .waypoints and fence files


CELLS = st.one_of(
    st.sampled_from(["0", "1", "2", "-1", "3", "16", "99", "77", "70000", "65536", "nan", "inf", "-inf", "1e39",
                     "95", "-400", "123.5", "", "x", "1e400", "99999999999999999999", "0x10", "1_0"]),
    st.integers(-2**40, 2**40).map(str), st.floats(allow_nan=True).map(repr),
)


@st.composite
def line_mutations(draw, rows: int):
    k = draw(st.integers(1, 3))
    kinds = st.sampled_from(["cell", "cell", "cell", "drop_cell", "add_cell", "drop_line", "dup_line"])
    return [(draw(kinds), draw(st.integers(0, rows - 1)), draw(st.integers(0, 11)), draw(CELLS)) for _ in range(k)]


def lines_text(base: str, changes) -> str:
    lines = base.splitlines()
    for kind, row, col, cell in changes:
        i = 1 + row % max(1, len(lines) - 1)
        if i >= len(lines):
            continue
        cells = lines[i].split("\t")
        if kind == "cell":
            cells[col % len(cells)] = cell
        elif kind == "drop_cell":
            cells.pop(col % len(cells))
        elif kind == "add_cell":
            cells.insert(col % (len(cells) + 1), cell)
        if kind == "drop_line":
            lines.pop(i)
        elif kind == "dup_line":
            lines.insert(i, lines[i])
        else:
            lines[i] = "\t".join(cells)
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("name", ["paper.waypoints", "paper.fence.txt"])
def test_any_changed_waypoints_field_is_read_or_refused_in_one_line(exported, name):
    base = exported[name]
    rows = len(base.splitlines()) - 1
    outcomes = []
    if name.endswith(".waypoints"):
        read = lambda text: loads_waypoints(text, name, "ardupilot")  # noqa: E731
    else:
        from mavplan.mission.model import Mission

        read = lambda text: Mission.assemble("ardupilot", loads_waypoints(exported["paper.waypoints"], "h").home,  # noqa: E731
                                             [], loads_items(text, name, FENCE))

    @settings(FUZZ, max_examples=700)
    @given(line_mutations(rows))
    def run(changes):
        text = lines_text(base, changes)
        outcomes.append(read_as_upload(lambda: read(text)))

    run()
    assert {"ok", "refused"} <= set(outcomes)


# --------------------------------------------------------------------------- the whole command


def test_mavplan_upload_of_changed_files_exits_2_or_4_with_one_line(exported, tmp_path, capsys):
    """`mavplan upload FILE` in-process, to a port nothing listens on: a broken file is exit 2 before
    any connection; a good one is exit 4 (no heartbeat within --wait); never exit 1."""
    port = free_udp_port()
    codes = []

    @settings(FUZZ, max_examples=120)
    @given(st.booleans(), plan_mutations(len(leaves(json.loads(exported["paper.plan"])))),
           line_mutations(len(exported["paper.waypoints"].splitlines()) - 1))
    def run(plan, plan_changes, line_changes):
        if plan:
            path = tmp_path / "f.plan"
            path.write_text(plan_text(exported["paper.plan"], plan_changes))
        else:
            path = tmp_path / "f.waypoints"
            path.write_text(lines_text(exported["paper.waypoints"], line_changes))
        capsys.readouterr()
        code = main(["upload", str(path), "--connect", f"udpout:127.0.0.1:{port}", "--wait", "0.05", "-q"])
        err = capsys.readouterr().err
        assert code in (2, 4), err
        assert err.count("\n") == 1 and err.startswith("mavplan: error: "), err
        codes.append(code)

    run()
    assert set(codes) == {2, 4}


# --------------------------------------------------------------------------- every field, each bad value


BAD_JSON = [None, True, -1, 2, 77, 99999, 2**64, 1e39, BIG, "x", [], {}]


def field_kinds(doc: Any) -> list[tuple]:
    """One path for each kind of field: list indices beyond the first two of a list are the
    same kind of field as those (items[5].frame is items[1].frame's kind), params keep theirs."""
    seen, out = set(), []
    for path in leaves(doc):
        kind = tuple(min(k, 2) if isinstance(k, int) and (i == 0 or path[i - 1] != "params") else k
                     for i, k in enumerate(path))
        if kind not in seen:
            seen.add(kind)
            out.append(path)
    return out


@pytest.mark.parametrize("name", ["paper.plan", "city.plan"])
def test_every_plan_field_with_each_bad_value(exported, name):
    base = json.loads(exported[name])
    outcomes = []
    for path in field_kinds(base):
        for value in BAD_JSON + ["delete"]:
            doc = json.loads(exported[name])
            mutate(doc, path, value, value == "delete")
            text = json.dumps(doc).replace(f'"{BIG}"', BIG)
            outcomes.append(read_as_upload(lambda: loads_plan(text, name)))
    assert len(outcomes) > 300 and {"ok", "refused"} <= set(outcomes)


BAD_CELLS = ["", "x", "-1", "2", "99", "70000", "nan", "inf", "1e39", "95", "-400", "99999999999999999999"]


@pytest.mark.parametrize("name", ["paper.waypoints", "paper.fence.txt"])
def test_every_waypoints_column_of_every_line_with_each_bad_value(exported, name):
    base = exported[name]
    rows = len(base.splitlines()) - 1
    home = loads_waypoints(exported["paper.waypoints"], "h").home
    outcomes = []
    for row in range(rows):
        for col in range(12):
            for cell in BAD_CELLS:
                text = lines_text(base, [("cell", row, col, cell)])
                if name.endswith(".waypoints"):
                    outcomes.append(read_as_upload(lambda: loads_waypoints(text, name)))
                else:
                    from mavplan.mission.model import Mission

                    outcomes.append(read_as_upload(lambda: Mission.assemble("ardupilot", home, [],
                                                                            loads_items(text, name, FENCE))))
    assert {"ok", "refused"} <= set(outcomes)
