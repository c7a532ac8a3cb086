"""The ground-station side of the MAVLink mission protocol, written sans-I/O.

One state machine per operation - :class:`Upload`, :class:`Download`, :class:`Clear` - shared
by the three mission types (mission, fence, rally), as MAVSDK's MavlinkMissionTransferClient
serves all three. A machine never touches a socket or a clock: it is given each received
message with the time (:meth:`Transfer.handle`), and asked to act when its deadline passes
(:meth:`Transfer.poll`); both return the messages to send. So every timeout, retry,
duplicate and out-of-order case is a plain function call in the tests, and
:class:`mavplan.mavlink.link.Link` is the only place that does I/O.

Protocol (mavlink-devguide services/mission.md; common.xml):
- upload: MISSION_COUNT, then the vehicle asks for each item with MISSION_REQUEST_INT (or the
  deprecated MISSION_REQUEST, which ArduPilot sends), then MISSION_ACK; the vehicle drives it
  and may ask for an item again;
- download: MISSION_REQUEST_LIST, MISSION_COUNT, MISSION_REQUEST_INT / MISSION_ITEM_INT per
  item, and our MISSION_ACK;
- clear: MISSION_CLEAR_ALL, MISSION_ACK.

Timing, as the ground stations users trust do it:
- a wait lasts ``timeout_s`` before it counts as a retry: QGroundControl's
  ``_ackTimeoutMilliseconds = 1500`` (src/MissionManager/PlanManager.h), the spec's 1500 ms
  default;
- ``retries`` counted retries, then the operation fails: QGC's ``_maxRetryCount = 5``,
  MAVSDK's ``retries = 5`` (mavlink_mission_transfer_client.hpp), the spec's 5;
- before a wait counts as a retry, the last message is re-sent early, after
  ``first_retry_s`` (QGC's ``_retryTimeoutMilliseconds = 250``, the spec's item timeout) or,
  once replies have been timed, after four round trips (at least ``min_retry_s``), doubling
  each time up to ``first_retry_s``. On a fast link a lost message then costs milliseconds instead of the vehicle's
  own re-request interval (250 ms on PX4, 1 s on ArduPilot), and on a slow one it costs no
  more than QGC's behaviour. Round trips are not sampled from re-sent messages (Karn).

What counts as what (the spec, and the autopilots' own handling):
- a request for an item already sent is answered again (the vehicle lost our item); a request
  that skips ahead, or for an item beyond the count, is ignored, as MAVSDK does;
- MISSION_ACK ``INVALID_SEQUENCE`` is not the end of an upload: ArduPilot sends it for stale
  duplicates of earlier items and keeps the transfer open (MissionItemProtocol::handle_mission_item);
- ``NO_SPACE`` from a vehicle that has only just booted is not final: ArduPilot answers
  MISSION_COUNT with NO_SPACE ("Only 0 items are supported") until its storage is ready,
  about two seconds after boot. Within ``boot_grace_s`` of first hearing the vehicle (or
  while it says it supports 0 items) the count is sent again; after that NO_SPACE is final;
- success is only a MISSION_ACK ``ACCEPTED`` that comes after the last item was sent;
- a MISSION_REQUEST is answered with MISSION_ITEM_INT, as the protocol asks since 2020
  ("If a gcs receives old non _INT requests it always respond with _INT responses",
  mavlink/mavlink#1389): float MISSION_ITEM cannot hold a longitude to better than about
  1.5 m. Only a vehicle that keeps asking for the first item after three such answers is
  taken to be old firmware that needs MISSION_ITEM; the result then says so.
"""

from __future__ import annotations

import math
import re
from abc import ABC, abstractmethod
from typing import Sequence

from mavplan.dialect import MAV, message
from mavplan.mavlink.results import Failure, TransferResult, TYPE_NAMES, mission_result_words
from mavplan.mavlink.timing import RetryTimer, RoundTrip, Timing
from mavplan.mission.model import MissionItem

ACCEPTED = MAV.MAV_MISSION_ACCEPTED
INVALID_SEQUENCE = MAV.MAV_MISSION_INVALID_SEQUENCE
NO_SPACE = MAV.MAV_MISSION_NO_SPACE
FLOAT_FALLBACK_AFTER = 3  # MISSION_REQUESTs for item 0 answered with _INT before trying MISSION_ITEM


class Transfer(ABC):
    """One operation on one mission type with one vehicle (target system and component)."""

    operation = "transfer"

    def __init__(self, mission_type: int, target: tuple[int, int], timing: Timing = Timing()):
        self.mission_type = mission_type
        self.target_system, self.target_component = target
        self.timing = timing
        self.timer = RetryTimer(timing)
        self.result: TransferResult | None = None
        self.started_at: float | None = None
        self.resends = 0
        self._retries_used = 0
        self._wait_start = 0.0
        self._wait_sent = 0.0
        self._next_resend = math.inf
        self._interval = 0.0
        self._resend: list = []
        self._clean = True  # no re-send since the last message: its reply times a round trip
        self.progress: tuple[int, int] = (0, 0)  # (items done, items in all), for progress bars

    # --- the interface the I/O layer drives
    @property
    def done(self) -> bool:
        return self.result is not None

    @property
    def deadline(self) -> float:
        """When :meth:`poll` next has something to do (inf when nothing is pending)."""
        return math.inf if self.done else self._next_resend

    @abstractmethod
    def start(self, now: float) -> list:
        """The first message(s) to send."""

    def handle(self, msg, now: float) -> list:
        """A received message; the answer to send (often nothing). Messages from other
        systems, for other mission types or of other kinds are ignored."""
        if self.done or msg.get_srcSystem() != self.target_system or msg.get_srcComponent() != self.target_component:
            return []
        kind = msg.get_type()
        if kind == "STATUSTEXT":
            text = msg.text.decode("utf-8", "replace") if isinstance(msg.text, bytes) else str(msg.text)
            return self._statustext(text.rstrip("\x00"), now)
        if getattr(msg, "mission_type", 0) != self.mission_type:
            return []
        addressee = getattr(msg, "target_system", 0)
        if self.own_system and addressee not in (0, self.own_system):
            return []  # for another ground station on the same link
        return self._handle(kind, msg, now)

    def poll(self, now: float) -> list:
        """Time has passed: re-send, count a retry, or give up."""
        if self.done or now < self._next_resend:
            return []
        if now - self._wait_start >= self.timing.timeout_s - 1e-9:
            self._retries_used += 1
            if self._retries_used > self.timing.retries:
                self._give_up(now)
                return []
            self._wait_start = now
            self._interval = self.timer.first_interval()
            self._on_retry(now)
        else:
            self._interval = min(2 * self._interval, max(self.timing.first_retry_s, self._interval))
        self._next_resend = min(now + self._interval, self._wait_start + self.timing.timeout_s)
        self.resends += len(self._resend)
        self._clean = False
        return list(self._resend)

    # --- for subclasses
    own_system = 0  # our system id, set by the link; 0 accepts messages for any addressee

    @abstractmethod
    def _handle(self, kind: str, msg, now: float) -> list: ...

    def _statustext(self, text: str, now: float) -> list:
        return []

    def _on_retry(self, now: float) -> None:
        """A whole wait went unanswered; a machine may change what it re-sends (``self._resend``)."""

    @abstractmethod
    def _give_up(self, now: float) -> None: ...

    def _expect(self, now: float, resend: list, restart_retries: bool = True) -> list:
        """Send ``resend`` and wait for its answer (re-sending it on the way)."""
        if restart_retries:
            self._retries_used = 0
        self._resend = resend
        self._wait_start = self._wait_sent = now
        self._interval = self.timer.first_interval()
        self._next_resend = now + self._interval
        self._clean = True
        return list(resend)

    def _expect_later(self, now: float, resend: list, delay: float) -> None:
        """Send ``resend`` after ``delay`` (not now), and then wait for its answer as usual."""
        self._resend = resend
        self._wait_start = now
        self._interval = delay
        self._next_resend = now + min(delay, self.timing.timeout_s)
        self._clean = False

    def _answered(self, now: float) -> None:
        """A reply to the last message came: time it (if it was sent once only)."""
        if self._clean:
            self.timer.sample(max(now - self._wait_sent, 1e-6))

    def _finish(self, now: float, ok: bool, items: int, failure: Failure | None = None, error: str | None = None,
                result_code: int | None = None, **extra) -> None:
        elapsed = None if self.started_at is None else now - self.started_at
        self.result = TransferResult(self.operation, self.mission_type, ok, items=items, elapsed_s=elapsed,
                                     retries=self.resends, failure=failure, error=error, result_code=result_code,
                                     **extra)
        self._next_resend = math.inf

    def _msg(self, name: str, **fields):
        return message(name, target_system=self.target_system, target_component=self.target_component,
                       mission_type=self.mission_type, **fields)

    @property
    def type_name(self) -> str:
        return TYPE_NAMES.get(self.mission_type, f"type {self.mission_type}")

    def _silence(self) -> str:
        total = self.timing.timeout_s * (self.timing.retries + 1)
        return f"{self.timing.retries} retries, {total:.3g} s without an answer"


class Upload(Transfer):
    """Send a list of items; success is the vehicle's MISSION_ACK ACCEPTED after the last one."""

    operation = "upload"

    def __init__(self, items: Sequence[MissionItem], mission_type: int, target: tuple[int, int],
                 timing: Timing = Timing(), vehicle_seen_at: float | None = None, reacks_last_item: bool = True):
        super().__init__(mission_type, target, timing)
        if not items:
            raise ValueError("an upload needs at least one item; clear the list instead of sending a count of 0")
        if [it.seq for it in items] != list(range(len(items))):
            raise ValueError("items must be numbered 0..n-1")
        if any(it.mission_type != mission_type for it in items):
            raise ValueError("every item must have the transfer's mission type")
        self.items = list(items)
        self.count = len(items)
        # Built before MISSION_COUNT goes out: answering a request is then only packing and sending.
        self._int_msgs = [it.to_mavlink(self.target_system, self.target_component, MAV) for it in self.items]
        self._sent_max = -1  # highest seq sent so far
        self._float_mode = False
        self._float_asks = 0
        self._vehicle_seen_at = vehicle_seen_at
        self._reacks_last_item = reacks_last_item
        self._not_ready_since: float | None = None
        self._zero_capacity = False
        self._stale_nacks = 0
        self._busy_answers = 0
        self.vehicle_texts: list[str] = []
        self.progress = (0, self.count)

    def start(self, now: float) -> list:
        self.started_at = now
        return self._expect(now, [self._count_msg()])

    def _count_msg(self):
        return self._msg("MISSION_COUNT", count=self.count)

    def _item_msg(self, seq: int):
        if not self._float_mode:
            return self._int_msgs[seq]
        it = self.items[seq]
        return MAV.MAVLink_mission_item_message(
            self.target_system, self.target_component, it.seq, it.frame, it.command, it.current, it.autocontinue,
            it.param1, it.param2, it.param3, it.param4, it.x, it.y, it.z, it.mission_type)

    def _handle(self, kind: str, msg, now: float) -> list:
        if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            return self._request(int(msg.seq), kind == "MISSION_REQUEST", now)
        if kind == "MISSION_ACK":
            return self._ack(int(msg.type), now)
        return []

    def _request(self, seq: int, float_request: bool, now: float) -> list:
        if seq >= self.count or seq > self._sent_max + 1:
            return []  # beyond the list, or skipping ahead: not ours to answer (MAVSDK does the same)
        if float_request and seq == 0 and self._sent_max == 0 and not self._float_mode:
            self._float_asks += 1
            if self._float_asks >= FLOAT_FALLBACK_AFTER:
                self._float_mode = True  # it does not take MISSION_ITEM_INT: old firmware
        if seq == self._sent_max + 1:
            self._answered(now)
            self._sent_max = seq
            self.progress = (seq, self.count)
            # Re-sent while waiting for the next request or the ACK: PX4 re-acks a repeated last
            # item (mavlink_mission.cpp handle_mission_item_both); ArduPilot answers a stale
            # earlier one with INVALID_SEQUENCE and goes on, and a repeated last one with ERROR
            # once its transfer is over (the ACK was lost: a download decides, see _ack) or takes
            # it (it was lost: ArduPilot itself asks again only after 1 s).
            return self._expect(now, [self._item_msg(seq)])
        # The vehicle asks again for an item we sent: it lost it. Answer, and keep waiting.
        self.resends += 1
        return [self._item_msg(seq)]

    def _ack(self, code: int, now: float) -> list:
        if code == ACCEPTED:
            if self._sent_max == self.count - 1:
                self._answered(now)
                notes = ["the vehicle only took MISSION_ITEM (float32 latitude and longitude)"] \
                    if self._float_mode else []
                self.progress = (self.count, self.count)
                self._finish(now, True, self.count, notes=notes)
            return []  # an ACCEPTED before the last item is a stale one (an earlier transfer's)
        if code == INVALID_SEQUENCE:
            self._stale_nacks += 1  # ArduPilot's answer to a duplicate; the upload goes on
            return []
        if code == NO_SPACE and self._sent_max < 0 and self._may_be_booting(now):
            self._expect_later(now, [self._count_msg()], self.timing.first_retry_s)
            return []
        if code == MAV.MAV_MISSION_ERROR and self._sent_max < 0 and self._retries_used < self.timing.retries:
            # PX4 answers MISSION_COUNT with ERROR while another transfer is open ("IGN
            # MISSION_COUNT: Busy"; its own time-out closes it within 5 s): try again later.
            self._retries_used += 1
            self._busy_answers += 1
            self._expect_later(now, [self._count_msg()], self.timing.timeout_s / 2)
            return []
        said = f' (the vehicle says: "{self.vehicle_texts[-1]}")' if self.vehicle_texts else ""
        if code == MAV.MAV_MISSION_ERROR and not self._reacks_last_item and self._sent_max == self.count - 1:
            # ArduPilot answers a repeated last item with a generic ERROR once it has accepted the
            # list: a link that duplicated the item, with the ACCEPTED lost or behind the ERROR,
            # gives just this. It cannot tell refusal from success, so a download decides, as
            # for a lost ACK (operations.upload verifies; it measured 1 in 50 uploads under the
            # loss benchmark's 5 % duplicates and 20 % loss).
            self._finish(now, False, self.count, Failure.REFUSED,
                         f"the vehicle answered the last {self.type_name} item ({self.count - 1} of {self.count}) "
                         f"with {mission_result_words(code)}{said}, which ArduPilot also sends for a repeated last item "
                         "after it accepted the list", result_code=code, at_item=self.count - 1, unacknowledged=True)
            return []
        at = max(self._sent_max, 0)
        where = f"at item {at} of {self.count}" if self._sent_max >= 0 else "at MISSION_COUNT"
        self._finish(now, False, self.count, Failure.REFUSED,
                     f"the vehicle refused the {self.type_name} upload {where}: {mission_result_words(code)}{said}",
                     result_code=code, at_item=at if self._sent_max >= 0 else None)
        return []

    def _may_be_booting(self, now: float) -> bool:
        """Whether a NO_SPACE may be a vehicle whose storage is not ready yet (see the module docstring)."""
        if self._not_ready_since is None:
            self._not_ready_since = now
        if now - self._not_ready_since > self.timing.boot_grace_s:
            return False
        young = self._vehicle_seen_at is not None and now - self._vehicle_seen_at < self.timing.boot_grace_s
        return young or self._zero_capacity

    def _statustext(self, text: str, now: float) -> list:
        self.vehicle_texts.append(text)
        m = re.search(r"Only (\d+) items are supported", text)
        if m and int(m.group(1)) == 0:
            self._zero_capacity = True
        elif m and self._sent_max < 0 and self._not_ready_since is not None:
            # ArduPilot sends this after its NO_SPACE: the vehicle is ready and the list is too long.
            self._finish(now, False, self.count, Failure.REFUSED,
                         f"the vehicle refused the {self.type_name} upload at MISSION_COUNT: "
                         f"{mission_result_words(NO_SPACE)}; it stores at most {m.group(1)} {self.type_name} items, "
                         f"this one has {self.count}", result_code=NO_SPACE)
        return []

    def _on_retry(self, now: float) -> None:
        if self._sent_max == self.count - 1 and self._reacks_last_item:
            # Every item went out and a whole wait passed without the final ACK (PX4 re-acks a
            # repeated last item: the ACK is not coming): stop here and let a download tell
            # (operations.upload does, when verifying). ArduPilot is asked again by the last item
            # for as long as the retries last: its upload stays open 8 s after the last item it
            # received (MissionItemProtocol upload_timeout_ms), and an upload that gave up after
            # one wait left a vehicle whose last item was lost twice holding all but that one.
            self._give_up(now)

    def _give_up(self, now: float) -> None:
        if self._sent_max < 0:
            error = f"no answer to MISSION_COUNT ({self.type_name}, {self.count} items) after {self._silence()}"
        elif self._sent_max == self.count - 1:
            waited = now - self._wait_sent  # since the last item first went
            error = (f"the vehicle asked for all {self.count} {self.type_name} items but no MISSION_ACK came "
                     f"within {waited:.3g} s")
        else:
            error = (f"timeout at {self.type_name} item {self._sent_max} of {self.count}: the vehicle asked for "
                     f"items 0 to {self._sent_max}, then stopped asking ({self._silence()})")
        self._finish(now, False, self.count, Failure.TIMEOUT, error,
                     at_item=self._sent_max if self._sent_max >= 0 else None,
                     unacknowledged=self._sent_max == self.count - 1)


class Download(Transfer):
    """Read the vehicle's list of one mission type, item by item."""

    operation = "download"

    def __init__(self, mission_type: int, target: tuple[int, int], timing: Timing = Timing()):
        super().__init__(mission_type, target, timing)
        self.count: int | None = None
        self.received: list[MissionItem] = []
        self.float_items = 0
        self.restarts = 0
        self.error_restarts = 0
        self.stale_errors = 0

    def start(self, now: float) -> list:
        self.started_at = now
        return self._expect(now, [self._msg("MISSION_REQUEST_LIST")])

    def _request(self, now: float) -> list:
        return self._expect(now, [self._msg("MISSION_REQUEST_INT", seq=len(self.received))])

    def _on_retry(self, now: float) -> None:
        # PX4 drops a download after 5 s without a request (MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT;
        # 0.5 s of wall time at SITL speedup 10) and then ignores requests, and serves only
        # the next item or the one before: after a whole silent wait, start again from the list.
        if self.count is not None:
            self.restarts += 1
            self.count = None
            self.received = []
            self.float_items = 0
            self._resend = [self._msg("MISSION_REQUEST_LIST")]

    def _handle(self, kind: str, msg, now: float) -> list:
        if kind == "MISSION_COUNT":
            if self.count is not None:
                return []  # a duplicate answer to a re-sent REQUEST_LIST
            self._answered(now)
            self.count = int(msg.count)
            self.progress = (0, self.count)
            if self.count == 0:
                self._finish(now, True, 0)
                return [self._msg("MISSION_ACK", type=ACCEPTED)]
            return self._request(now)
        if kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            if self.count is None or int(msg.seq) != len(self.received):
                return []  # a duplicate or an old item
            self._answered(now)
            self.received.append(MissionItem.from_mavlink(msg))
            self.float_items += kind == "MISSION_ITEM"
            self.progress = (len(self.received), self.count)
            if len(self.received) == self.count:
                notes = [f"{self.float_items} items came as float MISSION_ITEM"] if self.float_items else []
                self._finish(now, True, self.count, received=list(self.received), notes=notes)
                # Twice: a PX4 whose final ACK was lost stays in its download state for 5 s
                # and answers the next MISSION_COUNT with ERROR ("Busy"). A repeated ACK is ignored.
                ack = self._msg("MISSION_ACK", type=ACCEPTED)
                return [ack, ack]
            return self._request(now)
        if kind == "MISSION_ACK" and int(msg.type) != ACCEPTED:
            if self.count is None and int(msg.type) == MAV.MAV_MISSION_ERROR:
                # Before the count, a generic ERROR is an upload's late answer to a stale item
                # (ArduPilot acks a repeated item with ERROR once its transfer is over), not a
                # refusal of this download: ArduPilot refuses with DENIED, PX4 stays silent.
                self.stale_errors += 1
                return []
            if self.count is None and int(msg.type) == MAV.MAV_MISSION_DENIED and self._retries_used < self.timing.retries:
                # ArduPilot refuses a download while an upload is open ("someone is uploading a
                # mission", MissionItemProtocol::handle_mission_request_list), ours whose last
                # item was lost included; it closes within 8 s: ask again after a wait.
                self._retries_used += 1
                self._expect_later(now, [self._msg("MISSION_REQUEST_LIST")], self.timing.timeout_s)
                return []
            if self.count is not None and int(msg.type) == MAV.MAV_MISSION_ERROR \
                    and self.error_restarts < self.timing.retries:
                # PX4 abandons a download with a generic ERROR when a request arrives out of
                # order ("Req. WP was unexpected": a delayed duplicate on a lossy link). Reading
                # changes nothing on the vehicle, so start again from the list.
                self.error_restarts += 1
                self.restarts += 1
                self.count = None
                self.received = []
                self.float_items = 0
                return self._expect(now, [self._msg("MISSION_REQUEST_LIST")])
            where = "before sending the count" if self.count is None else \
                f"at item {len(self.received)} of {self.count}"
            self._finish(now, False, self.count or 0, Failure.REFUSED,
                         f"the vehicle refused the {self.type_name} download {where}: {mission_result_words(int(msg.type))}",
                         result_code=int(msg.type))
        return []

    def _give_up(self, now: float) -> None:
        if self.count is None:
            error = f"no answer to MISSION_REQUEST_LIST ({self.type_name}) after {self._silence()}"
        else:
            error = (f"timeout at {self.type_name} item {len(self.received)} of {self.count}: the vehicle stopped "
                     f"sending items ({self._silence()})")
        self._finish(now, False, self.count or 0, Failure.TIMEOUT, error)


class Clear(Transfer):
    """Delete the vehicle's list of one mission type (MISSION_CLEAR_ALL)."""

    operation = "clear"

    def start(self, now: float) -> list:
        self.started_at = now
        return self._expect(now, [self._msg("MISSION_CLEAR_ALL")])

    def _handle(self, kind: str, msg, now: float) -> list:
        if kind != "MISSION_ACK":
            return []
        code = int(msg.type)
        self._answered(now)
        if code == ACCEPTED:
            self._finish(now, True, 0)
        else:
            self._finish(now, False, 0, Failure.REFUSED,
                         f"the vehicle refused to clear its {self.type_name}: {mission_result_words(code)}", result_code=code)
        return []

    def _give_up(self, now: float) -> None:
        self._finish(now, False, 0, Failure.TIMEOUT,
                     f"no answer to MISSION_CLEAR_ALL ({self.type_name}) after {self._silence()}")


__all__ = ["Timing", "RoundTrip", "RetryTimer", "Transfer", "Upload", "Download", "Clear"]
