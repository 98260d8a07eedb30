"""armlab.Twin against armlab-hil's control port (a real process)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from armlab import Controller, Twin, TwinError


def test_the_world_truth_is_the_scene_loaded(start_hil, scene_file):
    hil = start_hil("--scene", str(scene_file))
    with Twin(port=hil.control_port) as twin:
        world = twin.world()
        assert [b.id for b in world.blocks] == [1, 2]
        red, blue = world.block(1), world.block(2)
        assert (red.colour, red.shape, red.size) == ("red", "cube", 0.025)
        assert (blue.colour, blue.size) == ("blue", 0.038)
        # Resting on the board: centres at half their edge, tops at their edge
        assert red.centre == pytest.approx([0.15, 0.20, 0.0125], abs=1e-3), red
        assert blue.top[2] == pytest.approx(0.038, abs=1e-3), blue
        assert red.yaw == pytest.approx(0.3, abs=1e-3)
        assert red.rotation.shape == (3, 3)
        assert np.allclose(red.rotation @ red.rotation.T, np.eye(3), atol=1e-6)
        assert red.level == 0 and red.support == -1 and not red.held
        assert world.held == -1
        assert world.tool.shape == (4, 4) and world.tool[3].tolist() == [0, 0, 0, 1]
        # When another scene is loaded from its text
        twin.load_scene("blocks:\n  - {id: 7, colour: green, size: 0.025, x: 0.0, y: 0.3}\n")
        world = twin.world()
        assert [(b.id, b.colour) for b in world.blocks] == [(7, "green")]
        # A random scene has the blocks asked for, the same for the same seed
        twin.load_random_scene(seed=5, blocks=6)
        first = [(b.colour, round(b.x, 6)) for b in twin.world().blocks]
        twin.load_random_scene(seed=5, blocks=6)
        assert [(b.colour, round(b.x, 6)) for b in twin.world().blocks] == first
        assert len(first) == 6
        contest = twin.load_contest("pick-n-sort", 1, seed=3)
        assert len(contest.blocks) > 0


def test_a_refused_request_carries_the_emulators_reason(start_hil):
    hil = start_hil()
    with Twin(port=hil.control_port) as twin:
        with pytest.raises(TwinError) as e:
            twin.load_scene(
                "blocks:\n  - {id: 1, colour: red, size: 0.025, x: 0.1, y: 0.2}\n"
                "  - {id: 2, colour: red, size: 0.025, x: 0.11, y: 0.2}\n"
            )
        assert "block 2 overlaps block 1" in e.value.message, e.value
        with pytest.raises(TwinError) as bad:
            twin.load_contest("no-such-contest", 1, seed=1)
        assert "no-such-contest" in bad.value.message, bad.value


def test_back_driving_moves_a_joint_with_torque_off(start_hil):
    hil = start_hil()
    with Twin(port=hil.control_port) as twin:
        before = twin.state().joint_positions()["waist"]
        twin.back_drive("waist", before + 0.5, max_velocity=2.0)
        deadline = time.monotonic() + 3
        while time.monotonic() < deadline:
            waist = twin.state().joint_positions()["waist"]
            if abs(waist - (before + 0.5)) < 0.01:
                break
            time.sleep(0.05)
        assert waist == pytest.approx(before + 0.5, abs=0.01), f"waist {waist:.4f} rad"


def test_bus_faults_are_counted_and_seen_by_the_controller(start_hil, start_controller):
    hil = start_hil()
    ctl = start_controller(hil)
    with Twin(port=hil.control_port) as twin, Controller(port=ctl.port) as arm:
        arm.set_torque(True)
        # Given a bus that drops a tenth of the status packets
        twin.set_faults(seed=7, drop_status_fraction=0.1)
        counters0 = twin.state().counters
        time.sleep(1.0)
        counters = twin.state().counters
        dropped = counters.dropped_status - counters0.dropped_status
        sent = counters.status_packets - counters0.status_packets
        # (a Fast Sync Read reply counts once as sent; each servo's slot dropped counts)
        assert dropped > 10 and sent > 10, (dropped, sent)
        timeouts = arm.next_status().loop.read_timeouts
        assert timeouts > 0, "the controller saw no read fail"
        # When a servo is unplugged, the controller's health says so
        twin.clear_faults()
        twin.set_silent(6, True)
        deadline = time.monotonic() + 3
        while time.monotonic() < deadline:
            health = {h.id: h for h in arm.next_state().servos}
            if not health[6].responding:
                break
        assert not health[6].responding and health[6].consecutive_misses > 0, health[6]
        twin.set_silent(6, False)
        assert twin.state().servo(6).silent is False
        print(f"dropped {dropped}, sent {sent} status packets; {timeouts} read timeouts")


def test_the_arm_moved_by_the_controller_is_the_twins_truth(start_hil, start_controller):
    hil = start_hil()
    ctl = start_controller(hil)
    with Twin(port=hil.control_port) as twin, Controller(port=ctl.port) as arm:
        arm.set_torque(True)
        q0 = arm.state()["wrist_rotate"]
        result = arm.move_to({"wrist_rotate": q0 + 0.6}, 1.5)
        assert result.succeeded, result
        truth = twin.state().joint_positions()["wrist_rotate"]
        assert truth == pytest.approx(q0 + 0.6, abs=0.02), f"truth {truth:.4f} rad"
        world = twin.world()
        assert world.time > world.scene_time
