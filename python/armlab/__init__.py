"""armlab: Python clients of the armlab stack's processes over their protobuf messages.

- Controller: armlab-controller (joint trajectories, gripper, torque, faults, state stream).
- Twin: armlab-hil's control port (the emulator's ground truth, scenes, faults).
- Camera: the camera stream of armlab-hil's twin or scripts/realsense-stream (numpy frames).

Errors are ArmlabError's subclasses; CommandRejected and TwinError carry the peer's message.
"""

from .arm_state import (
    ControllerStatus,
    JointState,
    LoopStatistics,
    ServoHealth,
    TrajectoryResult,
    Waypoint,
)
from .camera import Camera, Frame, Intrinsics
from .controller import Controller
from .errors import (
    ArmlabError,
    AuthenticationError,
    CommandLocked,
    CommandRejected,
    LinkError,
    ProtocolError,
    StreamError,
    TwinError,
)
from .framing import parse_address
from .twin import Block, BusState, ServoState, Twin, World

__version__ = "0.1.0"

__all__ = [
    "ArmlabError", "AuthenticationError", "Block", "BusState", "Camera", "CommandLocked",
    "CommandRejected", "Controller", "ControllerStatus", "Frame", "Intrinsics", "JointState",
    "LinkError", "LoopStatistics", "ProtocolError", "ServoHealth", "ServoState", "StreamError",
    "TrajectoryResult", "Twin", "TwinError", "Waypoint", "World", "parse_address",
]
