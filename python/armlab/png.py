"""PNG reading and writing with zlib and numpy alone, for the recorded frames' two kinds:
8-bit colour (RGB, colour type 2) and 16-bit grey (depth, colour type 0). Not interlaced.
(No imaging library: the package depends on python3-numpy and python3-protobuf only.)"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_CHANNELS = {0: 1, 2: 3, 4: 2, 6: 4}  # colour type: samples per pixel


def _chunks(data: bytes, where: str) -> list[tuple[bytes, bytes]]:
    if data[:8] != _SIGNATURE:
        raise ValueError(f"{where}: not a PNG file")
    out, at = [], 8
    while at + 8 <= len(data):
        (length,) = struct.unpack(">I", data[at : at + 4])
        kind = data[at + 4 : at + 8]
        out.append((kind, data[at + 8 : at + 8 + length]))
        at += 12 + length
        if kind == b"IEND":
            break
    return out


def _paeth_or_average(kind: int, cur: bytearray, prev: bytes, bpp: int) -> None:
    """Filters 3 and 4 in place: each byte depends on the one decoded to its left."""
    for i in range(len(cur)):
        a = cur[i - bpp] if i >= bpp else 0
        b = prev[i]
        if kind == 3:
            cur[i] = (cur[i] + ((a + b) >> 1)) & 0xFF
            continue
        c = prev[i - bpp] if i >= bpp else 0
        p = a + b - c
        pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
        pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
        cur[i] = (cur[i] + pred) & 0xFF


def _unfilter(raw: bytes, height: int, stride: int, bpp: int, where: str) -> np.ndarray:
    if len(raw) < height * (stride + 1):
        raise ValueError(f"{where}: image data too short")
    rows = np.frombuffer(raw, np.uint8, height * (stride + 1)).reshape(height, stride + 1)
    out = np.zeros((height, stride), np.uint8)
    prev = np.zeros(stride, np.uint8)
    for y in range(height):
        kind, cur = int(rows[y, 0]), rows[y, 1:]
        if kind == 0:
            row = cur.copy()
        elif kind == 1:
            row = np.cumsum(cur.reshape(-1, bpp), axis=0, dtype=np.uint8).reshape(-1)
        elif kind == 2:
            row = cur + prev
        elif kind in (3, 4):
            buf = bytearray(cur.tobytes())
            _paeth_or_average(kind, buf, prev.tobytes(), bpp)
            row = np.frombuffer(bytes(buf), np.uint8)
        else:
            raise ValueError(f"{where}: row {y} has filter type {kind}")
        out[y] = row
        prev = out[y]
    return out


def read_png(path: str | Path) -> np.ndarray:
    """The image in ``path``: height x width (grey) or height x width x channels, uint8 or
    uint16 (native byte order)."""
    where = str(path)
    chunks = _chunks(Path(path).read_bytes(), where)
    if not chunks or chunks[0][0] != b"IHDR":
        raise ValueError(f"{where}: no IHDR chunk first")
    width, height, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", chunks[0][1])
    if ctype not in _CHANNELS or depth not in (8, 16) or interlace != 0:
        raise ValueError(
            f"{where}: colour type {ctype}, bit depth {depth}, interlace {interlace}: only 8- or "
            "16-bit grey, grey-alpha, RGB and RGBA without interlacing are read"
        )
    channels = _CHANNELS[ctype]
    bpp = channels * depth // 8
    raw = zlib.decompress(b"".join(d for k, d in chunks if k == b"IDAT"))
    pixels = _unfilter(raw, height, width * bpp, bpp, where)
    if depth == 16:
        pixels = pixels.view(">u2").astype(np.uint16)
    shape = (height, width) if channels == 1 else (height, width, channels)
    return pixels.reshape(shape)


def _chunk(kind: bytes, data: bytes) -> bytes:
    crc = zlib.crc32(kind + data) & 0xFFFFFFFF
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)


def write_png(path: str | Path, image: np.ndarray, level: int = 1) -> None:
    """Writes ``image`` (height x width uint8 or uint16 grey, or height x width x 3 uint8 RGB)
    losslessly, every row unfiltered."""
    if image.ndim == 3 and image.shape[2] == 3 and image.dtype == np.uint8:
        ctype, depth, data = 2, 8, image
    elif image.ndim == 2 and image.dtype in (np.uint8, np.uint16):
        ctype, depth = 0, image.dtype.itemsize * 8
        data = image.astype(">u2") if depth == 16 else image
    else:
        raise ValueError(f"write_png: an image of shape {image.shape} and {image.dtype}")
    height, width = image.shape[:2]
    rows = np.ascontiguousarray(data).view(np.uint8).reshape(height, -1)
    raw = np.concatenate([np.zeros((height, 1), np.uint8), rows], axis=1).tobytes()
    header = struct.pack(">IIBBBBB", width, height, depth, ctype, 0, 0, 0)
    Path(path).write_bytes(
        _SIGNATURE + _chunk(b"IHDR", header) + _chunk(b"IDAT", zlib.compress(raw, level))
        + _chunk(b"IEND", b"")
    )
