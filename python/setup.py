"""setuptools' build step for pip install ./python: the package's sources, and its message
modules generated from the repository's proto/ by protoc into the built package (the CMake
build generates the same modules into BUILD/python/armlab/_proto for the source tree)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
PROTOS = ("controller.proto", "hil.proto", "camera.proto")


class BuildWithMessages(build_py):
    """build_py, then protoc --python_out into the built armlab/_proto."""

    def run(self) -> None:
        super().run()
        proto_dir = Path(os.environ.get("ARMLAB_PROTO_SOURCE", HERE.parent / "proto"))
        protoc = shutil.which(os.environ.get("PROTOC", "protoc"))
        if not all((proto_dir / p).exists() for p in PROTOS):
            raise SystemExit(f"armlab: the .proto files are not in {proto_dir} (set ARMLAB_PROTO_SOURCE)")
        if protoc is None:
            raise SystemExit("armlab: protoc is needed to build the message modules "
                             "(Debian: apt-get install protobuf-compiler; or set PROTOC)")
        out = Path(self.build_lib) / "armlab" / "_proto"
        out.mkdir(parents=True, exist_ok=True)
        subprocess.run([protoc, f"--python_out={out}", "-I", str(proto_dir),
                        *(str(proto_dir / p) for p in PROTOS)], check=True)


setup(cmdclass={"build_py": BuildWithMessages})
