"""The armlab messages, generated from the repository's proto/ by ``protoc --python_out``.

Installed (the Debian package, pip), the generated modules sit in this folder. In a source
tree they are in the CMake build tree, ``<build>/python/armlab/_proto`` (the target
``armlab_python``); this package then takes them from ``$ARMLAB_PROTO_DIR``, else from
``$ARMLAB_BUILD/python/armlab/_proto``, else from ``<repo>/build/python/armlab/_proto``.
"""

from __future__ import annotations

import os
from pathlib import Path

_NAMES = ("controller_pb2", "hil_pb2", "camera_pb2")


def _generated_dir() -> str | None:
    here = Path(__file__).resolve().parent
    if (here / "controller_pb2.py").exists():
        return None  # installed: the modules are here
    candidates: list[Path] = []
    if os.environ.get("ARMLAB_PROTO_DIR"):
        candidates.append(Path(os.environ["ARMLAB_PROTO_DIR"]))
    if os.environ.get("ARMLAB_BUILD"):
        candidates.append(Path(os.environ["ARMLAB_BUILD"]) / "python" / "armlab" / "_proto")
    candidates.append(here.parents[2] / "build" / "python" / "armlab" / "_proto")
    for c in candidates:
        if all((c / f"{n}.py").exists() for n in _NAMES):
            return str(c)
    raise ImportError(
        "armlab: the message modules (controller_pb2, hil_pb2, camera_pb2) are not built. "
        "Build them with CMake (cmake --build BUILD --target armlab_python) and set "
        "ARMLAB_BUILD=BUILD, or install the package (pip install ./python, or python3-armlab); "
        f"looked in: {', '.join(str(c) for c in candidates)}"
    )


_extra = _generated_dir()
if _extra is not None:
    __path__.append(_extra)  # noqa: F821 (a package's module search path)

from . import camera_pb2, controller_pb2, hil_pb2  # noqa: E402

__all__ = ["camera_pb2", "controller_pb2", "hil_pb2"]
