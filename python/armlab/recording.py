"""Recorded frames as armlab-hil --record writes them (common/include/armlab/common/recording.hpp) and armlab-host
--folder reads them: frame_NNNNNN_colour.png (8-bit, stored RGB), frame_NNNNNN_depth.png
(16-bit grey [mm]) and frame_NNNNNN.json (index, stamp_s, intrinsics, and the twin's truth)."""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .camera import Frame, Intrinsics
from .png import read_png, write_png


def frame_basename(index: int) -> str:
    return f"frame_{index:06d}"


def frame_indices(folder: str | Path) -> list[int]:
    """The indices of the frames in ``folder`` (those with a JSON file), in order."""
    found = (re.fullmatch(r"frame_(\d{6,})\.json", p.name) for p in Path(folder).iterdir())
    return sorted(int(m.group(1)) for m in found if m)


def read_truth(folder: str | Path, index: int) -> dict[str, Any]:
    """Frame ``index``'s JSON (the twin's truth beside it, when it recorded one)."""
    return json.loads((Path(folder) / f"{frame_basename(index)}.json").read_text())


def read_frame(folder: str | Path, index: int) -> Frame:
    """Frame ``index`` of a recorded folder, as the camera stream would give it."""
    base = Path(folder) / frame_basename(index)
    meta = read_truth(folder, index)
    k = meta["intrinsics"]
    distortion = tuple(float(d) for d in k.get("distortion", ()))
    intrinsics = Intrinsics(
        int(k["width"]), int(k["height"]), float(k["fx"]), float(k["fy"]), float(k["cx"]),
        float(k["cy"]), distortion if any(distortion) else (),  # zeros: none, as the stream says
    )
    rgb = read_png(f"{base}_colour.png")
    depth = read_png(f"{base}_depth.png")
    if rgb.ndim != 3 or rgb.shape[2] != 3 or depth.ndim != 2:
        raise ValueError(f"{base}: colour {rgb.shape} or depth {depth.shape} is not RGB and grey")
    return Frame(
        index=int(meta.get("index", index)),
        stamp_ns=round(float(meta.get("stamp_s", 0.0)) * 1e9),
        intrinsics=intrinsics,
        colour=rgb[:, :, ::-1].copy(),  # B G R, as the stream carries it
        depth=depth,
        depth_scale=float(meta.get("depth_scale_m", 0.001)),
    )


def write_frame(
    folder: str | Path, frame: Frame, joints: Sequence[float] | None = None,
    gripper: float | None = None,
) -> Path:
    """Writes ``frame`` to ``folder`` in the recorder's layout, so that ``armlab-host detect
    --folder FOLDER --frame INDEX`` reads it. ``joints`` (the five arm angles [rad]) and
    ``gripper`` [rad], read when the frame was taken, let detect mask the arm out; no truth
    is written (what a camera gives)."""
    if frame.colour is None or frame.depth is None:
        raise ValueError(f"frame {frame.index}: needs both colour and depth to be written")
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    base = out / frame_basename(frame.index)
    write_png(f"{base}_colour.png", frame.colour[:, :, ::-1].copy())
    write_png(f"{base}_depth.png", frame.depth)
    k = frame.intrinsics
    intrinsics: dict[str, Any] = {"width": k.width, "height": k.height, "fx": k.fx, "fy": k.fy,
                                  "cx": k.cx, "cy": k.cy}
    if k.distortion:
        intrinsics["distortion"] = list(k.distortion)
    meta: dict[str, Any] = {"index": frame.index, "stamp_s": frame.stamp_ns * 1e-9,
                            "intrinsics": intrinsics, "depth_scale_m": frame.depth_scale}
    if joints is not None:
        meta["joints"] = [float(q) for q in joints]
    if gripper is not None:
        meta["gripper"] = float(gripper)
    (out / f"{frame_basename(frame.index)}.json").write_text(json.dumps(meta, indent=1) + "\n")
    return out
