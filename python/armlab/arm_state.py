"""The controller's state and results as dataclasses (proto/controller.proto), with numpy
arrays for the joints. Units: SI (rad, rad/s, s)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from ._proto import controller_pb2 as pb


@dataclass(frozen=True)
class ServoHealth:
    """One servo's health as the controller last read it."""

    id: int
    temperature: int  # [deg C]; 0 = not read yet
    voltage: float  # [V]; 0 = not read yet
    hardware_error: int  # Hardware Error Status bits
    hardware_error_text: str  # e.g. "overload"
    responding: bool  # answered the last read
    consecutive_misses: int


@dataclass(frozen=True)
class JointState:
    """The arm's measured state: arrays in the order of ``names`` (arm joints, then the
    gripper)."""

    stamp_ns: int  # [ns] the controller's monotonic clock when read
    age: float  # [s] since the last successful bus read
    names: tuple[str, ...]
    position: np.ndarray  # [rad]
    velocity: np.ndarray  # [rad/s]
    effort: np.ndarray  # [-1..1] fraction of stall torque
    commanded_position: np.ndarray  # [rad]
    servos: tuple[ServoHealth, ...]

    def __getitem__(self, joint: str) -> float:
        """The measured position [rad] of ``joint``."""
        return float(self.position[self.names.index(joint)])

    @staticmethod
    def from_message(m: Any) -> JointState:
        j = m.joints
        return JointState(
            stamp_ns=m.stamp_ns,
            age=m.age,
            names=tuple(s.name for s in j),
            position=np.array([s.position for s in j]),
            velocity=np.array([s.velocity for s in j]),
            effort=np.array([s.effort for s in j]),
            commanded_position=np.array([s.commanded_position for s in j]),
            servos=tuple(ServoHealth(**_fields_of(ServoHealth, s)) for s in m.servos),
        )


@dataclass(frozen=True)
class LoopStatistics:
    """The control loop's counters (proto LoopStatistics; times in s)."""

    rate: float
    cycles: int
    overruns: int
    period_mean: float
    jitter_p50: float
    jitter_p99: float
    jitter_max: float
    cycle_time_max: float
    read_timeouts: int
    crc_errors: int
    fast_read_fallbacks: int
    using_fast_sync_read: bool
    consecutive_read_failures: int
    command_latency: float


@dataclass(frozen=True)
class ControllerStatus:
    """Lifecycle (UNCONFIGURED, TORQUE_OFF, ACTIVE, FAULT), why it faulted, who commands,
    and whether an emergency stop is latched."""

    lifecycle: str
    fault_reason: str
    command_client: str  # the command lock's holder; empty if none
    moving: bool
    loop: LoopStatistics
    estop_latched: bool = False  # an emergency stop holds until reset_emergency_stop()
    estop_reason: str = ""  # who stopped the arm; empty when not latched

    @staticmethod
    def from_message(m: Any) -> ControllerStatus:
        return ControllerStatus(
            lifecycle=pb.ControllerStatus.Lifecycle.Name(m.lifecycle),
            fault_reason=m.fault_reason,
            command_client=m.command_client,
            moving=m.moving,
            loop=LoopStatistics(**_fields_of(LoopStatistics, m.loop)),
            estop_latched=m.estop_latched,
            estop_reason=m.estop_reason,
        )


@dataclass(frozen=True)
class Waypoint:
    """A trajectory point: positions [rad] per joint at ``time_from_start`` [s]; optional
    velocities [rad/s] and accelerations [rad/s^2] (proto Waypoint)."""

    time_from_start: float
    positions: Sequence[float]
    velocities: Sequence[float] = ()
    accelerations: Sequence[float] = ()


@dataclass(frozen=True)
class TrajectoryResult:
    """How a trajectory ended: SUCCEEDED, ABORTED (with the reason) or PREEMPTED."""

    id: int
    state: str
    reason: str
    max_tracking_error: float  # [rad]
    final_error: float  # [rad] largest |goal - measured| at the end

    @property
    def succeeded(self) -> bool:
        return self.state == "SUCCEEDED"


def _fields_of(cls: Any, m: Any) -> dict[str, Any]:
    return {f.name: getattr(m, f.name) for f in fields(cls)}
