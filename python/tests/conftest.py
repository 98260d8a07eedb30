"""Fixtures: armlab-hil and armlab-controller as real processes (tests/processes.py), stopped
after each test, which fails if one of them did not exit cleanly."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # the package's source tree

from processes import ControllerProcess, Hil, Process  # noqa: E402

# Two cubes away from the arm (world frame, metres), as the functional tests' scenes.
TWO_BLOCKS = """blocks:
  - {id: 1, colour: red, size: 0.025, x: 0.15, y: 0.20, yaw: 0.3}
  - {id: 2, colour: blue, size: 0.038, x: -0.15, y: 0.25, yaw: 0.0}
"""


@pytest.fixture
def started() -> Iterator[list[Process]]:
    """The processes a test started, stopped in reverse order at its end."""
    processes: list[Process] = []
    yield processes
    failures = []
    for p in reversed(processes):
        code = p.stop()
        if code != 0:
            failures.append(f"{p.args[0]} exited with {code}; output:\n{p.output()}")
    if failures:
        pytest.fail("\n".join(failures))


@pytest.fixture
def start_hil(tmp_path: Path, started: list[Process]) -> Callable[..., Hil]:
    def start(*extra: str) -> Hil:
        h = Hil(tmp_path, list(extra))
        started.append(h.process)
        return h

    return start


@pytest.fixture
def start_controller(started: list[Process]) -> Callable[..., ControllerProcess]:
    def start(hil: Hil, *extra: str) -> ControllerProcess:
        c = ControllerProcess(hil, list(extra))
        started.append(c.process)
        return c

    return start


@pytest.fixture
def scene_file(tmp_path: Path) -> Path:
    p = tmp_path / "scene.yaml"
    p.write_text(TWO_BLOCKS)
    return p


# Three cubes away from the arm (the demo's scene) for the recorded frames.
DEMO_SCENE = Path(__file__).resolve().parents[2] / "config" / "scenes" / "demo.yaml"


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory):
    """A folder the twin recorded (every frame, 4 fps, the demo's scene) and two of its frames
    as the camera stream gave them."""
    from armlab import Camera

    work = tmp_path_factory.mktemp("recorded")
    folder = work / "frames"
    hil = Hil(work, ["--scene", str(DEMO_SCENE), "--camera", "127.0.0.1:0", "--fps", "4",
                     "--record", str(folder), "--record-every", "1"])
    try:
        with Camera.connect(hil.camera) as camera:
            streamed = [camera.next(), camera.next()]
    finally:
        code = hil.process.stop()  # stopping finishes the last frame's files
    assert code == 0, hil.process.output()
    return folder, streamed
