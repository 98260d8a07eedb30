#!/usr/bin/env python3
"""Writes the seed corpora of tests/fuzz/corpus/ from known-good packets and messages.

Packets are the e-manual's worked examples (shared DYNAMIXEL reference) and the controller's
own exchanges; messages are written as protobuf text and encoded with protoc; the YAML
loaders' seeds are the files in config/. Run from anywhere: tests/fuzz/make_seeds.py.
FuzzedDataProvider takes numbers from the end of an input and bytes from its front, so each
seed is its bytes followed by the control bytes its target reads, last one first.
"""
import os
import shutil
import struct
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
CORPUS = os.path.join(HERE, "corpus")


def crc16(data):
    crc = 0
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def stuff(body):
    out = bytearray()
    for b in body:
        out.append(b)
        if len(out) >= 3 and out[-3:] == b"\xff\xff\xfd":
            out.append(0xFD)
    return bytes(out)


def packet(ident, inst, params=b""):
    body = stuff(bytes([inst]) + params)
    head = bytes([0xFF, 0xFF, 0xFD, 0x00, ident]) + struct.pack("<H", len(body) + 2)
    p = head + body
    return p + struct.pack("<H", crc16(p))


def status(ident, error, params=b""):
    return packet(ident, 0x55, bytes([error]) + params)


def fast_status(slots):
    """slots: (error, id, data) each; one reply from 0xFE, running CRC per slot."""
    length = 1 + sum(len(d) + 4 for _, _, d in slots)
    out = bytearray([0xFF, 0xFF, 0xFD, 0x00, 0xFE]) + struct.pack("<H", length) + b"\x55"
    for err, ident, data in slots:
        out += bytes([err, ident]) + data
        out += struct.pack("<H", crc16(out))
    return bytes(out)


def tail(*controls):
    """Control bytes in the order the target reads them (the last byte is read first)."""
    return bytes(reversed(controls))


def u16(v):
    return struct.pack("<H", v)


def write(target, name, data):
    d = os.path.join(CORPUS, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def varint(n):
    out = bytearray()
    while n >= 0x80:
        out.append((n & 0x7F) | 0x80)
        n >>= 7
    out.append(n)
    return bytes(out)


def framed(*payloads):
    return b"".join(varint(len(p)) + p for p in payloads)


def protoc(proto, message, text):
    r = subprocess.run(["protoc", "-I" + os.path.join(ROOT, "proto"), "--encode=" + message,
                        os.path.join(ROOT, "proto", proto)], input=text.encode(),
                       capture_output=True, check=True)
    return r.stdout


# Known-good packets (DYNAMIXEL e-manual examples; checked against the byte strings there).
PING = packet(1, 0x01)
assert PING == bytes.fromhex("FFFFFD0001030001194E")
PING_STATUS = status(1, 0, bytes.fromhex("060426"))
assert PING_STATUS == bytes.fromhex("FFFFFD000107005500060426655D")
READ = packet(1, 0x02, u16(132) + u16(4))
assert READ == bytes.fromhex("FFFFFD0001070002840004001D15")
READ_STATUS = status(1, 0, struct.pack("<I", 166))
assert READ_STATUS == bytes.fromhex("FFFFFD000108005500A60000008CC0")
WRITE = packet(1, 0x03, u16(116) + struct.pack("<I", 512))
assert WRITE == bytes.fromhex("FFFFFD0001090003740000020000CA89")
WRITE_STATUS = status(1, 0)
assert WRITE_STATUS == bytes.fromhex("FFFFFD000104005500A10C")
SYNC_READ = packet(0xFE, 0x82, u16(132) + u16(4) + bytes([1, 2]))
assert SYNC_READ == bytes.fromhex("FFFFFD00FE090082840004000102CEFA")
SYNC_WRITE = packet(0xFE, 0x83, u16(116) + u16(4) + bytes([1]) + struct.pack("<I", 150) +
                    bytes([2]) + struct.pack("<I", 170))
assert SYNC_WRITE == bytes.fromhex("FFFFFD00FE11008374000400019600000002AA0000008287")
FAST_SYNC_READ = packet(0xFE, 0x8A, u16(132) + u16(4) + bytes([3, 7, 4]))
assert FAST_SYNC_READ == bytes.fromhex("FFFFFD00FE0A008A8400040003070420F2")

# The controller's state read: Present Current..Position (126, 10 bytes) of the servos that
# drive a joint (rx200: 1, 2, 4, 5, 6, 7; 3 is the shoulder's shadow).
CYCLE_IDS = [1, 2, 4, 5, 6, 7]


def state_data(position):
    return struct.pack("<hiI", 5, 0, position)


STATE_FAST = fast_status([(0, i, state_data(2048 + 10 * i)) for i in CYCLE_IDS])
STATE_SLOW = b"".join(status(i, 0, state_data(2048)) for i in CYCLE_IDS)


def dxl_parser():
    all_packets = [PING, PING_STATUS, READ, READ_STATUS, WRITE, WRITE_STATUS, SYNC_READ,
                   SYNC_WRITE, FAST_SYNC_READ]
    # Slot count and lengths, then a chunk size and a no-reset byte per chunk.
    controls = tail(0, *([0x2C, 0x01, 0x01] * 4))
    for i, p in enumerate(all_packets):
        write("dxl_parser", "packet_%d" % i, p + controls)
    write("dxl_parser", "stream", b"\x00\x13garbage" + b"".join(all_packets) + controls)
    write("dxl_parser", "stuffed", packet(1, 0x03, u16(116) + b"\xff\xff\xfd\x00") + controls)
    # A Fast reply walked with the controller's six slots of 10 bytes.
    write("dxl_parser", "fast_reply",
          STATE_FAST + tail(6, 10, 10, 10, 10, 10, 10, 0x2C, 0x01, 0x01))


def dxl_status():
    # Per step, read last first: piece size, servo, operation; then the reply's length.
    def step(op, servo, reply):
        return reply, [64, servo, op, len(reply)]

    steps = [
        step(0, 0, STATE_FAST),
        step(0, 0, b""),
        step(1, 2, status(3, 0x80, b"\x20")),   # Hardware Error Status of the shadow: overload
        step(2, 3, status(4, 0, u16(120) + b"\x2d")),  # 12.0 V, 45 deg C
        step(3, 1, status(2, 0)),
        step(4, 5, status(6, 0)),
    ]
    front = b"".join(r for r, _ in steps)
    controls = [c for _, cs in steps for c in cs]
    write("dxl_status", "exchanges", front + tail(*controls))
    write("dxl_status", "fast_read", STATE_FAST + tail(64, 0, 0, len(STATE_FAST)))
    write("dxl_status", "sync_read", STATE_SLOW + tail(64, 0, 0, len(STATE_SLOW) % 201))


def emulator():
    instructions = [
        PING, READ, WRITE, SYNC_READ, SYNC_WRITE, FAST_SYNC_READ,
        packet(0xFE, 0x01),                                          # broadcast ping
        packet(4, 0x03, u16(64) + b"\x01"),                          # torque on
        packet(4, 0x04, u16(116) + struct.pack("<I", 2100)),         # reg write
        packet(0xFE, 0x05),                                          # action
        packet(0xFE, 0x92, bytes([1]) + u16(132) + u16(4) + bytes([2]) + u16(126) + u16(10)),
        packet(0xFE, 0x9A, bytes([1]) + u16(132) + u16(4) + bytes([2]) + u16(146) + u16(1)),
        packet(0xFE, 0x93, bytes([1]) + u16(65) + u16(1) + b"\x01"),
        packet(5, 0x08),                                             # reboot
        packet(5, 0x06, b"\x02"),                                    # factory reset
        packet(6, 0x10, bytes.fromhex("0144584C22")),                # clear multi-turn
        packet(6, 0x20, bytes.fromhex("014354524C")),                # backup: store
    ]
    controls = []
    for p in instructions:
        # Read last first: time step (2 bytes), then length (2 bytes).
        controls += [0x00, 0x64, (len(p) >> 8) & 0xFF, len(p) & 0xFF]
    write("emulator", "session", b"".join(instructions) + tail(0, 0, *controls))
    for i, p in enumerate(instructions):
        write("emulator", "one_%d" % i, p + tail(1, 0, 0x00, 0x10, 0x00, len(p)))


def framing():
    payloads = [b"", b"hello", b"x" * 200, bytes(range(256))]
    stream = framed(*payloads)
    write("framing", "round_trip", b"".join(varint(len(p)) + p for p in [b"ab", b"x" * 40]) +
          tail(1, 0x01, 0x00, 2, 0x00, 0x10))
    write("framing", "raw", stream + tail(0, 0x01, 0x00, *([0x20] * 8)))
    write("framing", "bad_length", b"\xff" * 11 + tail(0, 0x00, 0x10))


def controller_commands():
    hello = protoc("controller.proto", "armlab.controller.v1.ClientMessage",
                   'sequence: 1 hello { client_name: "fuzz" protocol_version: 1 command: true }')
    torque = protoc("controller.proto", "armlab.controller.v1.ClientMessage",
                    "sequence: 2 set_torque { enable: true }")
    trajectory = protoc("controller.proto", "armlab.controller.v1.ClientMessage", """
        sequence: 3
        trajectory { id: 7 joint_names: "waist" joint_names: "elbow"
          points { time_from_start: 0.2 positions: 0.1 positions: 0.2 }
          points { time_from_start: 0.4 positions: 0.2 positions: 0.3 } }""")
    hermite = protoc("controller.proto", "armlab.controller.v1.ClientMessage", """
        sequence: 4
        trajectory { id: 8 joint_names: "shoulder"
          points { time_from_start: 0.1 positions: 0.05 velocities: 0.2 accelerations: 0 }
          points { time_from_start: 0.3 positions: 0.1 velocities: 0 accelerations: 0 } }""")
    linear = protoc("controller.proto", "armlab.controller.v1.ClientMessage", """
        sequence: 5
        trajectory { id: 9 joint_names: "wrist_angle" interpolation: INTERPOLATION_LINEAR
          points { time_from_start: 0.3 positions: -0.1 } goal_tolerance: 0.05 }""")
    gripper = protoc("controller.proto", "armlab.controller.v1.ClientMessage",
                     "sequence: 6 gripper { action: CLOSE effort: 0.5 }")
    position = protoc("controller.proto", "armlab.controller.v1.ClientMessage",
                      "sequence: 7 gripper { action: POSITION position: 0.3 }")
    others = [protoc("controller.proto", "armlab.controller.v1.ClientMessage", t) for t in [
        "sequence: 8 hold {}", "sequence: 9 stop {}", "sequence: 10 emergency_stop {}",
        "sequence: 11 reboot_servo { id: 4 }", "sequence: 12 clear_fault {}",
        "sequence: 13 set_stream_rate { rate: 100 }", "sequence: 14 heartbeat {}",
        "sequence: 15 set_torque { enable: false }"]]
    controls = tail(1, 20)  # torque on first, then 20 cycles after each command
    write("controller_commands", "session",
          framed(hello, torque, trajectory, gripper, *others) + controls)
    write("controller_commands", "trajectories", framed(hermite, linear, position) + controls)
    for i, m in enumerate([trajectory, hermite, linear, gripper] + others):
        write("controller_commands", "message_%d" % i, framed(m) + tail(i % 2, 10))


def hil_control():
    requests = [protoc("hil.proto", "armlab.hil.v1.HilRequest", t) for t in [
        "sequence: 1 get_state {}",
        'sequence: 2 back_drive { joint: "elbow" position: 0.3 max_velocity: 1 }',
        "sequence: 3 set_faults { seed: 5 drop_status_fraction: 0.1 corrupt_byte_fraction: 0.01 "
        "extra_delay_us: 100 delay_jitter_us: 50 }",
        "sequence: 4 inject_hardware_error { id: 4 bits: 32 }",
        "sequence: 5 set_silent { id: 2 silent: true }",
        "sequence: 6 clear_faults {}",
        'sequence: 7 load_scene { yaml: "blocks:\\n  - {id: 1, shape: cube, colour: red, '
        'size: 0.025, x: 0.15, y: 0.1, yaw: 0.3}\\n" }',
        "sequence: 8 load_scene { random { seed: 3 blocks: 4 max_stack: 2 distractors: 1 } }",
        'sequence: 9 load_scene { contest { contest: "pick-n-sort" level: 1 seed: 2 } }',
        "sequence: 10 get_world {}",
        "sequence: 11 set_lighting { brightness: 1.2 colour_temperature: 5000 }",
    ]]
    write("hil_control", "session", framed(*requests) + tail(20))
    for i, r in enumerate(requests):
        write("hil_control", "request_%d" % i, framed(r) + tail(5))


def camera_client():
    w, h = 4, 3
    frame = protoc("camera.proto", "armlab.camera.v1.CameraFrame",
                   "index: 5 stamp_ns: 1000000 depth_scale: 0.001 intrinsics { width: %d height: %d "
                   "fx: 600 fy: 600 cx: 2 cy: 1.5 distortion: [0.1, -0.05, 0, 0, 0.01] }" % (w, h))
    colour = bytes((i * 7) & 0xFF for i in range(w * h * 3))
    depth = b"".join(struct.pack("<H", 500 + i) for i in range(w * h))
    # bytes fields appended as their own tags: 4 (colour_bgr), 5 (depth_mm).
    frame += b"\x22" + varint(len(colour)) + colour + b"\x2a" + varint(len(depth)) + depth
    bad = protoc("camera.proto", "armlab.camera.v1.CameraFrame",
                 "index: 6 intrinsics { width: 2 height: 2 fx: 1 fy: 1 }")
    write("camera_client", "frame", framed(frame))
    write("camera_client", "frames", framed(frame, bad, frame))


def recorded_json():
    write("recorded_json", "frame.json", b"""{"index": 12, "stamp_s": 0.4,
 "intrinsics": {"width": 640, "height": 480, "fx": 604.1, "fy": 604.1, "cx": 319.5,
  "cy": 239.5, "distortion": [0.1, -0.2, 0.001, 0.0, 0.05]},
 "depth_scale_m": 0.001, "joints": [0.0, -0.5, 0.6, 0.2, 0.0], "gripper": 0.4,
 "finger_offset": 0.018, "blocks": []}
""")
    write("recorded_json", "minimal.json",
          b'{"intrinsics": {"width": 4, "height": 3, "fx": 1, "fy": 1, "cx": 2, "cy": 1.5}}')


def trajectory():
    # Numbers are read from the end: a few plain patterns to start from.
    write("trajectory", "zeros", bytes(64))
    write("trajectory", "ramp", bytes(range(256)))
    write("trajectory", "ones", b"\x01" * 200)
    write("trajectory", "mixed", bytes((i * 37 + 11) & 0xFF for i in range(400)))


def yaml_loaders():
    for target, path in [("yaml_arm", "config/rx200.yaml"), ("yaml_board", "config/board.yaml"),
                         ("yaml_scene", "config/scenes/demo.yaml"),
                         ("yaml_colours", "config/vision.yaml")]:
        with open(os.path.join(ROOT, path), "rb") as f:
            write(target, os.path.basename(path), f.read())
    intrinsics = b"""intrinsics:
  width: 640
  height: 480
  fx: 604.1
  fy: 604.2
  cx: 319.5
  cy: 239.5
  distortion: [0.1, -0.2, 0.001, 0.0, 0.05]
"""
    write("yaml_intrinsics", "intrinsics.yaml", intrinsics + b"""intrinsic_calibration:
  reprojection_rms_px: 0.21
  pattern: [9, 6]
  square_m: 0.025
""")
    # The same intrinsics, nested one level under the calibration.
    nested = b"".join(b"  " + line for line in intrinsics.splitlines(keepends=True))
    calibration = b"calibration:\n" + nested + b"""  world_from_camera: [1, 0, 0, 0.1, 0, -1, 0, 0.2, 0, 0, -1, 1.0, 0, 0, 0, 1]
  reprojection_rms_px: 0.4
  tags_used: [0, 1, 2, 3]
"""
    write("yaml_calibration", "calibration.yaml", calibration)
    write("yaml_intrinsics", "calibration.yaml", calibration)


def main():
    for f in [dxl_parser, dxl_status, emulator, framing, controller_commands, hil_control,
              camera_client, recorded_json, trajectory, yaml_loaders]:
        f()
    return 0


if __name__ == "__main__":
    sys.exit(main())
