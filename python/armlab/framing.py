"""Length-delimited protobuf messages on a TCP stream (common/include/armlab/common/framing.hpp):
a base-128 varint length, then the serialized message."""

from __future__ import annotations

import socket
from typing import Protocol

from .errors import LinkError, ProtocolError


class _Message(Protocol):
    def SerializeToString(self) -> bytes: ...  # noqa: N802 (protobuf's name)


def varint(n: int) -> bytes:
    """``n`` (>= 0) as a protobuf base-128 varint."""
    out = bytearray()
    while True:
        low = n & 0x7F
        n >>= 7
        if n:
            out.append(low | 0x80)
        else:
            out.append(low)
            return bytes(out)


def frame(payload: bytes) -> bytes:
    """``payload`` with its varint length in front."""
    return varint(len(payload)) + payload


def parse_address(
    address: str, default_host: str = "127.0.0.1", allow_any_port: bool = False
) -> tuple[str, int]:
    """``HOST:PORT`` (or ``:PORT``) as (host, port); port 0 (any free one, for a server) only
    with ``allow_any_port``. Raises ValueError naming the address."""
    host, sep, port = address.rpartition(":")
    low = 0 if allow_any_port else 1
    if not sep or not port.isdigit() or not low <= int(port) < 65536:
        raise ValueError(f"address '{address}': expected HOST:PORT with a port {low}..65535")
    return (host or default_host), int(port)


class FramedSocket:
    """A blocking TCP connection carrying length-delimited frames.

    ``read_frame`` waits at most ``timeout`` seconds for a whole frame; a frame announced
    longer than ``max_frame`` bytes breaks the stream (ProtocolError).
    """

    def __init__(self, what: str, host: str, port: int, timeout: float, max_frame: int) -> None:
        self.what = f"{what} at {host}:{port}"
        self.max_frame = max_frame
        try:
            self._sock = socket.create_connection((host, port), timeout=timeout)
        except OSError as e:
            raise LinkError(f"{self.what}: cannot connect ({e})") from e
        self._sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._buf = bytearray()

    @classmethod
    def adopt(cls, what: str, sock: socket.socket, peer: object, max_frame: int) -> FramedSocket:
        """A FramedSocket over an accepted connection."""
        self = cls.__new__(cls)
        self.what = f"{what} {peer}"
        self.max_frame = max_frame
        self._sock = sock
        self._buf = bytearray()
        return self

    def send(self, message: _Message) -> None:
        """Sends one message, framed."""
        self.send_bytes(frame(message.SerializeToString()))

    def send_bytes(self, data: bytes) -> None:
        try:
            self._sock.sendall(data)
        except OSError as e:
            raise LinkError(f"{self.what}: send failed ({e})") from e

    def _header(self) -> tuple[int, int] | None:
        """(payload length, header bytes) of the buffered frame, or None if incomplete."""
        n = 0
        for i, b in enumerate(self._buf[:10]):
            n |= (b & 0x7F) << (7 * i)
            if not b & 0x80:
                return n, i + 1
        if len(self._buf) >= 10:
            raise ProtocolError(f"{self.what}: a frame length longer than 10 bytes")
        return None

    def read_frame(self, timeout: float | None) -> bytes:
        """The next frame's payload. Raises LinkError on timeout (``None``: wait forever) or
        when the peer closes, ProtocolError on a frame over the limit."""
        self._sock.settimeout(timeout)
        while True:
            h = self._header()
            if h is not None:
                length, used = h
                if length > self.max_frame:
                    raise ProtocolError(
                        f"{self.what}: a frame of {length} bytes, over the limit of "
                        f"{self.max_frame}"
                    )
                if len(self._buf) >= used + length:
                    payload = bytes(self._buf[used : used + length])
                    del self._buf[: used + length]
                    return payload
            try:
                chunk = self._sock.recv(max(1 << 16, min(length_hint(h), 1 << 24)))
            except socket.timeout as e:
                raise LinkError(f"{self.what}: nothing within {timeout} s") from e
            except OSError as e:
                raise LinkError(f"{self.what}: read failed ({e})") from e
            if not chunk:
                raise LinkError(f"{self.what}: connection closed")
            self._buf += chunk

    def shutdown(self) -> None:
        """Wakes a reader blocked in read_frame (it raises LinkError)."""
        try:
            self._sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass

    def close(self) -> None:
        self.shutdown()
        self._sock.close()


def length_hint(h: tuple[int, int] | None) -> int:
    """How much to ask recv for: the rest of a frame whose length is known."""
    return 0 if h is None else h[0] + h[1]
