"""ArduPilot's mission files: ``@MISSION/mission.dat``, ``fence.dat`` and ``rally.dat``.

ArduPilot serves its mission, fence and rally lists as virtual files over MAVLink FTP
(libraries/AP_Filesystem/AP_Filesystem_Mission.cpp and .h, ArduPilot 4.6):

- a 10-byte little-endian header: uint16 magic 0x763d, uint16 data type (MAV_MISSION_TYPE),
  uint16 options (bit 0: do not clear the old mission first), uint16 start (the first item's
  seq; 0 for a whole upload), uint16 item count;
- then each item as the 38-byte MISSION_ITEM_INT payload, fields in wire order.

(The comment above ``read()`` in that file still describes an older layout - magic 0x671b and a
uint32 count; the ``struct header`` in the .h and ArduCopter 4.6.2 SITL say the above.)

Reading any of the three gives what a mission-protocol download gives, item by item
(``AP_Mission::get_item``: home at mission seq 0, fields normalised), with the item count
read when the file was opened. In the items ArduPilot writes, ``mission_type`` and ``seq`` are
not to be trusted (4.6.2 leaves mission_type 127), nor x, y and z of a command without a
location (:func:`as_downloaded`): the header's type and the item's place in the file say what
they are. Only ``mission.dat`` can be written, and only whole: the file is
checked when it is closed - magic, a count that matches the bytes, no all-zero item - then
the mission is cleared and every item added (a bad item part-way leaves the mission cut
there); a file that fails is dropped, and ArduCopter 4.6.2 still answers the close with ACK.

Items are packed and unpacked by pymavlink's MISSION_ITEM_INT message class: packed with its
``pack`` (whose zero tail MAVLink 2 trims, so it is padded back to 38 bytes), unpacked by
framing the 38 bytes as a message and decoding it.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Sequence

from mavplan.dialect import MAV
from mavplan.mavlink.storage import AP_LOCATED
from mavplan.mission.model import FENCE, MISSION, RALLY, MissionItem

MAGIC = 0x763D
OPTION_NO_CLEAR = 1
HEADER = struct.Struct("<HHHHH")  # ArduPilot's own struct header, not a MAVLink message
ITEM_CLASS = MAV.MAVLink_mission_item_int_message
ITEM_SIZE = ITEM_CLASS.unpacker.size  # 38
FILE_NAMES = {MISSION: "@MISSION/mission.dat", FENCE: "@MISSION/fence.dat", RALLY: "@MISSION/rally.dat"}
WRITABLE = frozenset({MISSION})  # fence.dat and rally.dat open for writing, but close() loads a mission


class MissionFileError(ValueError):
    """A file that is not an ArduPilot mission file (or not the one asked for)."""


@dataclass(frozen=True)
class Header:
    mission_type: int
    count: int
    options: int = 0
    start: int = 0

    def pack(self) -> bytes:
        return HEADER.pack(MAGIC, self.mission_type, self.options, self.start, self.count)


_codec = MAV.MAVLink(None, 0, 0)  # pymavlink's packer and parser, for one item at a time
_carrier = ITEM_CLASS(*([0] * len(ITEM_CLASS.fieldnames)))


def pack_item(item: MissionItem, target: tuple[int, int] = (0, 0)) -> bytes:
    """One item's 38-byte MISSION_ITEM_INT payload (``target``: its target system and component)."""
    msg = item.to_mavlink(target[0], target[1], MAV)
    msg.pack(_codec)
    payload = bytes(msg._payload)
    return payload + bytes(ITEM_SIZE - len(payload))


def unpack_item(payload: bytes, seq: int, mission_type: int) -> MissionItem:
    """An item from its 38 bytes; ``seq`` and ``mission_type`` from where it is in which file."""
    if len(payload) != ITEM_SIZE:
        raise MissionFileError(f"an item is {ITEM_SIZE} bytes, got {len(payload)}")
    frame = MAV.MAVLink_message._pack(_carrier, _codec, ITEM_CLASS.crc_extra, bytes(payload))
    msg = _codec.decode(bytearray(frame))
    return MissionItem.from_mavlink(msg).replace(seq=seq, mission_type=mission_type)


# Commands whose x, y and z mission_cmd_to_mavlink_int sets itself: the located ones (but
# NAV_RETURN_TO_LAUNCH, which ArduCopter 4.6.2 reads out with another item's location) and
# those that keep other values there.
_SETS_XYZ = (AP_LOCATED - {MAV.MAV_CMD_NAV_RETURN_TO_LAUNCH}) | {
    MAV.MAV_CMD_DO_DIGICAM_CONFIGURE, MAV.MAV_CMD_DO_DIGICAM_CONTROL, MAV.MAV_CMD_NAV_SCRIPT_TIME,
    MAV.MAV_CMD_NAV_ATTITUDE_TIME, MAV.MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW,
}


def as_downloaded(item: MissionItem) -> MissionItem:
    """A mission item read from ArduPilot's mission.dat as a download gives it. Its read() fills one
    MISSION_ITEM_INT for all the items of a read, and AP_Mission::mission_cmd_to_mavlink_int
    leaves x, y and z alone for commands without a location ("callers ... fill parts of packet
    in before calling this method"): there they are the item before's. A download's packet is
    new for each item, so they are 0."""
    if item.mission_type != MISSION or item.command in _SETS_XYZ:
        return item
    return item.replace(x=0.0, y=0.0, z=0.0)


def encode(items: Sequence[MissionItem], mission_type: int = MISSION, options: int = 0, start: int = 0) -> bytes:
    """The file for ``items`` (a whole list, as uploaded: seq 0..n-1)."""
    if len(items) > 0xFFFE:
        raise MissionFileError(f"a mission file holds at most 65534 items, got {len(items)}")
    return Header(mission_type, len(items), options, start).pack() + b"".join(pack_item(it) for it in items)


def decode_header(data: bytes) -> Header:
    if len(data) < HEADER.size:
        raise MissionFileError(f"the file is {len(data)} bytes, shorter than its {HEADER.size}-byte header")
    magic, mtype, options, start, count = HEADER.unpack_from(data)
    if magic != MAGIC:
        raise MissionFileError(f"not a mission file: magic 0x{magic:04x}, expected 0x{MAGIC:04x}")
    return Header(mtype, count, options, start)


def decode(data: bytes, mission_type: int | None = None) -> list[MissionItem]:
    """The items of a whole file; ``mission_type``, when given, must be the header's."""
    head = decode_header(data)
    if mission_type is not None and head.mission_type != mission_type:
        raise MissionFileError(f"the file holds mission type {head.mission_type}, expected {mission_type}")
    body = len(data) - HEADER.size
    if body != head.count * ITEM_SIZE:
        raise MissionFileError(f"the header counts {head.count} items ({head.count * ITEM_SIZE} bytes), "
                               f"the file has {body} bytes after it")
    return [as_downloaded(unpack_item(data[HEADER.size + i * ITEM_SIZE: HEADER.size + (i + 1) * ITEM_SIZE],
                                      head.start + i, head.mission_type)) for i in range(head.count)]


def file_size(count: int) -> int:
    return HEADER.size + count * ITEM_SIZE


__all__ = ["MAGIC", "Header", "FILE_NAMES", "WRITABLE", "ITEM_SIZE", "MissionFileError", "encode", "decode",
           "decode_header", "pack_item", "unpack_item", "as_downloaded", "file_size", "OPTION_NO_CLEAR"]
