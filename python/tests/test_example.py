"""The README's Python example (python/examples/pick_nearest.py) against the cell
scripts/station runs: armlab-hil paced with its camera and a seeded pick-n-sort board, and
armlab-controller; the twin's truth says it picked the cube nearest the arm."""

from __future__ import annotations

import os
import re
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
    # A block is held (the pick worked, by the twin's truth), the one the example chose
    assert after.held >= 0, f"nothing held; output:\n{r.stdout}"
    held = before.block(after.held)
    chosen = re.search(r"at x (-?[0-9.]+), y (-?[0-9.]+) m", r.stdout)
    assert chosen, r.stdout
    x, y = float(chosen.group(1)), float(chosen.group(2))
    assert np.hypot(held.x - x, held.y - y) < 0.005, (held, r.stdout)
    # and no cube the camera sees is nearer the arm: a nearer one lies under the resting arm
    # (the sleep pose's gripper hangs over y 0.12..0.16 m), masked out of the frame
    reach = np.hypot(held.x, held.y)
    nearer = [b for b in before.blocks
              if b.shape == "cube" and b.id != held.id and np.hypot(b.x, b.y) < reach]
    assert all(np.hypot(b.x, b.y) < 0.145 for b in nearer), (reach, nearer)
    print(r.stdout.strip(), f"; held block {held.id}, {len(nearer)} nearer under the arm")
