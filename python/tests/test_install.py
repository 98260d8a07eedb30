"""pip install ./python builds the message modules into the installed package: it imports
with no build tree to fall back on."""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from processes import REPO


@pytest.mark.skipif(
    importlib.util.find_spec("pip") is None or importlib.util.find_spec("setuptools") is None
    or shutil.which("protoc") is None,
    reason="needs pip, setuptools and protoc",
)
def test_pip_install_holds_the_generated_messages(tmp_path: Path):
    src = tmp_path / "src"
    shutil.copytree(REPO / "python", src / "python", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(REPO / "proto", src / "proto")
    shutil.copytree(REPO / "scripts", src / "scripts", ignore=lambda d, names: [
        n for n in names if n != "realsense-stream"])
    target = tmp_path / "site"
    r = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-index",
         "--disable-pip-version-check", "--target", str(target), str(src / "python")],
        capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert (target / "armlab" / "_proto" / "controller_pb2.py").exists()
    assert (target / "armlab" / "py.typed").exists()
    env = {k: v for k, v in os.environ.items() if not k.startswith("ARMLAB_")}
    env["PYTHONPATH"] = str(target)
    probe = ("import armlab, armlab._proto as p; "
             "m = p.camera_pb2.CameraFrame(index=3); "
             "print(armlab.__file__, list(p.__path__), m.index)")
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                       cwd=tmp_path, env=env, timeout=60)
    assert r.returncode == 0, r.stderr
    where, path, index = r.stdout.split()
    assert where.startswith(str(target)) and index == "3", r.stdout
    assert str(target) in path, r.stdout
