"""Detect the blocks in one camera frame and pick the one nearest the arm.

Usage: python3 pick_nearest.py CAMERA CONTROLLER   (HOST:PORT each, as scripts/station prints
them). The block detector is armlab-host's (C++): the frame taken here is written as a
recorded folder and detected there; the pick's IK and motion are armlab-host's too.
"""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

from armlab import Camera, Controller, parse_address
from armlab.recording import write_frame

camera, controller = sys.argv[1], sys.argv[2]
work = tempfile.mkdtemp()


def host(*args: str) -> dict:
    """armlab-host's JSON answer (ARMLAB_HOST: the program, default armlab-host on PATH)."""
    command = [os.environ.get("ARMLAB_HOST", "armlab-host"), "--json", *args]
    out = subprocess.run(command, check=True, stdout=subprocess.PIPE, text=True).stdout
    return json.loads(out[out.index("{"):])


with Camera.connect(camera) as cam, Controller(*parse_address(controller), command=False) as arm:
    frame = cam.next()  # colour (720 x 1280 x 3, B G R) and depth [mm] as numpy arrays
    state = arm.next_state()  # the arm's angles as the frame was taken: detect masks the arm
write_frame(work, frame, joints=state.position[:5], gripper=state["gripper"])
host("calibrate", "--folder", work, "--out", f"{work}/cal.yaml")  # the camera's pose, from the tags
found = host("detect", "--folder", work, "--calibration", f"{work}/cal.yaml")
cubes = [b for b in found["blocks"] if not b["distractor"]]
nearest = min(cubes, key=lambda b: np.hypot(b["x"], b["y"]))  # the arm's base: the world origin
print(f"nearest: {nearest['colour']} {nearest['size']} at x {nearest['x']:.3f}, y {nearest['y']:.3f} m")
top_mm = [f"{v * 1e3:.1f}" for v in (nearest["x"], nearest["y"], nearest["z"])]
host("--controller", controller, "pick", *top_mm, "--yaw", f"{np.degrees(nearest['yaw']):.1f}",
     "--size", f"{nearest['edge_mm']:.0f}")
