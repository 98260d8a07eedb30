"""armlab.Controller against armlab-controller on armlab-hil, both real processes."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from armlab import (
    AuthenticationError,
    CommandLocked,
    CommandRejected,
    Controller,
    Twin,
    Waypoint,
)

TOKEN = "9f2c4e1a7b3d5f608e1c2a4b6d8f0a1c"
ARM = ("waist", "shoulder", "elbow", "wrist_angle", "wrist_rotate")


@pytest.fixture
def cell(start_hil, start_controller):
    hil = start_hil()
    controller = start_controller(hil)
    return hil, controller


def test_a_joint_trajectory_lands_within_its_tolerance(cell):
    hil, ctl = cell
    with Controller("127.0.0.1", ctl.port, name="pytest") as arm, Twin(port=hil.control_port) as twin:
        # Given the arm with torque on, at rest where the emulator has it
        arm.set_torque(True)
        assert arm.next_status().lifecycle == "ACTIVE"
        start = arm.state()
        assert start.names[:5] == ARM, start.names
        # When a three-joint trajectory with a 0.02 rad goal tolerance is executed
        goal = {"waist": start["waist"] + 0.4, "shoulder": start["shoulder"] + 0.3,
                "elbow": start["elbow"] - 0.3}
        middle = [(start[n] + q) / 2 for n, q in goal.items()]
        result = arm.execute(
            list(goal),
            [Waypoint(1.5, middle), Waypoint(3.0, list(goal.values()))],
            goal_tolerance=0.02,
            timeout=10,
        )
        # Then it succeeds within its tolerance, by the controller's and by the twin's account
        assert result.succeeded, result
        assert result.final_error < 0.02, result
        truth = twin.state().joint_positions()
        state = arm.next_state()
        for name, q in goal.items():
            assert abs(truth[name] - q) < 0.02, f"{name}: truth {truth[name]:.4f} rad, goal {q}"
            assert abs(state[name] - q) < 0.02, f"{name}: measured {state[name]:.4f} rad, goal {q}"
        # and the joints not named held where they were
        assert abs(state["wrist_angle"] - start["wrist_angle"]) < 0.02
        print(f"final error {result.final_error:.5f} rad, tracking {result.max_tracking_error:.4f}")


def test_a_trajectory_over_a_limit_is_refused_with_the_controllers_message(cell):
    _, ctl = cell
    with Controller(port=ctl.port) as arm:
        arm.set_torque(True)
        with pytest.raises(CommandRejected) as e:
            arm.send_trajectory(["elbow"], [Waypoint(1.0, [3.0])])
        assert e.value.code == "INVALID_ARGUMENT"
        assert "elbow" in e.value.message and "limit" in e.value.message, e.value.message


def test_state_streams_with_arrays_and_servo_health(cell):
    _, ctl = cell
    with Controller(port=ctl.port, command=False) as observer:
        observer.set_stream_rate(50)
        observer.next_state()  # the new rate applies from here
        stamps, count = [], 0
        t0 = time.monotonic()
        for s in observer.states():
            stamps.append(s.stamp_ns)
            count += 1
            if count == 26:
                break
        elapsed = time.monotonic() - t0
        assert all(b > a for a, b in zip(stamps, stamps[1:])), stamps
        rate = 25 / ((stamps[-1] - stamps[0]) * 1e-9)
        assert 40 < rate < 60, f"{rate:.1f} Hz streamed, 50 asked; {elapsed:.2f} s"
        deadline = time.monotonic() + 5  # health is read in turns: each servo's within seconds
        while time.monotonic() < deadline:
            s = observer.next_state()
            if all(h.voltage > 0 for h in s.servos):
                break
        assert isinstance(s.position, np.ndarray) and s.position.shape == (6,), s.position
        assert s.position.dtype == np.float64
        assert {h.id for h in s.servos} == set(range(1, 8)), s.servos
        assert all(h.responding for h in s.servos), s.servos
        assert all(11.0 < h.voltage < 13.0 for h in s.servos), [h.voltage for h in s.servos]
        print(f"stream {rate:.1f} Hz; voltages {[h.voltage for h in s.servos]}")


def test_one_client_holds_the_command_lock(cell):
    _, ctl = cell
    with Controller(port=ctl.port, name="first") as first:
        first.set_torque(True)
        with pytest.raises(CommandLocked) as e:
            Controller(port=ctl.port, name="second")
        assert e.value.code == "LOCKED", e.value
        with Controller(port=ctl.port, name="watcher", command=False) as watcher:
            assert watcher.next_status().command_client == "first"
            with pytest.raises(CommandRejected) as refused:
                watcher.hold()
            assert refused.value.code == "LOCKED", refused.value
            assert "first" in refused.value.message, refused.value
        first.hold()
    # Released when the first session ends
    with Controller(port=ctl.port, name="second") as second:
        assert second.next_status(2.0).command_client == "second"


def test_gripper_torque_stop_and_emergency_stop(cell):
    hil, ctl = cell
    with Controller(port=ctl.port) as arm, Twin(port=hil.control_port) as twin:
        arm.set_torque(True)
        arm.gripper_open()
        time.sleep(1.0)
        opened = twin.state().servo(7).joint_position
        arm.gripper_close()
        time.sleep(1.0)
        closed = twin.state().servo(7).joint_position
        assert opened - closed > 0.3, f"gripper opened {opened:.3f} rad, closed {closed:.3f} rad"
        arm.send_trajectory(["waist"], [Waypoint(3.0, [1.0])])
        time.sleep(0.5)
        arm.stop()
        time.sleep(1.0)
        assert not arm.next_status().moving
        waist = twin.state().joint_positions()["waist"]
        assert 0.0 < waist < 0.9, f"stopped at {waist:.3f} rad, on the way to 1.0"
        arm.emergency_stop()
        status = arm.next_status()
        assert status.lifecycle in ("ACTIVE", "TORQUE_OFF", "FAULT"), status
        assert status.estop_latched and status.estop_reason, status
        # Latched: motion is refused, naming the latch, until the reset.
        with pytest.raises(CommandRejected) as refused:
            arm.send_trajectory(["waist"], [Waypoint(2.0, [0.0])])
        assert "emergency stop" in str(refused.value).lower(), str(refused.value)
        arm.reset_emergency_stop()
        assert not arm.next_status().estop_latched
        arm.set_torque(False)
        time.sleep(0.2)
        assert not any(s.torque_enabled for s in twin.state().servos)


def test_a_servo_error_is_seen_in_its_health_and_cleared_by_reboot(cell):
    hil, ctl = cell
    with Controller(port=ctl.port) as arm, Twin(port=hil.control_port) as twin:
        arm.set_torque(True)
        twin.inject_hardware_error(4, 0x20)  # overload on the elbow
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline:
            health = {h.id: h for h in arm.next_state().servos}
            if health[4].hardware_error:
                break
        assert health[4].hardware_error == 0x20, health[4]
        assert "overload" in health[4].hardware_error_text, health[4]
        if arm.status().lifecycle == "FAULT":
            with pytest.raises(CommandRejected):
                arm.send_trajectory(["waist"], [Waypoint(1.0, [0.1])])
        arm.reboot_servo(4)
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and arm.next_state().servos[3].hardware_error:
            pass
        assert twin.state().servo(4).hardware_error == 0
        try:
            arm.clear_fault()
        except CommandRejected as e:
            assert e.code == "NOT_ALLOWED", e  # not in fault: nothing to clear
        arm.set_torque(True)
        assert arm.next_status().lifecycle == "ACTIVE", arm.status()


@pytest.fixture
def token_cell(tmp_path: Path, start_hil, start_controller):
    token_file = tmp_path / "controller.token"
    token_file.write_text(TOKEN + "\n")
    hil = start_hil()
    return start_controller(hil, "--token-file", str(token_file)), token_file


def test_the_right_token_is_taken_and_a_wrong_one_refused(token_cell, tmp_path: Path):
    ctl, token_file = token_cell
    wrong = tmp_path / "wrong.token"
    wrong.write_text("0" * 32 + "\n")
    with pytest.raises(AuthenticationError) as e:
        Controller(port=ctl.port, token_file=wrong)
    assert e.value.code == "UNAUTHENTICATED", e.value
    assert e.value.message, e.value
    with pytest.raises(AuthenticationError) as none:
        Controller(port=ctl.port)
    assert "--token-file" in str(none.value), none.value
    with Controller(port=ctl.port, token_file=token_file) as arm:
        arm.set_torque(True)
        assert arm.next_status().command_client == "python"
    print(f"wrong token: {e.value}")
