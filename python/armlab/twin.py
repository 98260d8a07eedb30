"""A client of armlab-hil's control port (proto/hil.proto): the emulator's ground truth, scenes,
lighting, back-driving and fault injection.

Contract: one TCP session on loopback (``armlab-hil --control``, printed as "armlab-hil:
control HOST:PORT"); each request waits for its one response, and a refused request raises
TwinError carrying the emulator's reason. Not thread-safe: one caller at a time. Units: SI.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
from google.protobuf.message import DecodeError

from ._proto import hil_pb2 as pb
from .errors import ProtocolError, TwinError
from .framing import FramedSocket

_MAX_FRAME = 16 << 20  # [bytes] a WorldState of 64 blocks is a few KiB


def _plain(cls: Any, m: Any) -> Any:
    return cls(**{f.name: getattr(m, f.name) for f in fields(cls)})


@dataclass(frozen=True)
class ServoState:
    """One emulated servo's truth (proto ServoState: registers in the servo's own units)."""

    id: int
    name: str
    joint: str
    model: str
    torque_enabled: bool
    operating_mode: int
    present_position: int  # [pulse]
    goal_position: int  # [pulse]
    present_velocity: int  # [0.229 rpm]
    present_current: int  # [2.69 mA] XM, [0.1 %] load XL
    horn_angle: float  # [rad]
    joint_position: float  # [rad] the joint angle the servo sits on
    joint_velocity: float  # [rad/s]
    hardware_error: int
    moving: bool
    silent: bool
    baud_rate: int  # [bit/s]
    temperature: int  # [deg C]


@dataclass(frozen=True)
class BusCounters:
    instructions: int
    status_packets: int
    garbage_bytes: int
    crc_errors: int
    length_errors: int
    timeouts: int
    dropped_status: int
    corrupted_bytes: int


@dataclass(frozen=True)
class BusState:
    """The servo bus's truth: every servo, the counters, the emulator's time [s]."""

    time: float
    baud_rate: int
    paced: bool
    servos: tuple[ServoState, ...]
    counters: BusCounters

    def joint_positions(self) -> dict[str, float]:
        """Each joint's angle [rad], from the first servo that drives it."""
        out: dict[str, float] = {}
        for s in self.servos:
            out.setdefault(s.joint, s.joint_position)
        return out

    def servo(self, servo_id: int) -> ServoState:
        return next(s for s in self.servos if s.id == servo_id)


@dataclass(frozen=True)
class Block:
    """A block's truth: world frame [m], yaw [rad]; level 0 on the board, -1 held or off."""

    id: int
    shape: str  # cube, cylinder, semicircle, arch
    colour: str
    size: float  # [m]
    x: float
    y: float
    z: float  # [m] centre
    yaw: float
    rotation: np.ndarray  # world_from_body 3 x 3
    level: int
    held: bool
    off_board: bool
    support: int  # the block under it, -1 the board

    @property
    def centre(self) -> np.ndarray:
        return np.array([self.x, self.y, self.z])

    @property
    def top(self) -> np.ndarray:
        """The centre of its top face [m] (world), for a block resting upright."""
        return self.centre + self.rotation @ np.array([0.0, 0.0, self.size / 2])


@dataclass(frozen=True)
class WorldEvents:
    grasps: int
    releases: int
    misses: int
    knocks: int
    topples: int
    off_board: int


@dataclass(frozen=True)
class World:
    """The workspace twin's truth (proto WorldState)."""

    time: float  # [s] emulator time
    blocks: tuple[Block, ...]
    events: WorldEvents
    tool: np.ndarray  # world_from_tool 4 x 4
    finger_offset: float  # [m] each finger from the centre
    held: int  # the held block's id, -1 none
    scene_time: float
    last_change_time: float
    tool_min: np.ndarray  # [m] the tool point's least x, y, z since the scene was loaded
    tool_max: np.ndarray

    def block(self, block_id: int) -> Block:
        return next(b for b in self.blocks if b.id == block_id)

    @staticmethod
    def from_message(m: Any) -> World:
        blocks = []
        for b in m.blocks:
            values = {f.name: getattr(b, f.name) for f in fields(Block)}
            values["rotation"] = np.array(b.rotation).reshape(3, 3)
            blocks.append(Block(**values))
        return World(
            time=m.time,
            blocks=tuple(blocks),
            events=_plain(WorldEvents, m.events),
            tool=np.array(m.tool).reshape(4, 4) if len(m.tool) == 16 else np.eye(4),
            finger_offset=m.finger_offset,
            held=m.held,
            scene_time=m.scene_time,
            last_change_time=m.last_change_time,
            tool_min=np.array(m.tool_min),
            tool_max=np.array(m.tool_max),
        )


class Twin:
    """A session with armlab-hil's control port (see the module's contract)."""

    def __init__(self, host: str = "127.0.0.1", port: int = 47601, timeout: float = 5.0) -> None:
        self.timeout = timeout
        self._link = FramedSocket("armlab-hil control", host, port, timeout, _MAX_FRAME)
        self._sequence = itertools.count(1)

    def __enter__(self) -> Twin:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._link.close()

    def _call(self, request: Any) -> Any:
        request.sequence = next(self._sequence)
        self._link.send(request)
        reply = pb.HilResponse()
        try:
            reply.ParseFromString(self._link.read_frame(self.timeout))
        except DecodeError as e:
            raise ProtocolError(f"{self._link.what}: a reply that does not parse") from e
        if reply.sequence != request.sequence:
            raise ProtocolError(
                f"{self._link.what}: reply {reply.sequence} to request {request.sequence}"
            )
        if not reply.ok:
            raise TwinError(reply.error)
        return reply

    def _request(self, which: str, **values: Any) -> Any:
        r = pb.HilRequest()
        sub = getattr(r, which)
        sub.SetInParent()
        for k, v in values.items():
            setattr(sub, k, v)
        return self._call(r)

    def state(self) -> BusState:
        """Every servo's truth and the bus counters."""
        s = self._request("get_state").state
        return BusState(
            time=s.time,
            baud_rate=s.baud_rate,
            paced=s.paced,
            servos=tuple(_plain(ServoState, v) for v in s.servos),
            counters=_plain(BusCounters, s.counters),
        )

    def world(self) -> World:
        """The workspace's truth; TwinError when the emulator runs no twin."""
        reply = self._request("get_world")
        if not reply.HasField("world"):
            raise TwinError("no workspace twin in this emulator")
        return World.from_message(reply.world)

    def load_scene(self, scene: str | Path) -> None:
        """Replaces the blocks with a scene file's (a path) or a scene's YAML text (a str that
        holds a newline)."""
        text = scene if isinstance(scene, str) and "\n" in scene else Path(scene).read_text()
        r = pb.HilRequest()
        r.load_scene.yaml = text
        self._call(r)

    def load_random_scene(
        self, seed: int, blocks: int, *, distractors: int = 0, max_stack: int = 0,
        sizes: tuple[float, ...] = (), colours: tuple[str, ...] = (),
    ) -> None:
        """Replaces the blocks with a seeded random scene (sizes [m]; empty = 25 and 38 mm)."""
        r = pb.HilRequest()
        s = r.load_scene.random
        s.seed, s.blocks, s.distractors, s.max_stack = seed, blocks, distractors, max_stack
        s.sizes.extend(sizes)
        s.colours.extend(colours)
        self._call(r)

    def load_contest(self, contest: str, level: int, seed: int, blocks: int = 0) -> World:
        """A contest's seeded starting board (pick-n-sort, pick-n-stack, line-em-up,
        stack-em-high, to-the-sky); returns the world as loaded."""
        r = pb.HilRequest()
        c = r.load_scene.contest
        c.contest, c.level, c.seed, c.blocks = contest, level, seed, blocks
        return World.from_message(self._call(r).world)

    def set_lighting(self, brightness: float = 0.0, colour_temperature: float = 0.0) -> None:
        """The camera's gain (0.2..3) and colour temperature [K] (2500..10000); 0 keeps one."""
        self._request("set_lighting", brightness=brightness, colour_temperature=colour_temperature)

    def back_drive(self, joint: str, position: float, max_velocity: float = 0.0) -> None:
        """Moves ``joint`` by hand toward ``position`` [rad] at ``max_velocity`` [rad/s] (0: at
        once); refused while the joint has torque on."""
        self._request("back_drive", joint=joint, position=position, max_velocity=max_velocity)

    def set_faults(
        self, seed: int = 1, *, drop_status_fraction: float = 0.0,
        corrupt_byte_fraction: float = 0.0, corrupt_instruction_fraction: float = 0.0,
        extra_delay_us: int = 0, delay_jitter_us: int = 0,
    ) -> None:
        """Seeded bus faults; each call replaces the previous setting."""
        self._request(
            "set_faults", seed=seed, drop_status_fraction=drop_status_fraction,
            corrupt_byte_fraction=corrupt_byte_fraction,
            corrupt_instruction_fraction=corrupt_instruction_fraction,
            extra_delay_us=extra_delay_us, delay_jitter_us=delay_jitter_us,
        )

    def clear_faults(self) -> None:
        """A clean bus again (latched hardware errors stay until a Reboot)."""
        self._request("clear_faults")

    def set_silent(self, servo_id: int, silent: bool) -> None:
        """Unplugs (True) or re-plugs a servo."""
        self._request("set_silent", id=servo_id, silent=silent)

    def inject_hardware_error(self, servo_id: int, bits: int) -> None:
        """Latches Hardware Error Status ``bits`` (0x20 overload, ...) on a servo."""
        self._request("inject_hardware_error", id=servo_id, bits=bits)
