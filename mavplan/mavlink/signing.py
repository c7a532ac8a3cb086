"""MAVLink 2 message signing: the key, where it comes from, and what is accepted unsigned.

The key is 32 bytes, given as 64 hex digits or as a file. A file holds the raw 32 bytes, or
the hex text; a file that others can read is refused, since anyone holding the key can fly
the vehicle (MAVLink's signing guide: "the secret key ... should be kept secret").
Outgoing messages are signed by pymavlink (``mavfile.setup_signing``). Incoming ones must
carry a valid signature, unless ``allow_unsigned``; ``allow`` lists message ids that pass
unsigned anyway (a vehicle, like PX4, lets HEARTBEAT through unsigned).
"""

from __future__ import annotations

import os
import re
import stat
from dataclasses import dataclass, field
from pathlib import Path

from mavplan.errors import MavplanError

KEY_BYTES = 32
MAX_KEY_FILE_BYTES = 4096


class SigningKeyError(MavplanError):
    """A signing key that cannot be used: exit code 2."""


@dataclass(frozen=True)
class Signing:
    key: bytes
    allow_unsigned: bool = False
    allow: frozenset[int] = field(default_factory=frozenset)  # message ids accepted unsigned
    link_id: int = 0

    def apply(self, conn) -> None:
        """Sign what ``conn`` (a pymavlink mavfile) sends; check what it receives."""
        allow_all, allow = self.allow_unsigned, self.allow

        def accept_unsigned(mav, msg_id: int) -> bool:
            return allow_all or msg_id in allow

        conn.setup_signing(self.key, sign_outgoing=True, allow_unsigned_callback=accept_unsigned,
                           link_id=self.link_id)


def parse_key(text: str, what: str = "--signing-key") -> bytes:
    """64 hex digits, or a file holding the key (raw 32 bytes, or hex), as bytes."""
    value = text.strip()
    if re.fullmatch(r"[0-9a-fA-F]{64}", value):
        return bytes.fromhex(value)
    path = Path(text)
    if not path.exists():
        if re.fullmatch(r"[0-9a-fA-F]+", value):
            raise SigningKeyError(f"{what}: a key is 64 hex digits (32 bytes), got {len(value)} digits")
        raise SigningKeyError(f"{what}: {text}: neither 64 hex digits nor an existing key file")
    try:
        info = path.stat()
    except OSError as exc:
        raise SigningKeyError(f"{what}: {text}: cannot read the key file ({exc.strerror})") from None
    if not stat.S_ISREG(info.st_mode):
        raise SigningKeyError(f"{what}: {text}: is not a regular file")
    if info.st_mode & (stat.S_IRGRP | stat.S_IROTH | stat.S_IWGRP | stat.S_IWOTH):
        raise SigningKeyError(f"{what}: {text}: the key file can be read by others (mode "
                              f"{stat.filemode(info.st_mode)}); make it private first: chmod 600 {text}")
    if info.st_size > MAX_KEY_FILE_BYTES:
        raise SigningKeyError(f"{what}: {text}: {info.st_size} bytes is too large for a key file")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise SigningKeyError(f"{what}: {text}: cannot read the key file ({exc.strerror})") from None
    if len(data) == KEY_BYTES:
        return data
    try:
        hex_text = data.decode("ascii").strip()
    except UnicodeDecodeError:
        hex_text = ""
    if re.fullmatch(r"[0-9a-fA-F]{64}", hex_text):
        return bytes.fromhex(hex_text)
    raise SigningKeyError(f"{what}: {text}: a key file holds 32 bytes or 64 hex digits, this one has "
                          f"{len(data)} bytes")


def signing_from_args(key_text: str | None, allow_unsigned: bool, allow: frozenset[int] = frozenset()) \
        -> Signing | None:
    if key_text is None:
        if allow_unsigned:
            raise SigningKeyError("--allow-unsigned: only makes sense with --signing-key")
        return None
    return Signing(parse_key(key_text), allow_unsigned=allow_unsigned, allow=allow,
                   link_id=os.getpid() % 256)


__all__ = ["Signing", "SigningKeyError", "parse_key", "signing_from_args"]
