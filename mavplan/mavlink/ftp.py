"""MAVLink FTP on the wire: the FILE_TRANSFER_PROTOCOL payload, its opcodes and error codes.

The protocol (mavlink-devguide services/ftp.md; common.xml FILE_TRANSFER_PROTOCOL): each
message carries a 251-byte payload whose first 12 bytes are a header - uint16 seq, uint8
session, opcode, size, req_opcode, burst_complete, padding, uint32 offset - and up to 239 data
bytes. A request gets one reply (ACK or NAK, ``req_opcode`` naming the request, ``seq`` one
more than the request's); a burst read gets a stream of ACKs, one ``seq`` each, then a NAK
(end of file) or a last ACK with ``burst_complete``. A NAK's first data byte is the error code,
its second the errno when the code is FailErrno.

The opcodes and the header packing are pymavlink's (``pymavlink.mavftp_op``); the error codes
are written out here because pymavlink keeps them in ``pymavlink.mavftp``, which imports
``mavutil`` and with it numpy. This module is codec only: the client's state machines are
:mod:`mavplan.mavlink.ftp_client`, ArduPilot's vehicle side :mod:`mavplan.mavlink.sim.ftp_server`.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from pymavlink import mavftp_op as op

from mavplan.dialect import MAV

PAYLOAD_LEN = 251
HEADER_LEN = 12
MAX_DATA = PAYLOAD_LEN - HEADER_LEN  # 239
HEADER = struct.Struct("<HBBBBBBI")  # the layout pymavlink's FTP_OP.pack writes

NONE = op.OP_None
TERMINATE_SESSION = op.OP_TerminateSession
RESET_SESSIONS = op.OP_ResetSessions
LIST_DIRECTORY = op.OP_ListDirectory
OPEN_FILE_RO = op.OP_OpenFileRO
READ_FILE = op.OP_ReadFile
CREATE_FILE = op.OP_CreateFile
WRITE_FILE = op.OP_WriteFile
REMOVE_FILE = op.OP_RemoveFile
CREATE_DIRECTORY = op.OP_CreateDirectory
REMOVE_DIRECTORY = op.OP_RemoveDirectory
OPEN_FILE_WO = op.OP_OpenFileWO
TRUNCATE_FILE = op.OP_TruncateFile
RENAME = op.OP_Rename
CALC_FILE_CRC32 = op.OP_CalcFileCRC32
BURST_READ_FILE = op.OP_BurstReadFile
ACK = op.OP_Ack
NAK = op.OP_Nack

OPCODE_NAMES = {v: k[3:] for k, v in vars(op).items() if k.startswith("OP_")}

# NAK error codes (MAVLink FTP spec, "NAK error information").
FAIL = 1
FAIL_ERRNO = 2
INVALID_DATA_SIZE = 3
INVALID_SESSION = 4
NO_SESSIONS_AVAILABLE = 5
END_OF_FILE = 6
UNKNOWN_COMMAND = 7
FILE_EXISTS = 8
FILE_PROTECTED = 9
FILE_NOT_FOUND = 10
ERROR_WORDS = {
    FAIL: "failed", FAIL_ERRNO: "failed with an error of the vehicle's file system",
    INVALID_DATA_SIZE: "invalid data size", INVALID_SESSION: "invalid session (another ground station has a "
    "file open)", NO_SESSIONS_AVAILABLE: "no session available", END_OF_FILE: "end of file",
    UNKNOWN_COMMAND: "unknown command", FILE_EXISTS: "the file exists", FILE_PROTECTED: "the file is protected",
    FILE_NOT_FOUND: "no such file",
}


@dataclass(frozen=True)
class Packet:
    """One FILE_TRANSFER_PROTOCOL payload."""

    seq: int
    session: int
    opcode: int
    size: int = 0
    req_opcode: int = 0
    burst_complete: int = 0
    offset: int = 0
    data: bytes = b""

    @property
    def error(self) -> int:
        """A NAK's error code (0 for an ACK or a NAK without one)."""
        return self.data[0] if self.opcode == NAK and self.size >= 1 and self.data else 0

    @property
    def errno(self) -> int:
        return self.data[1] if self.opcode == NAK and self.size >= 2 and len(self.data) > 1 else 0

    def describe_error(self) -> str:
        words = ERROR_WORDS.get(self.error, f"error {self.error}")
        return f"{words} (errno {self.errno})" if self.error == FAIL_ERRNO and self.errno else words

    def pack(self) -> bytes:
        """The 251-byte payload: pymavlink's FTP_OP header and the data, zero-padded."""
        raw = op.FTP_OP(self.seq & 0xFFFF, self.session, self.opcode, self.size, self.req_opcode,
                        self.burst_complete, self.offset, bytearray(self.data)).pack()
        if len(raw) > PAYLOAD_LEN:
            raise ValueError(f"an FTP payload holds at most {MAX_DATA} data bytes, got {len(self.data)}")
        return bytes(raw) + bytes(PAYLOAD_LEN - len(raw))

    def message(self, target_system: int, target_component: int):
        return MAV.MAVLink_file_transfer_protocol_message(0, target_system, target_component, self.pack())

    @classmethod
    def unpack(cls, payload: bytes) -> "Packet":
        payload = bytes(payload)
        if len(payload) < HEADER_LEN:
            payload += bytes(HEADER_LEN - len(payload))
        seq, session, opcode, size, req_opcode, burst, _, offset = HEADER.unpack_from(payload)
        return cls(seq, session, opcode, size, req_opcode, burst, offset, payload[HEADER_LEN:HEADER_LEN + size])

    @classmethod
    def from_message(cls, msg) -> "Packet":
        return cls.unpack(bytes(msg.payload))

    def __str__(self) -> str:
        name = OPCODE_NAMES.get(self.opcode, str(self.opcode))
        req = f" for {OPCODE_NAMES.get(self.req_opcode, self.req_opcode)}" if self.opcode in (ACK, NAK) else ""
        err = f" ({self.describe_error()})" if self.opcode == NAK else ""
        return f"{name}{req} seq {self.seq} session {self.session} offset {self.offset} size {self.size}{err}"


def path_data(path: str) -> bytes:
    """A path as a request's data (its size is the length; no terminating zero, as ArduPilot
    4.6 wants: it refuses a size that is not the string's length)."""
    data = path.encode()
    if not data or len(data) > MAX_DATA:
        raise ValueError(f"an FTP path is 1 to {MAX_DATA} bytes, got {len(data)}")
    return data


__all__ = ["Packet", "path_data", "MAX_DATA", "PAYLOAD_LEN", "ERROR_WORDS", "OPCODE_NAMES"]
