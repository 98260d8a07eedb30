"""Serving RGB-D frames as the camera stream (proto/camera.proto), the way armlab-hil's twin
serves them (hil/src/camera_server.cpp): what scripts/realsense-stream does once the frames
have left pyrealsense2, testable without a camera.

Contract of CameraStreamServer: it accepts any number of clients; a client sends one
CameraSubscribe (colour and/or depth; another one later changes its choice) and is then sent
every frame published after it subscribed. A client still sending the previous frame skips
the new one (frames are never queued without bound); a client that disconnects, or sends
what is not a CameraSubscribe, is dropped without disturbing the others.
"""

from __future__ import annotations

import socket
import threading
from dataclasses import dataclass
from typing import Any

import numpy as np
from google.protobuf.message import DecodeError

from ._proto import camera_pb2 as pb
from .camera import MAX_IMAGE_SIDE, Intrinsics
from .errors import LinkError, ProtocolError, StreamError
from .framing import FramedSocket, frame

_MAX_SUBSCRIBE = 1 << 16  # [bytes] a CameraSubscribe is a few bytes


@dataclass(frozen=True)
class StreamFrame:
    """A frame ready to serve: colour B G R uint8 and depth uint16 [mm], aligned."""

    index: int
    stamp_ns: int
    intrinsics: Intrinsics
    colour_bgr: np.ndarray
    depth_mm: np.ndarray


def check_alignment(colour: np.ndarray, depth: np.ndarray, intrinsics: Intrinsics) -> None:
    """Raises StreamError unless depth is aligned to colour: the same width and height, the
    colour stream's intrinsics' size, colour H x W x 3 and depth H x W."""
    if colour.ndim != 3 or colour.shape[2] != 3:
        raise StreamError(f"colour image of shape {colour.shape}: expected height x width x 3")
    if depth.ndim != 2:
        raise StreamError(f"depth image of shape {depth.shape}: expected height x width")
    if colour.shape[:2] != depth.shape:
        raise StreamError(
            f"depth {depth.shape[1]} x {depth.shape[0]} is not aligned to colour "
            f"{colour.shape[1]} x {colour.shape[0]}: align depth to the colour stream "
            "(rs.align(rs.stream.color))"
        )
    if (intrinsics.width, intrinsics.height) != (colour.shape[1], colour.shape[0]):
        raise StreamError(
            f"intrinsics of {intrinsics.width} x {intrinsics.height} for images of "
            f"{colour.shape[1]} x {colour.shape[0]}: give the colour stream's intrinsics"
        )
    if not (0 < intrinsics.width <= MAX_IMAGE_SIDE and 0 < intrinsics.height <= MAX_IMAGE_SIDE):
        raise StreamError(f"image of {intrinsics.width} x {intrinsics.height} px: too large")
    if not (intrinsics.fx > 0 and intrinsics.fy > 0):
        raise StreamError(f"focal lengths fx {intrinsics.fx}, fy {intrinsics.fy}: must be > 0")


def to_millimetres(depth: np.ndarray, depth_scale: float) -> np.ndarray:
    """Raw depth units (``depth_scale`` [m] each: 0.001 on a D400, 0.00025 on an L515) as
    uint16 millimetres, rounded; 0 (no data) stays 0 and a depth beyond 65.535 m becomes 0
    (no data) rather than a wrong near value."""
    if not depth_scale > 0:
        raise StreamError(f"depth scale {depth_scale} m: must be > 0")
    if depth.dtype != np.uint16:
        raise StreamError(f"depth of type {depth.dtype}: expected uint16 (rs.format.z16)")
    if depth_scale == 0.001:
        return depth.copy()
    mm = np.rint(depth.astype(np.float64) * (depth_scale * 1e3))
    mm[mm > 65535] = 0
    return mm.astype(np.uint16)


def encode(f: StreamFrame, colour: bool = True, depth: bool = True) -> bytes:
    """``f`` as one framed CameraFrame (depth little-endian), with only the images asked for."""
    k = f.intrinsics
    m = pb.CameraFrame(index=f.index, stamp_ns=f.stamp_ns, depth_scale=0.001)
    i = m.intrinsics
    i.width, i.height, i.fx, i.fy, i.cx, i.cy = k.width, k.height, k.fx, k.fy, k.cx, k.cy
    if any(k.distortion):
        i.distortion.extend(k.distortion)
    if colour:
        m.colour_bgr = np.ascontiguousarray(f.colour_bgr, np.uint8).tobytes()
    if depth:
        m.depth_mm = np.ascontiguousarray(f.depth_mm, "<u2").tobytes()
    return frame(m.SerializeToString())


class _Client:
    """One subscriber: its socket, its choice, and the frame waiting to go to it."""

    def __init__(self, sock: socket.socket, peer: Any) -> None:
        self.sock = sock
        self.peer = peer
        self.colour = True
        self.depth = True
        self.subscribed = False
        self.pending: StreamFrame | None = None
        self.wake = threading.Condition()
        self.closed = False
        self.sent = 0
        self.skipped = 0


class CameraStreamServer:
    """The camera stream on ``host:port`` (port 0: a free one, see ``port``); see the module's
    contract. ``publish`` hands a frame to every subscribed client."""

    def __init__(self, host: str = "127.0.0.1", port: int = 0) -> None:
        self._listener = socket.create_server((host, port))
        self.host = host
        self.port: int = self._listener.getsockname()[1]
        self._clients: list[_Client] = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._accepter = threading.Thread(target=self._accept, name="camera-accept", daemon=True)
        self._accepter.start()

    @property
    def address(self) -> str:
        return f"{self.host}:{self.port}"

    def subscribers(self) -> int:
        """Clients connected and subscribed."""
        with self._lock:
            return sum(1 for c in self._clients if c.subscribed and not c.closed)

    def _accept(self) -> None:
        while not self._stop.is_set():
            try:
                sock, peer = self._listener.accept()
            except OSError:
                return  # the listener closed
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            c = _Client(sock, peer)
            with self._lock:
                self._clients.append(c)
            threading.Thread(target=self._read, args=(c,), daemon=True).start()
            threading.Thread(target=self._write, args=(c,), daemon=True).start()

    def _read(self, c: _Client) -> None:
        """Takes the client's CameraSubscribe messages until it goes."""
        link = FramedSocket.adopt("camera client", c.sock, c.peer, _MAX_SUBSCRIBE)
        try:
            while not c.closed:
                m = pb.CameraSubscribe()
                m.ParseFromString(link.read_frame(None))
                c.colour, c.depth, c.subscribed = m.colour, m.depth, True
        except (LinkError, ProtocolError, DecodeError):
            pass  # gone, or not a camera client
        self._drop(c)

    def _write(self, c: _Client) -> None:
        """Sends the client its pending frame, each as it comes."""
        while True:
            with c.wake:
                c.wake.wait_for(lambda: c.pending is not None or c.closed)
                if c.closed:
                    return
                f, c.pending = c.pending, None
            assert f is not None
            try:
                c.sock.sendall(encode(f, c.colour, c.depth))
                c.sent += 1
            except OSError:
                self._drop(c)
                return

    def _drop(self, c: _Client) -> None:
        with c.wake:
            c.closed = True
            c.wake.notify_all()
        with self._lock:
            if c in self._clients:
                self._clients.remove(c)
        try:
            c.sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        c.sock.close()

    def publish(self, f: StreamFrame) -> int:
        """Hands ``f`` to every subscribed client; returns how many took it (the others were
        still sending an earlier frame: that one is replaced, counted as skipped)."""
        with self._lock:
            clients = [c for c in self._clients if c.subscribed]
        took = 0
        for c in clients:
            with c.wake:
                if c.closed:
                    continue
                if c.pending is not None:
                    c.skipped += 1
                else:
                    took += 1
                c.pending = f
                c.wake.notify_all()
        return took

    def close(self) -> None:
        """Stops accepting and drops every client."""
        self._stop.set()
        try:
            self._listener.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        self._listener.close()
        with self._lock:
            clients = list(self._clients)
        for c in clients:
            self._drop(c)
        self._accepter.join(timeout=2)

    def __enter__(self) -> CameraStreamServer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def prepare(
    index: int, stamp_ns: int, intrinsics: Intrinsics, colour_bgr: np.ndarray,
    depth_raw: np.ndarray, depth_scale: float,
) -> StreamFrame:
    """A camera's aligned images as a frame to serve: alignment checked, depth converted from
    the camera's units (``depth_scale`` [m]) to millimetres."""
    check_alignment(colour_bgr, depth_raw, intrinsics)
    return StreamFrame(index, stamp_ns, intrinsics, np.ascontiguousarray(colour_bgr, np.uint8),
                       to_millimetres(depth_raw, depth_scale))


def serve_frames(
    server: CameraStreamServer, frames: Any, period: float, stop: threading.Event,
) -> int:
    """Publishes each frame of the iterable ``frames``, one every ``period`` [s] at most (0: as
    they come, a live camera's own pace), until it ends or ``stop`` is set; returns how many."""
    count = 0
    for f in frames:
        if stop.is_set():
            break
        server.publish(f)
        count += 1
        if period > 0 and stop.wait(period):
            break
    return count
