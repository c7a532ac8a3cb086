"""What a MAVLink operation ended with: an explicit outcome, a sentence for people, an exit code.

Every operation returns a :class:`TransferResult`; nothing reports success by a bare boolean.
The command line turns a failed result into one line on stderr and one of these exit codes:

| code | meaning |
|---|---|
| 2 | bad input (a file, an option), before anything was sent |
| 4 | no vehicle, or the link was lost / the vehicle stopped answering |
| 5 | the vehicle refused (a MAV_MISSION_RESULT other than ACCEPTED, a denied command) |
| 6 | the upload went through but the vehicle holds something else (verify mismatch) |
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

from mavplan.errors import MavplanError
from mavplan.dialect import MAV, result_name

EXIT_NO_VEHICLE = 4
EXIT_REFUSED = 5
EXIT_MISMATCH = 6

# MAV_MISSION_RESULT in words (common.xml descriptions, said the way a pilot reads them).
RESULT_WORDS = {
    MAV.MAV_MISSION_ACCEPTED: "accepted",
    MAV.MAV_MISSION_ERROR: "a generic error: the vehicle is not accepting mission commands now",
    MAV.MAV_MISSION_UNSUPPORTED_FRAME: "an unsupported coordinate frame",
    MAV.MAV_MISSION_UNSUPPORTED: "an unsupported command",
    MAV.MAV_MISSION_NO_SPACE: "no space: the vehicle cannot store this many items",
    MAV.MAV_MISSION_INVALID: "an invalid parameter",
    MAV.MAV_MISSION_INVALID_PARAM1: "an invalid param1",
    MAV.MAV_MISSION_INVALID_PARAM2: "an invalid param2",
    MAV.MAV_MISSION_INVALID_PARAM3: "an invalid param3",
    MAV.MAV_MISSION_INVALID_PARAM4: "an invalid param4",
    MAV.MAV_MISSION_INVALID_PARAM5_X: "an invalid latitude (param5/x)",
    MAV.MAV_MISSION_INVALID_PARAM6_Y: "an invalid longitude (param6/y)",
    MAV.MAV_MISSION_INVALID_PARAM7: "an invalid altitude (param7/z)",
    MAV.MAV_MISSION_INVALID_SEQUENCE: "an item out of sequence",
    MAV.MAV_MISSION_DENIED: "denied: the vehicle is not accepting this from us (another ground station may be "
                            "transferring)",
    MAV.MAV_MISSION_OPERATION_CANCELLED: "the operation was cancelled (the vehicle gave up waiting)",
}


def mission_result_words(result: int) -> str:
    """``MAV_MISSION_NO_SPACE (no space: ...)`` for 4."""
    return f"{result_name(result)} ({RESULT_WORDS.get(result, 'unknown result')})"


class Failure(enum.Enum):
    """Why an operation did not succeed; each kind has its exit code."""

    NO_VEHICLE = "no_vehicle"  # no heartbeat from an autopilot within the timeout
    TIMEOUT = "timeout"  # the vehicle stopped answering mid-operation
    LINK_LOST = "link_lost"  # ... and its heartbeat stopped too
    REFUSED = "refused"  # a MAV_MISSION_RESULT (or MAV_RESULT) other than success
    MISMATCH = "mismatch"  # a verifying download differs from what was sent

    @property
    def exit_code(self) -> int:
        return {Failure.REFUSED: EXIT_REFUSED, Failure.MISMATCH: EXIT_MISMATCH}.get(self, EXIT_NO_VEHICLE)


TYPE_NAMES = {MAV.MAV_MISSION_TYPE_MISSION: "mission", MAV.MAV_MISSION_TYPE_FENCE: "fence",
              MAV.MAV_MISSION_TYPE_RALLY: "rally"}
TYPES_BY_NAME = {v: k for k, v in TYPE_NAMES.items()}


@dataclass
class TransferResult:
    """The outcome of one upload, download or clear of one mission type."""

    operation: str  # "upload" | "download" | "clear" | "verify"
    mission_type: int
    ok: bool
    items: int = 0
    elapsed_s: float | None = None  # first protocol message sent -> final message received
    verify_s: float | None = None  # the verifying download, when there was one
    retries: int = 0  # messages re-sent because no answer came in time
    failure: Failure | None = None
    error: str | None = None
    result_code: int | None = None  # the MAV_MISSION_RESULT that ended it, if one did
    at_item: int | None = None  # the item a failed upload stopped at
    unacknowledged: bool = False  # every item was sent, but no final ACK came
    received: list = field(default_factory=list)  # MissionItems of a download
    notes: list[str] = field(default_factory=list)  # what is worth telling but is not an error
    method: str | None = None  # "ftp" or "mission": how the list went (mavplan.mavlink.ftp_missions)
    verify_method: str | None = None  # how an upload was read back
    held: str | None = None  # what the vehicle holds after a failure, where the failure's kind does not tell

    @property
    def type_name(self) -> str:
        return TYPE_NAMES.get(self.mission_type, str(self.mission_type))

    @property
    def exit_code(self) -> int:
        return 0 if self.ok else (self.failure.exit_code if self.failure else 1)

    def summary(self) -> dict[str, Any]:
        """The one-line JSON object `mavplan upload --json` prints per transfer type."""
        out: dict[str, Any] = {"ok": self.ok, "type": self.type_name, "operation": self.operation,
                               "items": self.items}
        key = {"upload": "upload_s", "download": "download_s", "clear": "clear_s", "verify": "verify_s"}[self.operation]
        out[key] = None if self.elapsed_s is None else round(self.elapsed_s, 6)
        if self.operation == "upload":
            out["verify_s"] = None if self.verify_s is None else round(self.verify_s, 6)
        if self.method is not None:
            out["method"] = self.method
        if self.verify_method is not None:
            out["verify_method"] = self.verify_method
        out["retries"] = self.retries
        out["error"] = self.error
        if self.failure is not None:
            out["failure"] = self.failure.value
            out["exit_code"] = self.exit_code
        if self.result_code is not None:
            out["result"] = result_name(self.result_code)
        return out


class MavlinkError(MavplanError):
    """A MAVLink operation failed: one line, and the exit code of its failure kind."""

    def __init__(self, message: str, failure: Failure):
        super().__init__(message)
        self.failure = failure
        self.exit_code = failure.exit_code
