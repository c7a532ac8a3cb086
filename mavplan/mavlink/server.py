"""The vehicle side of the MAVLink mission protocol, as PX4 and ArduPilot speak it; sans-I/O.

:class:`MissionServer` answers MISSION_COUNT / REQUEST_LIST / CLEAR_ALL and the messages that
follow for mission, fence and rally lists, with the flavour's documented behaviour (the
sources are cited at each rule). It keeps the lists in a :class:`MissionStore`, owned by the
vehicle, and knows nothing of sockets, clocks or flight: the simulated vehicle
(:mod:`mavplan.mavlink.sim`) feeds it messages with the simulation time and sends what it
returns.

Flavour differences it reproduces:

| | PX4 (mavlink_mission.cpp) | ArduPilot (MissionItemProtocol*.cpp) |
|---|---|---|
| item requests | MISSION_REQUEST until an item arrives as MISSION_ITEM_INT, then MISSION_REQUEST_INT | always MISSION_REQUEST |
| re-request / give up | 250 ms / 5 s ("Operation timeout", no ACK) | 1 s / 8 s (ACK OPERATION_CANCELLED) |
| item out of sequence | ignored | ACK INVALID_SEQUENCE, transfer stays open |
| repeated last item after the ACK | ACK ACCEPTED again | ACK ERROR (transfer over) |
| MISSION_COUNT mid-transfer | repeated at item 0: request again; else ACK ERROR | same partner: restart; other: DENIED |
| storage | new list swapped in when complete (failed upload keeps the old) | mission and rally truncated at MISSION_COUNT and written item by item (a failed upload leaves a mix); fence swapped in when complete |
| mission seq 0 | first real item | home, filled in by the vehicle |
| download | expected seq or the one before; anything else: ACK ERROR | any seq below the count; beyond: MISSION_COUNT then ACK ERROR |
| clear during a transfer | ignored ("IGN CLEAR CMD: Busy") | ACK ERROR |
| unknown or unsupported command | UNSUPPORTED (command 0 too) | UNSUPPORTED (command 0: INVALID) |
| unknown or unsupported frame | UNSUPPORTED_FRAME for every item | UNSUPPORTED_FRAME for located commands only |
| latitude, longitude, altitude off the globe | accepted, stored | INVALID_PARAM5_X / 6_Y / 7 |
| NaN or inf param | accepted | INVALID_PARAMn (NaN allowed in a few yaw params) |
| NaN fence vertex count, NaN rally altitude | ERROR / accepted | the vehicle stops (SITL aborts) |

The item rules are in :mod:`mavplan.mavlink.refusals`, with their sources and the answers of
ArduCopter 4.6.2 SITL and PX4 1.15.4 SIH, measured item by item.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

from mavplan.frame import GeoPoint
from mavplan.dialect import MAV, message
from mavplan.mavlink.refusals import VANISH, fence_complete_refusal, refusal
from mavplan.mavlink.storage import stored_form
from mavplan.mission.model import FENCE, MISSION, RALLY, MissionItem, home_item

TYPES = (MISSION, FENCE, RALLY)


@dataclass(frozen=True)
class Flavour:
    """What differs between the autopilots on the wire."""

    name: str  # "px4" | "ardupilot"
    mav_autopilot: int
    retry_s: float  # re-request interval
    protocol_timeout_s: float  # give up on a silent partner
    capacity: dict[int, int]  # items per mission type
    boot_not_ready_s: float = 0.0  # MISSION_COUNT answered NO_SPACE this long after boot

    @property
    def home_at_seq0(self) -> bool:
        return self.name == "ardupilot"


# PX4: MAVLINK_MISSION_RETRY_TIMEOUT_DEFAULT 250 ms, MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT
# 5 s (mavlink_mission.h); MAX_COUNT per list from dataman. PX4 1.15.4 SITL takes a
# MISSION_COUNT of up to 65534 mission items, 64 fence items and 32 rally points (measured;
# flight controllers store far fewer missions items, NUM_MISSION_ITEMS_SUPPORTED).
PX4 = Flavour("px4", MAV.MAV_AUTOPILOT_PX4, 0.25, 5.0, {MISSION: 65534, FENCE: 64, RALLY: 32})
# ArduPilot: re-request after 1000 ms + stream slowdown, upload_timeout_ms = 8000
# (MissionItemProtocol.h). Capacities as ArduCopter 4.6.2 SITL reports them ("Only N items
# are supported", measured): 650 mission items (home included), 70 fence items, 46 rally
# points; boards differ (num_commands_max() and the fence loader size from storage).
ARDUPILOT = Flavour("ardupilot", MAV.MAV_AUTOPILOT_ARDUPILOTMEGA, 1.0, 8.0, {MISSION: 650, FENCE: 70, RALLY: 46},
                    boot_not_ready_s=2.0)
FLAVOURS = {"px4": PX4, "ardupilot": ARDUPILOT}


@dataclass
class TransferFaults:
    """Protocol faults a test can ask for (``mavplan sim --reject/--stall-at/--vanish-at``)."""

    reject: dict[int, int] = field(default_factory=dict)  # upload seq -> MAV_MISSION_RESULT to answer with
    stall_at: int | None = None  # stop taking part in the upload that reaches this seq (once)
    vanish_at: int | None = None  # the whole vehicle goes silent when an upload reaches this seq (once)
    corrupt_at: int | None = None  # store this upload seq with its latitude 1e-5 degrees off (a vehicle bug)


class MissionStore:
    """The vehicle's stored lists. ``lists`` holds the items as they arrived; a download gets
    them in the form the autopilot rebuilds them in (:func:`stored_form`), as PX4 and ArduPilot
    rebuild MISSION_ITEM_INT from their own structures when asked."""

    def __init__(self, flavour: Flavour, home: GeoPoint, plane: bool = False):
        self.flavour = flavour
        self.home = home
        self.plane = plane
        self.lists: dict[int, list[MissionItem]] = {t: [] for t in TYPES}
        self.plan_ids: dict[int, int] = {t: 0 for t in TYPES}
        self.changes = 0

    def items(self, mission_type: int) -> list[MissionItem]:
        """The list as a download returns it (ArduPilot's mission seq 0 is home)."""
        kept = [self.keep(it) for it in self.lists[mission_type]]
        if mission_type == MISSION and self.flavour.home_at_seq0:
            home = home_item(self.home).replace(mission_type=MISSION)
            return [home, *kept[1:]] if kept else [home]
        return kept

    def keep(self, it: MissionItem) -> MissionItem:
        return stored_form(it, self.flavour.name, self.plane)

    def replace_all(self, mission_type: int, items: list[MissionItem]) -> None:
        self.lists[mission_type] = list(items)
        self.plan_ids[mission_type] += 1
        self.changes += 1

    def truncate(self, mission_type: int, n: int) -> None:
        del self.lists[mission_type][n:]
        self.changes += 1

    def put(self, mission_type: int, it: MissionItem) -> None:
        """Write one item in place (ArduPilot's replace_item / append_item)."""
        lst = self.lists[mission_type]
        if it.seq < len(lst):
            lst[it.seq] = it
        else:
            lst.append(it)
        self.changes += 1

    def clear(self, mission_type: int) -> None:
        self.lists[mission_type] = []
        self.plan_ids[mission_type] += 1
        self.changes += 1


@dataclass
class _Upload:
    partner: tuple[int, int]
    mission_type: int
    count: int
    seq: int = 0  # next expected
    buffer: list[MissionItem] = field(default_factory=list)
    last_request: float = 0.0
    last_receive: float = 0.0
    stalled: bool = False


@dataclass
class _Download:
    partner: tuple[int, int]
    mission_type: int
    items: list[MissionItem]
    seq: int = 0  # next expected request (PX4)
    last_receive: float = 0.0


class MissionServer:
    """The mission protocol endpoint of one vehicle (system ``sysid``, component 1)."""

    def __init__(self, flavour: Flavour, store: MissionStore, sysid: int = 1, compid: int = 1,
                 faults: TransferFaults | None = None, capacity: int | None = None,
                 validate: Callable[[MissionItem], int] | None = None, booted_at: float = 0.0):
        self.flavour = flavour
        self.store = store
        self.sysid, self.compid = sysid, compid
        self.faults = faults or TransferFaults()
        self.capacity = dict(flavour.capacity)
        if capacity is not None:
            self.capacity[MISSION] = capacity
        self.validate = validate or (lambda it: vehicle_answer(flavour, it))
        self.booted_at = booted_at
        self.upload: _Upload | None = None
        self.download: _Download | None = None
        self.int_mode = False  # PX4's _int_mode: starts in float mode
        self.last_done: tuple[tuple[int, int], int, int] | None = None  # (partner, type, count) of the last upload
        self.vanished = False
        self.mission_busy: Callable[[], bool] = lambda: False  # ArduPilot: no mission clear while flying it
        self.log: list[str] = []  # every STATUSTEXT sent, for tests
        self._texts: list = []  # STATUSTEXTs not yet returned

    # ------------------------------------------------------------------ I/O-free interface
    def handle(self, msg, now: float) -> list:
        if self.vanished:
            return []
        kind = msg.get_type()
        handler = getattr(self, f"_on_{kind.lower()}", None)
        if handler is None:
            return []
        target = getattr(msg, "target_system", None)
        if target is not None and target != self.sysid and not (target == 0 and self.flavour.name == "ardupilot"):
            return []  # PX4 checks target_system == its own (CHECK_SYSID_COMPID_MISSION)
        out = handler(msg, (msg.get_srcSystem(), msg.get_srcComponent()), now)
        return self._with_texts(out)

    def _with_texts(self, out: list) -> list:
        """STATUSTEXTs with the answer they explain: PX4 sends them first, ArduPilot after
        (handle_mission_count sends the NO_SPACE ack, then "Only N items are supported")."""
        if not self._texts:
            return out
        texts, self._texts = self._texts, []
        return texts + out if self.flavour.name == "px4" else out + texts

    @property
    def deadline(self) -> float:
        """The simulation time of the next re-request or time-out (inf when none is pending)."""
        up, dl = self.upload, self.download
        if self.vanished or (up is None and dl is None):
            return math.inf
        t = math.inf
        if up is not None:
            t = up.last_receive + self.flavour.protocol_timeout_s
            if not up.stalled:
                t = min(t, up.last_request + self.flavour.retry_s)
        if dl is not None and self.flavour.name == "px4":
            t = min(t, dl.last_receive + self.flavour.protocol_timeout_s)
        return t

    def poll(self, now: float) -> list:
        out: list = []
        up = self.upload
        if up is not None:
            if now - up.last_receive > self.flavour.protocol_timeout_s:
                self.upload = None
                if self.flavour.name == "ardupilot":
                    self._text("Mission upload timeout")
                    out.append(self._ack(up.partner, up.mission_type, MAV.MAV_MISSION_OPERATION_CANCELLED))
                else:
                    self._text("Operation timeout")
            elif not up.stalled and now - up.last_request >= self.flavour.retry_s:
                out.append(self._request(up, now))
        dl = self.download
        if dl is not None and self.flavour.name == "px4" and now - dl.last_receive > self.flavour.protocol_timeout_s:
            self.download = None
            self._text("Operation timeout")
        return self._with_texts(out)

    # ------------------------------------------------------------------ messages
    def _ack(self, partner: tuple[int, int], mission_type: int, result: int):
        return message("MISSION_ACK", target_system=partner[0], target_component=partner[1], type=result,
                       mission_type=mission_type)

    def _text(self, text: str, severity: int = MAV.MAV_SEVERITY_WARNING) -> None:
        self.log.append(text)
        self._texts.append(message("STATUSTEXT", severity=severity, text=text.encode()[:50]))

    def _request(self, up: _Upload, now: float):
        up.last_request = now
        cls = MAV.MAVLink_mission_request_int_message if (self.flavour.name == "px4" and self.int_mode) \
            else MAV.MAVLink_mission_request_message
        return cls(up.partner[0], up.partner[1], up.seq, up.mission_type)

    def _on_mission_count(self, msg, partner, now) -> list:
        mtype, count = int(msg.mission_type), int(msg.count)
        if mtype not in TYPES:
            return [self._ack(partner, mtype, MAV.MAV_MISSION_UNSUPPORTED)]
        up = self.upload
        if self.flavour.name == "px4":
            if self.download is not None:
                self._text("WPM: IGN MISSION_COUNT: Busy")
                return [self._ack(partner, mtype, MAV.MAV_MISSION_ERROR)]
            if up is not None:
                up.last_receive = now
                if partner != up.partner or up.seq != 0:
                    self._text("WPM: REJ. CMD: Busy")
                    return [self._ack(partner, up.mission_type, MAV.MAV_MISSION_ERROR)]
                return [self._request(up, now)]  # "looks like our MISSION_REQUEST was lost"
        elif up is not None:
            if partner != up.partner:
                return [self._ack(partner, mtype, MAV.MAV_MISSION_DENIED)]
            self.upload = None  # the same partner restarts
        if now - self.booted_at < self.flavour.boot_not_ready_s:
            self._text("Only 0 items are supported")
            return [self._ack(partner, mtype, MAV.MAV_MISSION_NO_SPACE)]
        capacity = self.capacity[mtype]
        if count > capacity:
            self._text(f"Only {capacity} items are supported")
            return [self._ack(partner, mtype, MAV.MAV_MISSION_NO_SPACE)]
        if self.flavour.name == "ardupilot" and mtype in (MISSION, RALLY):
            # MissionItemProtocol_Waypoints::truncate: "new mission arriving, truncate mission
            # to be the same length"; rally too. The fence is swapped in when complete.
            self.store.truncate(mtype, count)
        if count == 0:
            self.store.clear(mtype)
            return [self._ack(partner, mtype, MAV.MAV_MISSION_ACCEPTED)]
        self.upload = _Upload(partner, mtype, count, last_receive=now)
        return [self._request(self.upload, now)]

    def _on_mission_item_int(self, msg, partner, now) -> list:
        if self.flavour.name == "px4":
            self.int_mode = True
        return self._item(MissionItem.from_mavlink(msg), partner, now)

    def _on_mission_item(self, msg, partner, now) -> list:
        if self.flavour.name == "px4":
            self.int_mode = False
        return self._item(MissionItem.from_mavlink(msg), partner, now)

    def _item(self, it: MissionItem, partner, now) -> list:
        up = self.upload
        px4 = self.flavour.name == "px4"
        if up is None:
            if px4 and self.last_done is not None and self.last_done[0] == partner \
                    and self.last_done[1] == it.mission_type and it.seq == self.last_done[2] - 1:
                # "Assume this is a duplicate ... the GCS did not receive the last ack"
                return [self._ack(partner, it.mission_type, MAV.MAV_MISSION_ACCEPTED)]
            if px4:
                self._text("IGN MISSION_ITEM: No transfer")
            # ArduCopter 4.6.2 SITL answers an item outside a transfer with ERROR too (measured).
            return [self._ack(partner, it.mission_type, MAV.MAV_MISSION_ERROR)]
        if up.stalled:
            return []
        if partner != up.partner:
            return [self._ack(partner, it.mission_type, MAV.MAV_MISSION_DENIED if not px4 else MAV.MAV_MISSION_ERROR)]
        if it.mission_type != up.mission_type:
            return [self._ack(partner, it.mission_type, MAV.MAV_MISSION_ERROR)]
        up.last_receive = now
        if it.seq != up.seq:
            return [] if px4 else [self._ack(partner, up.mission_type, MAV.MAV_MISSION_INVALID_SEQUENCE)]
        if self.faults.vanish_at is not None and it.seq >= self.faults.vanish_at:
            self.faults.vanish_at = None
            self.vanished = True
            return []
        if self.faults.stall_at is not None and it.seq >= self.faults.stall_at:
            self.faults.stall_at = None
            up.stalled = True
            return []
        result = self.faults.reject.get(it.seq, MAV.MAV_MISSION_ACCEPTED)
        if result == MAV.MAV_MISSION_ACCEPTED:
            result = self.validate(it)
        if result == VANISH:  # ArduCopter 4.6.2 SITL aborts on a floating-point exception
            self.upload = None
            self.vanished = True
            return []
        if result == MAV.MAV_MISSION_ACCEPTED and up.mission_type == FENCE and up.seq + 1 == up.count:
            result = fence_complete_refusal(self.flavour.name, [*up.buffer, it]) or result
        if result != MAV.MAV_MISSION_ACCEPTED:
            self.upload = None
            if px4:
                self._text("IGN MISSION_ITEM: Invalid item")
            return [self._ack(partner, up.mission_type, result)]
        if self.faults.corrupt_at == it.seq:
            it = it.replace(x=it.x + 1e-5)
        if self.flavour.name == "ardupilot" and up.mission_type in (MISSION, RALLY):
            self.store.put(up.mission_type, it)  # written at once: a later failure leaves it there
        else:
            up.buffer.append(it)
        up.seq += 1
        if up.seq < up.count:
            return [self._request(up, now)]
        self.upload = None
        if self.flavour.name != "ardupilot" or up.mission_type == FENCE:
            self.store.replace_all(up.mission_type, up.buffer)
        else:
            self.store.plan_ids[up.mission_type] += 1
        self.last_done = (partner, up.mission_type, up.count)
        self._text({MISSION: "Flight plan received", FENCE: "Fence received", RALLY: "Rally points received"}
                   [up.mission_type])
        return [self._ack(partner, up.mission_type, MAV.MAV_MISSION_ACCEPTED)]

    def _on_mission_request_list(self, msg, partner, now) -> list:
        mtype = int(msg.mission_type)
        if mtype not in TYPES:
            return [self._ack(partner, mtype, MAV.MAV_MISSION_UNSUPPORTED)]
        if self.upload is not None:
            if self.flavour.name == "ardupilot":
                return [self._ack(partner, mtype, MAV.MAV_MISSION_DENIED)]
            self._text("Mission download request ignored, already active")
            return []
        items = self.store.items(mtype)
        self.download = _Download(partner, mtype, items, last_receive=now)
        return [message("MISSION_COUNT", target_system=partner[0], target_component=partner[1], count=len(items),
                        mission_type=mtype)]

    def _on_mission_request_int(self, msg, partner, now) -> list:
        if self.flavour.name == "px4":
            self.int_mode = True
        return self._serve(int(msg.seq), int(msg.mission_type), partner, now, float_item=False)

    def _on_mission_request(self, msg, partner, now) -> list:
        if self.flavour.name == "px4":
            self.int_mode = False
        return self._serve(int(msg.seq), int(msg.mission_type), partner, now, float_item=True)

    def _serve(self, seq: int, mtype: int, partner, now, float_item: bool) -> list:
        if self.flavour.name == "ardupilot":
            if self.upload is not None:
                return [self._ack(partner, mtype, MAV.MAV_MISSION_DENIED)]
            items = self.store.items(mtype) if mtype in TYPES else []
            if seq >= len(items):
                # "try to educate the GCS on the actual size of the mission"
                return [message("MISSION_COUNT", target_system=partner[0], target_component=partner[1],
                                count=len(items), mission_type=mtype),
                        self._ack(partner, mtype, MAV.MAV_MISSION_ERROR)]
            return [self._item_msg(items[seq], partner, float_item)]
        dl = self.download
        if dl is None or dl.partner != partner or dl.mission_type != mtype:
            return []  # PX4 silently ignores requests outside a transfer
        dl.last_receive = now
        if seq == dl.seq and seq < len(dl.items):
            dl.seq += 1
        elif seq != dl.seq - 1:
            self.download = None
            self._text("WPM: REJ. CMD: Req. WP was unexpected")
            return [self._ack(partner, mtype, MAV.MAV_MISSION_ERROR)]
        return [self._item_msg(dl.items[seq], partner, float_item)]

    def _item_msg(self, it: MissionItem, partner, float_item: bool):
        if float_item:
            return message("MISSION_ITEM", target_system=partner[0], target_component=partner[1], seq=it.seq,
                           frame=it.frame, command=it.command, current=it.current, autocontinue=it.autocontinue,
                           param1=it.param1, param2=it.param2, param3=it.param3, param4=it.param4, x=it.x, y=it.y,
                           z=it.z, mission_type=it.mission_type)
        return it.to_mavlink(partner[0], partner[1], MAV)

    def _on_mission_ack(self, msg, partner, now) -> list:
        dl = self.download
        if dl is not None and dl.partner == partner and int(msg.mission_type) == dl.mission_type:
            self.download = None  # the ground station's end of a download
            return []
        up = self.upload
        if up is not None and up.partner == partner and self.flavour.name == "px4":
            # PX4 handle_mission_ack in GETLIST: UNSUPPORTED means "not in that mode": switch
            # between MISSION_REQUEST and MISSION_REQUEST_INT and ask again (MAVSDK answers a
            # MISSION_REQUEST from a non-ArduPilot vehicle that way); CANCELLED ends the upload.
            code = int(msg.type)
            if code == MAV.MAV_MISSION_UNSUPPORTED:
                self.int_mode = not self.int_mode
                return [self._request(up, now)]
            if code == MAV.MAV_MISSION_OPERATION_CANCELLED:
                self.upload = None
        return []

    def _on_mission_clear_all(self, msg, partner, now) -> list:
        mtype = int(msg.mission_type)
        if self.upload is not None or (self.download is not None and self.flavour.name == "px4"):
            if self.flavour.name == "px4":
                self._text("WPM: IGN CLEAR CMD: Busy")
                return []
            return [self._ack(partner, mtype, MAV.MAV_MISSION_ERROR)]
        types = TYPES if mtype == MAV.MAV_MISSION_TYPE_ALL else (mtype,)
        if any(t not in TYPES for t in types):
            return [self._ack(partner, mtype, MAV.MAV_MISSION_ERROR)]
        if MISSION in types and self.flavour.name == "ardupilot" and self.mission_busy():
            return [self._ack(partner, mtype, MAV.MAV_MISSION_ERROR)]  # AP_Mission::clear refuses while running
        for t in types:
            self.store.clear(t)
        return [self._ack(partner, mtype, MAV.MAV_MISSION_ACCEPTED)]


def vehicle_answer(flavour: Flavour, it: MissionItem) -> int:
    """The MAV_MISSION_RESULT the autopilot answers an item with (mavplan.mavlink.refusals), or
    VANISH where the real one stops."""
    found = refusal(flavour.name, it)
    return MAV.MAV_MISSION_ACCEPTED if found is None else found.result


__all__ = ["MissionServer", "MissionStore", "Flavour", "FLAVOURS", "PX4", "ARDUPILOT", "TransferFaults", "vehicle_answer"]
