"""A client of armlab-controller (proto/controller.proto): state, trajectories, gripper.

Contract: one TCP session. The constructor says Hello (answering the controller's challenge
with the token when it asks for one) and returns once the controller has accepted the
session; ``command=True`` asks for the command lock (one client at a time: CommandLocked
otherwise), ``command=False`` makes an observer that may only read. A reader thread takes
every message the controller sends; a commanding client sends a heartbeat every 100 ms to
keep the controller's command watchdog fed. Every command waits for its Ack and raises
CommandRejected carrying the controller's message when refused. Units: SI (rad, rad/s, s).
"""

from __future__ import annotations

import itertools
import queue
import threading
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from google.protobuf.message import DecodeError

from ._proto import controller_pb2 as pb
from .arm_state import ControllerStatus, JointState, TrajectoryResult, Waypoint
from .auth import prove, read_token_file
from .errors import AuthenticationError, CommandLocked, CommandRejected, LinkError, ProtocolError
from .framing import FramedSocket

PROTOCOL_VERSION = 1
DEFAULT_PORT = 47600
_HEARTBEAT_PERIOD = 0.1  # [s]
_READ_SLICE = 0.5  # [s] the reader looks whether it should stop this often
_MAX_FRAME = 1 << 20  # [bytes] the largest ServerMessage taken


_FINAL = {pb.TrajectoryStatus.SUCCEEDED, pb.TrajectoryStatus.ABORTED, pb.TrajectoryStatus.PREEMPTED}


@dataclass
class _Inbox:
    """What the reader thread has taken, guarded by ``changed``'s lock."""

    changed: threading.Condition = field(default_factory=threading.Condition)
    acks: dict[int, Any] = field(default_factory=dict)
    challenges: dict[int, bytes] = field(default_factory=dict)
    finals: dict[int, Any] = field(default_factory=dict)
    state: Any = None
    state_count: int = 0
    status: Any = None
    status_count: int = 0
    alive: bool = True
    streams: list[queue.Queue[Any]] = field(default_factory=list)


class Controller:
    """A session with armlab-controller (see the module's contract).

    Args:
        host, port: the controller's address (``armlab-controller --listen``).
        token_file: the controller's token file (``--token-file``); or give ``token``.
        name: how this client appears in ControllerStatus.command_client.
        command: ask for the command lock (False: observe only).
        timeout: [s] for the connection and each command's Ack.
    """

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = DEFAULT_PORT,
        token_file: str | Path | None = None,
        *,
        token: str | None = None,
        name: str = "python",
        command: bool = True,
        timeout: float = 2.0,
    ) -> None:
        self.timeout = timeout
        self.commanding = command
        token = read_token_file(token_file) if token_file is not None else token
        self._link = FramedSocket("armlab-controller", host, port, timeout, _MAX_FRAME)
        self._in = _Inbox()
        self._sequence = itertools.count(1)
        self._trajectory_ids = itertools.count(1)
        self._send_lock = threading.Lock()
        self._stopping = threading.Event()
        self._reader = threading.Thread(target=self._read_loop, name="armlab-reader", daemon=True)
        self._beat = threading.Thread(target=self._heartbeats, name="armlab-heartbeat", daemon=True)
        self._reader.start()
        try:
            self._hello(name, command, token)
        except BaseException:
            self.close()
            raise
        if command:
            self._beat.start()

    # ---- session -------------------------------------------------------------------------

    def __enter__(self) -> Controller:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Ends the session (the command lock is released)."""
        self._stopping.set()
        self._link.shutdown()
        if self._reader.is_alive():
            self._reader.join(timeout=2)
        if self._beat.is_alive():
            self._beat.join(timeout=2)
        self._link.close()

    def _hello(self, name: str, command: bool, token: str | None) -> None:
        m = pb.ClientMessage()
        m.hello.client_name = name
        m.hello.protocol_version = PROTOCOL_VERSION
        m.hello.command = command
        seq = self._send(m)
        with self._in.changed:
            got = self._in.changed.wait_for(
                lambda: seq in self._in.acks or seq in self._in.challenges or not self._in.alive,
                self.timeout,
            )
            if not got:
                raise LinkError(f"armlab-controller: no answer to Hello within {self.timeout} s")
            nonce = self._in.challenges.pop(seq, None)
        if nonce is None:
            self._wait_ack(seq, self.timeout)
            return
        if not token:
            raise AuthenticationError(
                "UNAUTHENTICATED",
                "armlab-controller requires authentication: give the token file it was "
                "started with (--token-file)",
            )
        a = pb.ClientMessage()
        a.authenticate.proof = prove(token, nonce)
        self._call(a)

    # ---- the reader and the heartbeat ----------------------------------------------------

    def _read_loop(self) -> None:
        try:
            while not self._stopping.is_set():
                try:
                    payload = self._link.read_frame(_READ_SLICE)
                except LinkError as e:
                    if "nothing within" in str(e):
                        continue
                    raise
                m = pb.ServerMessage()
                try:
                    m.ParseFromString(payload)
                except DecodeError:
                    continue  # skipped; the stream's framing is intact
                self._take(m)
        except (LinkError, ProtocolError):
            pass  # the connection ended or broke: every waiter sees alive = False
        with self._in.changed:
            self._in.alive = False
            self._in.changed.notify_all()
            for q in self._in.streams:
                q.put(None)

    def _take(self, m: Any) -> None:
        box = self._in
        kind = m.WhichOneof("message")
        with box.changed:
            if kind == "ack":
                box.acks[m.ack.sequence] = m.ack
            elif kind == "challenge":
                box.challenges[m.challenge.sequence] = m.challenge.nonce
            elif kind == "joint_state":
                box.state = m.joint_state
                box.state_count += 1
                for q in box.streams:
                    _put_latest(q, m.joint_state)
            elif kind == "controller_status":
                box.status = m.controller_status
                box.status_count += 1
            elif kind == "trajectory_status" and m.trajectory_status.state in _FINAL:
                box.finals[m.trajectory_status.id] = m.trajectory_status
            box.changed.notify_all()

    def _heartbeats(self) -> None:
        while not self._stopping.wait(_HEARTBEAT_PERIOD):
            m = pb.ClientMessage()
            m.heartbeat.SetInParent()
            # The newest state read: a commander that stops reading loses the lock by it.
            state = self._in.state
            if state is not None:
                m.heartbeat.state_stamp_ns = state.stamp_ns
            try:
                self._call(m)
            except (LinkError, CommandRejected):
                if not self._in.alive:
                    return

    # ---- commands ------------------------------------------------------------------------

    def _send(self, m: Any) -> int:
        with self._send_lock:
            seq = next(self._sequence)
            m.sequence = seq
            self._link.send(m)
        return seq

    def _wait_ack(self, seq: int, timeout: float) -> Any:
        with self._in.changed:
            if not self._in.changed.wait_for(
                lambda: seq in self._in.acks or not self._in.alive, timeout
            ):
                raise LinkError(f"armlab-controller: no acknowledgement within {timeout} s")
            if seq not in self._in.acks:
                raise LinkError("armlab-controller: connection closed")
            ack = self._in.acks.pop(seq)
        if not ack.accepted:
            code = pb.ErrorCode.Name(ack.code)
            cls = {"UNAUTHENTICATED": AuthenticationError, "LOCKED": CommandLocked}.get(
                code, CommandRejected
            )
            raise cls(code, ack.message)
        return ack

    def _call(self, m: Any, timeout: float | None = None) -> Any:
        return self._wait_ack(self._send(m), timeout or self.timeout)

    def _simple(self, which: str, **values: Any) -> None:
        m = pb.ClientMessage()
        sub = getattr(m, which)
        sub.SetInParent()
        for k, v in values.items():
            setattr(sub, k, v)
        self._call(m)

    def send_trajectory(
        self,
        joint_names: Sequence[str],
        points: Sequence[Waypoint],
        *,
        interpolation: str = "DEFAULT",
        path_tolerance: float = 0.0,
        goal_tolerance: float = 0.0,
        goal_time_tolerance: float = 0.0,
        id: int = 0,  # noqa: A002 (the message's field)
    ) -> int:
        """Starts a joint trajectory, replacing any active one, and returns its id.

        ``interpolation``: DEFAULT (by content), LINEAR or CUBIC. Tolerances of 0 take the
        controller's defaults ([rad], [rad], [s]). Joints not named hold where they are.
        """
        m = pb.ClientMessage()
        t = m.trajectory
        t.id = id or next(self._trajectory_ids)
        t.joint_names.extend(joint_names)
        for p in points:
            w = t.points.add()
            w.time_from_start = p.time_from_start
            w.positions.extend(float(x) for x in p.positions)
            w.velocities.extend(float(x) for x in p.velocities)
            w.accelerations.extend(float(x) for x in p.accelerations)
        t.interpolation = pb.Interpolation.Value("INTERPOLATION_" + interpolation.upper())
        t.path_tolerance = path_tolerance
        t.goal_tolerance = goal_tolerance
        t.goal_time_tolerance = goal_time_tolerance
        with self._in.changed:
            self._in.finals.pop(t.id, None)  # an id used again must not find the old result
        self._call(m)
        return t.id

    def wait_result(self, trajectory_id: int, timeout: float) -> TrajectoryResult:
        """How trajectory ``trajectory_id`` ended; LinkError when it has not within ``timeout``."""
        box = self._in
        with box.changed:
            if not box.changed.wait_for(
                lambda: trajectory_id in box.finals or not box.alive, timeout
            ) or trajectory_id not in box.finals:
                raise LinkError(f"trajectory {trajectory_id}: no result within {timeout} s")
            s = box.finals[trajectory_id]
        return TrajectoryResult(
            id=trajectory_id,
            state=pb.TrajectoryStatus.State.Name(s.state),
            reason=s.reason,
            max_tracking_error=s.max_tracking_error,
            final_error=s.final_error,
        )

    def execute(
        self, joint_names: Sequence[str], points: Sequence[Waypoint], timeout: float = 30.0,
        **options: Any,
    ) -> TrajectoryResult:
        """send_trajectory, then wait_result (options as send_trajectory's)."""
        return self.wait_result(self.send_trajectory(joint_names, points, **options), timeout)

    def move_to(
        self, positions: dict[str, float], duration: float, timeout: float = 30.0, **options: Any
    ) -> TrajectoryResult:
        """Moves the named joints to ``positions`` [rad] in ``duration`` [s] and waits."""
        point = Waypoint(duration, list(positions.values()))
        return self.execute(list(positions), [point], timeout, **options)

    def hold(self) -> None:
        """Holds the present commanded position (ends any trajectory at once)."""
        self._simple("hold")

    def stop(self) -> None:
        """Decelerates every joint to rest within its limits, then holds."""
        self._simple("stop")

    def emergency_stop(self) -> None:
        """Stops at once (hold or torque off, per the controller's configuration) and latches:
        motion, gripper commands and torque on are refused until reset_emergency_stop()."""
        self._simple("emergency_stop")

    def reset_emergency_stop(self) -> None:
        """Clears a latched emergency stop (needs the command lock, or nobody holding it)."""
        self._simple("reset_emergency_stop")

    def set_torque(self, enable: bool) -> None:
        """Torque on (hold where the arm is) or off (the arm can be moved by hand)."""
        self._simple("set_torque", enable=enable)

    def gripper_open(self, effort: float = 0.0) -> None:
        """Opens the gripper; ``effort`` [0..1] of the full PWM, 0 = the configured default."""
        self._simple("gripper", action=pb.GripperCommand.OPEN, effort=effort)

    def gripper_close(self, effort: float = 0.0) -> None:
        """Closes until the fingers stall, at most ``effort`` [0..1]."""
        self._simple("gripper", action=pb.GripperCommand.CLOSE, effort=effort)

    def gripper_position(self, position: float, effort: float = 0.0) -> None:
        """Moves the gripper joint to ``position`` [rad]."""
        self._simple("gripper", action=pb.GripperCommand.POSITION, position=position, effort=effort)

    def reboot_servo(self, servo_id: int, timeout: float = 5.0) -> None:
        """Reboots servo ``servo_id``, clearing its Hardware Error Status (torque comes back off)."""
        m = pb.ClientMessage()
        m.reboot_servo.id = servo_id
        self._call(m, timeout)

    def clear_fault(self) -> None:
        """Leaves the fault state once the bus reads again."""
        self._simple("clear_fault")

    def set_stream_rate(self, rate: float) -> None:
        """JointState and ControllerStatus for this client at ``rate`` [Hz], 1..1000."""
        self._simple("set_stream_rate", rate=rate)

    # ---- state ---------------------------------------------------------------------------

    def _latest(self, count: str, value: str, after: int, timeout: float) -> Any:
        box = self._in
        with box.changed:
            if not box.changed.wait_for(
                lambda: getattr(box, count) > after or not box.alive, timeout
            ) or getattr(box, count) <= after:
                raise LinkError(f"armlab-controller: no {value} within {timeout} s")
            return getattr(box, value)

    def state(self) -> JointState:
        """The latest joint state (waits for the first)."""
        return JointState.from_message(self._latest("state_count", "state", 0, self.timeout))

    def next_state(self, timeout: float = 1.0) -> JointState:
        """The next joint state to arrive."""
        seen = self._in.state_count
        return JointState.from_message(self._latest("state_count", "state", seen, timeout))

    def status(self) -> ControllerStatus:
        """The latest controller status (waits for the first)."""
        return ControllerStatus.from_message(
            self._latest("status_count", "status", 0, self.timeout)
        )

    def next_status(self, timeout: float = 1.0) -> ControllerStatus:
        """The next controller status to arrive."""
        seen = self._in.status_count
        return ControllerStatus.from_message(
            self._latest("status_count", "status", seen, timeout)
        )

    def states(self, timeout: float = 1.0, buffer: int = 64) -> Iterator[JointState]:
        """Every joint state from now on, in order, until the session ends (or none arrives
        within ``timeout`` s: LinkError). A consumer more than ``buffer`` states behind loses
        the oldest."""
        q: queue.Queue[Any] = queue.Queue(maxsize=buffer)
        with self._in.changed:
            self._in.streams.append(q)
        try:
            while True:
                try:
                    m = q.get(timeout=timeout)
                except queue.Empty as e:
                    raise LinkError(f"armlab-controller: no state within {timeout} s") from e
                if m is None:
                    return
                yield JointState.from_message(m)
        finally:
            with self._in.changed:
                self._in.streams.remove(q)


def _put_latest(q: queue.Queue[Any], item: Any) -> None:
    """Puts ``item``, dropping the oldest entry when ``q`` is full."""
    while True:
        try:
            q.put_nowait(item)
            return
        except queue.Full:
            try:
                q.get_nowait()
            except queue.Empty:
                pass
