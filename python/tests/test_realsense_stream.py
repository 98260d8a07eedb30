"""scripts/realsense-stream as a program: --help without pyrealsense2, and a recorded folder's
frame served to armlab-host detect --camera, which finds what detect --folder finds."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

from armlab import Camera
from armlab.recording import frame_indices, read_frame
from processes import REPO, Process, program

SCRIPT = str(REPO / "scripts" / "realsense-stream")


def json_output(p: Process) -> dict:
    out = p.output()
    return json.loads(out[out.index("{"):])


def run_host(*args: str) -> dict:
    p = Process([program("host/armlab-host"), "--json", *args])
    code = p.wait_exit(60)
    assert code == 0, f"armlab-host {' '.join(args)}: exit {code}\n{p.output()}"
    return json_output(p)


@pytest.mark.skipif(importlib.util.find_spec("pyrealsense2") is not None,
                    reason="pyrealsense2 is installed here")
def test_help_runs_without_pyrealsense2_and_says_how_to_install_it():
    r = subprocess.run([sys.executable, SCRIPT, "--help"], capture_output=True, text=True,
                       timeout=30)
    assert r.returncode == 0, r.stderr
    assert "pyrealsense2: NOT installed" in r.stdout, r.stdout
    assert "pip install --user pyrealsense2" in r.stdout, r.stdout
    # and opening a camera without it says the same, and fails
    r = subprocess.run([sys.executable, SCRIPT, "--listen", "127.0.0.1:0"], capture_output=True,
                       text=True, timeout=30)
    assert r.returncode != 0 and "pyrealsense2" in r.stderr, (r.returncode, r.stderr)


def test_a_served_recorded_frame_gives_the_detections_of_the_folder(recorded, tmp_path: Path):
    folder, _ = recorded
    k = frame_indices(folder)[1]
    cal = tmp_path / "calibration.yaml"
    run_host("calibrate", "--folder", str(folder), "--out", str(cal))
    served = Process([sys.executable, SCRIPT, "--folder", str(folder), "--frame", str(k),
                      "--listen", "127.0.0.1:0", "--fps", "10"])
    try:
        address = served.wait_for_line("realsense-stream: camera ", 60).strip()
        # The Python client reads the served frame as recorded
        with Camera.connect(address) as camera:
            f = camera.next()
        expected = read_frame(folder, k)
        assert f.index == k and (f.colour == expected.colour).all()
        assert (f.depth == expected.depth).all()
        live = run_host("detect", "--camera", address, "--calibration", str(cal))
    finally:
        assert served.stop() == 0, served.output()
    same = run_host("detect", "--folder", str(folder), "--frame", str(k), "--calibration", str(cal))
    assert live["frame"] == same["frame"] == k
    assert len(live["blocks"]) == 3, live["blocks"]  # the demo scene's three cubes
    assert live["blocks"] == same["blocks"], (
        f"served:\n{json.dumps(live['blocks'])}\nfolder:\n{json.dumps(same['blocks'])}"
    )
    print(f"frame {k}: {len(live['blocks'])} blocks, the same from the stream and the folder")
