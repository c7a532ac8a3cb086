"""Socket connection strings (``udpin:``, ``udpout:``, ``udp:``, ``tcp:``, ``tcpin:``) opened
without pymavlink's ``mavutil``.

``mavutil`` imports ``mavextra``, which imports numpy: 0.25 s before the first packet, most of
what `mavplan upload FILE.plan` would spend starting. These sockets are made the way
``mavutil.mavudp``, ``mavtcp`` and ``mavtcpin`` make them (bound with SO_REUSEADDR when
listening, non-blocking, TCP_NODELAY), and the MAVLink parser and packer is the dialect's own
``MAVLink`` class, as ``mavutil`` builds it. Anything else (serial devices, ``udpbcast:``, log
files) is left to ``mavutil`` (:func:`open_socket` returns None).
"""

from __future__ import annotations

import socket
import time

from mavplan.dialect import MAV

SCHEMES = ("udpin:", "udpout:", "udp:", "tcpin:", "tcp:")
# MAVLink 2 signing timestamps count 10 microseconds from 2015-01-01 (mavutil.setup_signing).
SIGNING_EPOCH = 1420070400


class SocketConnection:
    """What :mod:`mavplan.mavlink.transport` and the link need of a ``mavutil`` connection: the
    socket (``port``, or ``listen`` for ``tcpin:``), the MAVLink packer and parser (``mav``),
    our ids, and signing set-up."""

    def __init__(self, kind: str, mav, source_system: int, source_component: int):
        self.kind = kind  # "udp" | "tcp" | "tcpin"
        self.mav = mav
        self.source_system = source_system
        self.source_component = source_component
        self.port: socket.socket | None = None
        self.listen: socket.socket | None = None
        self.udp_server = False
        self.destination_addr: tuple[str, int] | None = None

    def setup_signing(self, secret_key: bytes, sign_outgoing: bool = True, allow_unsigned_callback=None,
                      link_id: int = 0) -> None:
        """As ``mavutil.mavfile.setup_signing``: sign what is sent, check what is received."""
        signing = self.mav.signing
        signing.secret_key = secret_key
        signing.sign_outgoing = sign_outgoing
        signing.allow_unsigned_callback = allow_unsigned_callback
        signing.link_id = link_id
        signing.timestamp = int((max(time.time(), SIGNING_EPOCH) - SIGNING_EPOCH) * 100_000)

    def close(self) -> None:
        for s in (self.port, self.listen):
            if s is not None:
                s.close()


def _address(rest: str) -> tuple[str, int]:
    host, sep, port = rest.rpartition(":")
    if not sep or not port.isdigit() or ":" in host:
        raise ValueError(f"ports must be given as host:port, got {rest!r}")
    return host, int(port)


def open_socket(url: str, source_system: int, source_component: int, listen_udp: bool = True) \
        -> SocketConnection | None:
    """The connection for a socket URL; None for anything else. ``udp:`` listens, as in
    ``mavutil`` (``listen_udp=False`` makes it send instead). Raises OSError (and
    ConnectionRefusedError for a TCP peer that is not listening) or ValueError."""
    scheme = next((s for s in SCHEMES if url.startswith(s)), None)
    if scheme is None:
        return None
    host, port = _address(url[len(scheme):])
    mav = MAV.MAVLink(None, srcSystem=source_system, srcComponent=source_component)
    mav.robust_parsing = True
    if scheme.startswith("udp"):
        conn = SocketConnection("udp", mav, source_system, source_component)
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        conn.udp_server = scheme == "udpin:" or (scheme == "udp:" and listen_udp)
        try:
            if conn.udp_server:
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                sock.bind((host, port))
            else:
                conn.destination_addr = (host, port)
        except OSError:
            sock.close()
            raise
        sock.setblocking(False)
        conn.port = sock
        return conn
    if scheme == "tcpin:":
        conn = SocketConnection("tcpin", mav, source_system, source_component)
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            sock.bind((host, port))
            sock.listen(1)
        except OSError:
            sock.close()
            raise
        sock.setblocking(False)
        conn.listen = sock
        return conn
    conn = SocketConnection("tcp", mav, source_system, source_component)
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        sock.connect((host, port))
    except OSError:
        sock.close()
        raise
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    sock.setblocking(False)
    conn.port = sock
    return conn


__all__ = ["SocketConnection", "open_socket", "SCHEMES"]
