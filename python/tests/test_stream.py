"""scripts/realsense-stream's code after the frames leave pyrealsense2 (armlab.stream), on the
twin's recorded frames: depth units, the alignment check, encoding, serving several clients
and clients that go; and the recorded frames read back bit for bit."""

from __future__ import annotations

import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from armlab import Camera, Intrinsics, StreamError, recording, stream
from armlab._proto import camera_pb2
from armlab.camera import Frame
from armlab.framing import frame as framed
from armlab.png import read_png, write_png


def test_png_round_trip(tmp_path: Path):
    rng = np.random.default_rng(3)
    rgb = rng.integers(0, 256, (37, 53, 3), dtype=np.uint8)
    depth = rng.integers(0, 65536, (37, 53), dtype=np.uint16)
    write_png(tmp_path / "c.png", rgb)
    write_png(tmp_path / "d.png", depth)
    assert np.array_equal(read_png(tmp_path / "c.png"), rgb)
    assert np.array_equal(read_png(tmp_path / "d.png"), depth)


def test_the_twins_recorded_frame_reads_back_as_it_was_streamed(recorded):
    folder, streamed = recorded
    for f in streamed:
        r = recording.read_frame(folder, f.index)
        assert r.intrinsics == f.intrinsics
        assert r.stamp_ns == pytest.approx(f.stamp_ns, abs=1000)
        assert np.array_equal(r.colour, f.colour), f"frame {f.index}: colour differs"
        assert np.array_equal(r.depth, f.depth), f"frame {f.index}: depth differs"


def test_depth_units_become_millimetres():
    raw = np.array([[0, 1, 4000, 65535]], np.uint16)
    # A D400 counts millimetres already (depth scale 0.001 m)
    assert stream.to_millimetres(raw, 0.001).tolist() == [[0, 1, 4000, 65535]]
    # An L515 counts quarter millimetres (0.00025 m): rounded, 0 stays "no data"
    assert stream.to_millimetres(raw, 0.00025).tolist() == [[0, 0, 1000, 16384]]
    # A scale that takes a depth past 65.535 m gives no data, never a wrapped near depth
    assert stream.to_millimetres(np.array([[40000]], np.uint16), 0.002).tolist() == [[0]]
    assert stream.to_millimetres(np.array([[30000]], np.uint16), 0.002).tolist() == [[60000]]
    with pytest.raises(StreamError, match="depth scale 0"):
        stream.to_millimetres(raw, 0.0)
    with pytest.raises(StreamError, match="uint16"):
        stream.to_millimetres(raw.astype(np.float32), 0.001)


K = Intrinsics(64, 48, 60.0, 60.0, 32.0, 24.0)


def test_alignment_is_checked_naming_the_sizes():
    colour = np.zeros((48, 64, 3), np.uint8)
    stream.check_alignment(colour, np.zeros((48, 64), np.uint16), K)
    with pytest.raises(StreamError, match=r"depth 80 x 60 is not aligned to colour 64 x 48"):
        stream.check_alignment(colour, np.zeros((60, 80), np.uint16), K)
    with pytest.raises(StreamError, match=r"intrinsics of 640 x 480 for images of 64 x 48"):
        stream.check_alignment(colour, np.zeros((48, 64), np.uint16),
                               Intrinsics(640, 480, 600, 600, 320, 240))
    with pytest.raises(StreamError, match="height x width x 3"):
        stream.check_alignment(np.zeros((48, 64), np.uint8), np.zeros((48, 64), np.uint16), K)
    with pytest.raises(StreamError, match="fx 0"):
        stream.check_alignment(colour, np.zeros((48, 64), np.uint16),
                               Intrinsics(64, 48, 0.0, 60.0, 32.0, 24.0))


def decode(data: bytes) -> Frame:
    """One framed CameraFrame as the stream's client reads it."""
    n, shift, used = 0, 0, 0
    for used, b in enumerate(data, 1):
        n |= (b & 0x7F) << shift
        shift += 7
        if not b & 0x80:
            break
    assert n == len(data) - used, (n, len(data), used)
    m = camera_pb2.CameraFrame()
    m.ParseFromString(data[used:])
    return Frame.from_message(m)


def test_a_recorded_frame_encodes_as_the_twin_serves_it(recorded):
    folder, streamed = recorded
    f = recording.read_frame(folder, streamed[0].index)
    s = stream.prepare(f.index, f.stamp_ns, f.intrinsics, f.colour, f.depth, 0.001)
    back = decode(stream.encode(s))
    assert back.index == f.index and back.stamp_ns == f.stamp_ns
    assert back.intrinsics == f.intrinsics
    assert np.array_equal(back.colour, streamed[0].colour)
    assert np.array_equal(back.depth, streamed[0].depth)
    # Depth goes little-endian: the first pixel's low byte first
    m = camera_pb2.CameraFrame()
    m.ParseFromString(_payload(stream.encode(s)))
    d0 = int(f.depth[0, 0])
    assert m.depth_mm[:2] == bytes([d0 & 0xFF, d0 >> 8])
    only = decode(stream.encode(s, colour=True, depth=False))
    assert only.depth is None and only.colour is not None


def _payload(data: bytes) -> bytes:
    used = next(i for i, b in enumerate(data) if not b & 0x80) + 1
    return data[used:]


def small_frames(n: int) -> list[stream.StreamFrame]:
    rng = np.random.default_rng(1)
    return [
        stream.prepare(i, i * 33_000_000, K, rng.integers(0, 256, (48, 64, 3), dtype=np.uint8),
                       rng.integers(0, 4000, (48, 64), dtype=np.uint16), 0.001)
        for i in range(n)
    ]


def wait_until(predicate, timeout: float = 3.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return predicate()


def test_several_clients_are_served_and_one_that_goes_does_not_disturb_them():
    frames = small_frames(400)
    with stream.CameraStreamServer() as server:
        a = Camera(port=server.port)
        b = Camera(port=server.port, depth=False)
        gone = socket.create_connection(("127.0.0.1", server.port))
        gone.sendall(framed(camera_pb2.CameraSubscribe(colour=True, depth=True).SerializeToString()))
        stranger = socket.create_connection(("127.0.0.1", server.port))
        stranger.sendall(framed(b"\xff\xff\xff not a CameraSubscribe"))
        assert wait_until(lambda: server.subscribers() == 3), server.subscribers()
        stop = threading.Event()
        feeder = threading.Thread(target=stream.serve_frames, args=(server, frames, 0.01, stop))
        feeder.start()
        try:
            fa, fb = a.next(), b.next()
            assert fa.depth is not None and fb.depth is None
            # The client that reads one frame and hangs up is dropped, the others go on
            assert gone.recv(16)
            gone.close()
            assert wait_until(lambda: server.subscribers() == 2), server.subscribers()
            later_a = [a.next() for _ in range(5)]
            later_b = [b.next() for _ in range(5)]
            assert [f.index for f in later_a] == sorted({f.index for f in later_a})
            assert later_a[-1].index > fa.index and later_b[-1].index > fb.index
            sent = frames[later_a[-1].index]
            assert np.array_equal(later_a[-1].colour, sent.colour_bgr)
            assert np.array_equal(later_a[-1].depth, sent.depth_mm)
            assert later_a[-1].intrinsics == K
            # The stranger was closed: its socket reads end-of-stream
            stranger.settimeout(2)
            assert stranger.recv(16) == b""
        finally:
            stop.set()
            feeder.join()
            a.close()
            b.close()
            stranger.close()


def test_a_client_that_does_not_read_skips_frames_and_never_stalls_the_server():
    big = Intrinsics(1280, 720, 904.571, 905.295, 635.981, 353.06)
    colour = np.zeros((720, 1280, 3), np.uint8)
    depth = np.full((720, 1280), 1000, np.uint16)
    with stream.CameraStreamServer() as server:
        slow = socket.create_connection(("127.0.0.1", server.port))
        slow.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        slow.sendall(framed(camera_pb2.CameraSubscribe(colour=True, depth=True).SerializeToString()))
        assert wait_until(lambda: server.subscribers() == 1)
        t0 = time.monotonic()
        took = [server.publish(stream.prepare(i, i, big, colour, depth, 0.001)) for i in range(50)]
        elapsed = time.monotonic() - t0
        # 50 frames of 4.6 MB handed over in well under a second: none waited for the client
        assert elapsed < 1.0, f"{elapsed:.2f} s to publish 50 frames"
        assert took[0] == 1 and sum(took) < 10, took
        slow.close()
        assert wait_until(lambda: server.subscribers() == 0, 5), server.subscribers()
        print(f"published 50 frames in {elapsed * 1e3:.1f} ms, {sum(took)} taken")
