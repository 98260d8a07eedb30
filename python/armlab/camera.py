"""A client of the camera stream (proto/camera.proto) that armlab-hil's twin and
scripts/realsense-stream serve: frames as numpy arrays with their intrinsics and timestamps.

Contract: one TCP session; the constructor subscribes, and ``next()`` returns the next frame
(a camera on request, in lockstep, renders one per subscription: next() asks again after the
first). A streaming camera skips frames a slow client cannot take; next() gives the next one
to arrive, not a queued old one.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from google.protobuf.message import DecodeError

from ._proto import camera_pb2 as pb
from .errors import ProtocolError
from .framing import FramedSocket, parse_address

MAX_IMAGE_SIDE = 16384  # [px] common's camera::kMaxImageSide
_MAX_FRAME = 64 << 20  # [bytes] a 1280 x 720 frame is 4.6 MB


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics [px] of the colour image; depth is aligned to it."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    distortion: tuple[float, ...] = ()  # k1 k2 p1 p2 k3 (OpenCV's order); empty = none

    @property
    def matrix(self) -> np.ndarray:
        """The 3 x 3 camera matrix K."""
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])

    def project(self, point: np.ndarray) -> np.ndarray:
        """Pixel (u, v) of a point [m] in the camera frame (no distortion)."""
        x, y, z = point
        return np.array([self.fx * x / z + self.cx, self.fy * y / z + self.cy])

    def deproject(self, u: float, v: float, depth: float) -> np.ndarray:
        """The camera-frame point [m] at pixel (u, v) and depth [m] along the optical axis."""
        return np.array([(u - self.cx) / self.fx * depth, (v - self.cy) / self.fy * depth, depth])

    @staticmethod
    def from_message(k: Any) -> Intrinsics:
        return Intrinsics(k.width, k.height, k.fx, k.fy, k.cx, k.cy, tuple(k.distortion))


@dataclass(frozen=True)
class Frame:
    """One RGB-D frame: colour (height x width x 3 uint8, B G R) and depth (height x width
    uint16 [mm], 0 = no data), either None when not subscribed."""

    index: int
    stamp_ns: int  # [ns] the camera's clock (the twin's: emulator time) at the exposure
    intrinsics: Intrinsics
    colour: np.ndarray | None
    depth: np.ndarray | None
    depth_scale: float  # [m] per depth unit (0.001)

    @property
    def depth_m(self) -> np.ndarray:
        """Depth [m] as float, NaN where there is no data."""
        if self.depth is None:
            raise ValueError("frame has no depth (subscribed without it)")
        d = self.depth.astype(np.float64) * self.depth_scale
        d[self.depth == 0] = np.nan
        return d

    @staticmethod
    def from_message(f: Any) -> Frame:
        """The frame in ``f`` (a CameraFrame); ProtocolError when its sizes disagree."""
        k = Intrinsics.from_message(f.intrinsics)
        if not (0 < k.width <= MAX_IMAGE_SIDE and 0 < k.height <= MAX_IMAGE_SIDE):
            raise ProtocolError(f"camera frame {f.index}: size {k.width} x {k.height}")
        n = k.width * k.height
        colour = depth = None
        if f.colour_bgr:
            if len(f.colour_bgr) != 3 * n:
                raise ProtocolError(
                    f"camera frame {f.index}: {len(f.colour_bgr)} colour bytes for "
                    f"{k.width} x {k.height} (expected {3 * n})"
                )
            colour = np.frombuffer(f.colour_bgr, np.uint8).reshape(k.height, k.width, 3)
        if f.depth_mm:
            if len(f.depth_mm) != 2 * n:
                raise ProtocolError(
                    f"camera frame {f.index}: {len(f.depth_mm)} depth bytes for "
                    f"{k.width} x {k.height} (expected {2 * n})"
                )
            depth = np.frombuffer(f.depth_mm, "<u2").reshape(k.height, k.width).astype(np.uint16)
        return Frame(f.index, f.stamp_ns, k, colour, depth, f.depth_scale or 0.001)


class Camera:
    """A subscription to a camera stream (see the module's contract).

    Args:
        host, port: the stream's address ("armlab-hil: camera HOST:PORT").
        colour, depth: which images to receive.
        timeout: [s] for the connection and for each frame.
    """

    def __init__(
        self, host: str = "127.0.0.1", port: int = 47602, *, colour: bool = True,
        depth: bool = True, timeout: float = 5.0,
    ) -> None:
        self.timeout = timeout
        self._link = FramedSocket("camera", host, port, timeout, _MAX_FRAME)
        self._subscribe = pb.CameraSubscribe(colour=colour, depth=depth)
        self._link.send(self._subscribe)
        self._delivered = 0

    @staticmethod
    def connect(address: str, **options: Any) -> Camera:
        """A Camera on ``HOST:PORT``."""
        host, port = parse_address(address)
        return Camera(host, port, **options)

    def __enter__(self) -> Camera:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._link.close()

    def next(self) -> Frame:
        """The next frame (LinkError when none arrives within the timeout)."""
        if self._delivered > 0:
            self._link.send(self._subscribe)  # a camera on request renders one per subscription
        m = pb.CameraFrame()
        try:
            m.ParseFromString(self._link.read_frame(self.timeout))
        except DecodeError as e:
            raise ProtocolError(f"{self._link.what}: a frame that does not parse") from e
        self._delivered += 1
        return Frame.from_message(m)

    def __iter__(self) -> Iterator[Frame]:
        while True:
            yield self.next()
