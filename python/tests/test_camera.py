"""armlab.Camera against armlab-hil's twin camera (a real process): frames as arrays whose
depth agrees with the twin's truth."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest

from armlab import Camera, Twin
from armlab.recording import frame_indices


def median_depth_around(depth: np.ndarray, u: float, v: float, r: int = 2) -> float:
    patch = depth[round(v) - r : round(v) + r + 1, round(u) - r : round(u) + r + 1]
    valid = patch[patch > 0]
    assert valid.size > (2 * r + 1) ** 2 // 2, f"{valid.size} depths at ({u:.1f}, {v:.1f})"
    return float(np.median(valid))


def world_from_camera(record: Path) -> np.ndarray:
    """The camera's mount, from the twin's recorded truth."""
    for _ in range(100):
        indices = frame_indices(record) if record.exists() else []
        if indices:
            break
        time.sleep(0.05)
    truth = json.loads((record / f"frame_{indices[0]:06d}.json").read_text())
    return np.array(truth["world_from_camera"]).reshape(4, 4)


def test_a_frames_depth_at_a_block_matches_the_twins_block_height(start_hil, scene_file, tmp_path):
    record = tmp_path / "record"
    hil = start_hil("--scene", str(scene_file), "--camera", "127.0.0.1:0", "--fps", "4",
                    "--record", str(record), "--record-every", "100000")
    with Camera.connect(hil.camera) as camera, Twin(port=hil.control_port) as twin:
        first = camera.next()
        frame = camera.next()
        # The frame: aligned colour and depth with the camera's intrinsics, numbered and stamped
        k = frame.intrinsics
        assert frame.colour is not None and frame.colour.shape == (k.height, k.width, 3)
        assert frame.depth is not None and frame.depth.shape == (k.height, k.width)
        assert frame.colour.dtype == np.uint8 and frame.depth.dtype == np.uint16
        assert (k.width, k.height) == (1280, 720) and k.fx == pytest.approx(904.571, abs=1e-3)
        assert frame.index > first.index and frame.stamp_ns > first.stamp_ns
        assert frame.depth_scale == 0.001
        pose = world_from_camera(record)
        camera_from_world = np.linalg.inv(pose)
        board_z = []
        for block in twin.world().blocks:
            # The depth at the block's top-face centre, back-projected to the world
            top = camera_from_world @ np.append(block.top, 1.0)
            u, v = k.project(top[:3])
            d = median_depth_around(frame.depth, u, v) * frame.depth_scale
            seen = pose @ np.append(k.deproject(u, v, d), 1.0)
            # is the block's height above the board, within the sensor's noise
            assert seen[2] == pytest.approx(block.size, abs=0.003), (
                f"block {block.id}: depth {d * 1e3:.1f} mm at ({u:.1f}, {v:.1f}) puts its top "
                f"{seen[2] * 1e3:.1f} mm above the board, the twin has {block.size * 1e3:.1f} mm"
            )
            # and the board beside it is at 0
            side = camera_from_world @ np.append(block.centre + [0.05, 0, -block.centre[2]], 1.0)
            us, vs = k.project(side[:3])
            ds = median_depth_around(frame.depth, us, vs) * frame.depth_scale
            board_z.append((pose @ np.append(k.deproject(us, vs, ds), 1.0))[2])
            print(f"block {block.id}: top at {seen[2] * 1e3:.2f} mm, twin {block.size * 1e3:.1f} mm")
        assert np.abs(board_z).max() < 0.003, board_z


def test_a_colour_only_subscription_gets_no_depth(start_hil):
    hil = start_hil("--camera", "127.0.0.1:0", "--fps", "4")
    with Camera.connect(hil.camera, depth=False) as camera:
        f = camera.next()
        assert f.colour is not None and f.depth is None
        with pytest.raises(ValueError):
            _ = f.depth_m
        # Each colour pixel is B G R: the board's paint is not grey everywhere
        assert f.colour.reshape(-1, 3).std(axis=0).max() > 5
