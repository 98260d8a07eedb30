"""The README's Python example (python/examples/pick_nearest.py) against the cell
scripts/station runs: armlab-hil paced with its camera and a seeded pick-n-sort board, and
armlab-controller; the twin's truth says it picked the cube nearest the arm."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np

from armlab import Twin
from processes import REPO, program


def test_the_example_picks_the_block_nearest_the_arm(start_hil, start_controller):
    hil = start_hil("--pace", "--camera", "127.0.0.1:0", "--fps", "15", "--contest", "pick-n-sort",
                    "--level", "2", "--seed", "1")
    ctl = start_controller(hil)
    with Twin(port=hil.control_port) as twin:
        before = twin.world()
        env = dict(os.environ, ARMLAB_HOST=program("host/armlab-host"),
                   PYTHONPATH=os.pathsep.join([str(REPO / "python"), os.environ.get("PYTHONPATH", "")]))
        r = subprocess.run(
            [sys.executable, str(REPO / "python" / "examples" / "pick_nearest.py"), hil.camera,
             ctl.address], capture_output=True, text=True, timeout=180, env=env,
        )
        assert r.returncode == 0, f"exit {r.returncode}\n{r.stdout}\n{r.stderr}"
        after = twin.world()
    cubes = [b for b in before.blocks if b.shape == "cube" and not b.off_board]
    nearest = min(cubes, key=lambda b: np.hypot(b.x, b.y))
    assert after.held == nearest.id, (
        f"held {after.held}, nearest cube {nearest.id} at ({nearest.x:.3f}, {nearest.y:.3f}) m; "
        f"output:\n{r.stdout}"
    )
    print(r.stdout.strip())
