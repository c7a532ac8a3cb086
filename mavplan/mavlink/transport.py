"""Bytes in and out of a pymavlink connection, one class per kind of socket.

:mod:`mavplan.mavlink.sockets` opens socket connection strings, pymavlink's ``mavutil`` the
rest (so every connection string it knows works); reading and writing go through these small classes because the ``mavutil`` ones print to
stdout, reconnect silently when a TCP peer leaves, and cost more per datagram than a
transfer of a thousand items can afford. All raise ConnectionError when a peer that cannot
come back (the vehicle's end of a TCP connection) is gone.
"""

from __future__ import annotations

import select
import socket


class Transport:
    """Reads what has arrived (b"" when nothing has) and writes whole MAVLink frames."""

    datagrams = False  # each read returns whole frames (a UDP datagram), not a byte stream
    last_peer: object = None  # where the last read came from, where a socket has several peers

    def fileno(self) -> int:
        raise NotImplementedError

    def read(self) -> bytes:
        raise NotImplementedError

    def write(self, buf: bytes) -> None:
        raise NotImplementedError

    def write_to(self, buf: bytes, peer: object) -> None:
        """Write to one peer (a ``last_peer``); a transport with one peer writes to it."""
        self.write(buf)

    def close(self) -> None:
        pass


class UdpTransport(Transport):
    """``udpout:`` sends to its address; ``udpin:``/``udp:`` writes to every peer it has heard, or
    (``write_to``) to one of them."""

    datagrams = True

    def __init__(self, conn):
        self.conn = conn
        self.sock: socket.socket = conn.port
        self.listening = bool(conn.udp_server)
        self.peers: list[tuple[str, int]] = []
        self.destination = None if self.listening else (socket.gethostbyname(conn.destination_addr[0]),
                                                        conn.destination_addr[1])

    def fileno(self) -> int:
        return self.sock.fileno()

    def read(self) -> bytes:
        try:
            data, addr = self.sock.recvfrom(65536)
        except (BlockingIOError, InterruptedError):
            return b""
        except ConnectionRefusedError:  # an ICMP "port unreachable" for an earlier datagram
            return b""
        if self.listening and addr not in self.peers:
            self.peers.append(addr)
        self.last_peer = addr
        return data

    def write(self, buf: bytes) -> None:
        if self.destination is not None:
            self._sendto(buf, self.destination)
        else:
            for addr in self.peers:  # nobody heard yet: nothing to send to
                self._sendto(buf, addr)

    def write_to(self, buf: bytes, peer: object) -> None:
        if self.destination is None and peer in self.peers:
            self._sendto(buf, peer)  # type: ignore[arg-type]
        else:
            self.write(buf)

    def _sendto(self, buf: bytes, addr: tuple[str, int]) -> None:
        try:
            self.sock.sendto(buf, addr)
        except (BlockingIOError, ConnectionRefusedError):
            pass  # a datagram lost, as on any lossy link
        except OSError as exc:
            raise ConnectionError(f"cannot send ({exc.strerror or exc})") from None

    def close(self) -> None:
        self.conn.close()


class _SocketStream(Transport):
    def _recv(self, sock: socket.socket) -> bytes | None:
        """Bytes, b"" when nothing is there, None when the peer closed the connection."""
        try:
            data = sock.recv(65536)
        except (BlockingIOError, InterruptedError):
            return b""
        except OSError:
            return None
        return data or None

    @staticmethod
    def _send_all(sock: socket.socket, buf: bytes) -> bool:
        view = memoryview(buf)
        while view:
            try:
                n = sock.send(view)
            except (BlockingIOError, InterruptedError):
                select.select([], [sock], [], 1.0)
                continue
            except OSError:
                return False
            view = view[n:]
        return True


class TcpTransport(_SocketStream):
    """``tcp:HOST:PORT``: a client of the vehicle (SITL's SERIAL0)."""

    def __init__(self, conn):
        self.conn = conn
        self.sock: socket.socket = conn.port

    def fileno(self) -> int:
        return self.sock.fileno()

    def read(self) -> bytes:
        data = self._recv(self.sock)
        if data is None:
            raise ConnectionError("the vehicle closed the TCP connection")
        return data

    def write(self, buf: bytes) -> None:
        if not self._send_all(self.sock, buf):
            raise ConnectionError("the TCP connection to the vehicle is broken")

    def close(self) -> None:
        self.sock.close()


class TcpListenTransport(_SocketStream):
    """``tcpin:HOST:PORT``: waits for a ground station; one at a time, the next after it leaves."""

    def __init__(self, conn):
        self.conn = conn
        self.listen: socket.socket = conn.listen
        self.sock: socket.socket | None = None

    def fileno(self) -> int:
        return (self.sock or self.listen).fileno()

    def read(self) -> bytes:
        if self.sock is None:
            try:
                self.sock, _ = self.listen.accept()
            except OSError:
                return b""
            self.sock.setblocking(False)
            self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        data = self._recv(self.sock)
        if data is None:
            self._drop()
            return b""
        return data

    def write(self, buf: bytes) -> None:
        if self.sock is not None and not self._send_all(self.sock, buf):
            self._drop()

    def _drop(self) -> None:
        if self.sock is not None:
            self.sock.close()
            self.sock = None

    def close(self) -> None:
        self._drop()
        self.listen.close()


class MavfileTransport(Transport):
    """Anything else pymavlink opens (serial ports): its own recv and write."""

    def __init__(self, conn):
        self.conn = conn

    def fileno(self) -> int:
        return self.conn.fd

    def read(self) -> bytes:
        data = self.conn.recv(65536)
        return bytes(data) if data else b""

    def write(self, buf: bytes) -> None:
        self.conn.write(buf)

    def close(self) -> None:
        self.conn.close()


def transport_for(conn) -> Transport:
    from mavplan.mavlink.sockets import SocketConnection

    if isinstance(conn, SocketConnection):
        return {"udp": UdpTransport, "tcp": TcpTransport, "tcpin": TcpListenTransport}[conn.kind](conn)
    from pymavlink import mavutil

    if isinstance(conn, mavutil.mavudp):
        return UdpTransport(conn)
    if isinstance(conn, mavutil.mavtcpin):
        return TcpListenTransport(conn)
    if isinstance(conn, mavutil.mavtcp):
        return TcpTransport(conn)
    return MavfileTransport(conn)


__all__ = ["Transport", "transport_for", "UdpTransport", "TcpTransport", "TcpListenTransport", "MavfileTransport"]
