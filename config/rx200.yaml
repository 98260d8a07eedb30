# The one description of the Interbotix ReactorX-200 (RX200) arm, read by armlab-controller,
# armlab-hil and armlab-host. SI units (m, rad, s) unless a field's comment says otherwise.
# Facts: Interbotix rx200 configuration and URDF, ROBOTIS e-manual (see shared docs).
arm:
  name: rx200

bus:
  baud_rate: 1000000        # [bit/s] Baud Rate register 3
  return_delay_time: 0      # [2 us] Return Delay Time register, 0..254
  velocity_limit: 131       # [0.229 rpm] Velocity Limit register written to every servo

# One entry per servo on the bus. drive_mode bits: 0 reverse direction, 2 time-based
# profile, 3 torque on by goal update. secondary_id: the ID whose writes this servo obeys
# too (255 = none). operating_mode: position | extended_position | velocity | pwm |
# current | current_based_position.
servos:
  - {id: 1, name: waist,           joint: waist,        model: XL430-W250, drive_mode: 4, secondary_id: 255, operating_mode: position}
  - {id: 2, name: shoulder,        joint: shoulder,     model: XM430-W350, drive_mode: 4, secondary_id: 255, operating_mode: position}
  - {id: 3, name: shoulder_shadow, joint: shoulder,     model: XM430-W350, drive_mode: 5, secondary_id: 2,   operating_mode: position}
  - {id: 4, name: elbow,           joint: elbow,        model: XM430-W350, drive_mode: 5, secondary_id: 255, operating_mode: position}
  - {id: 5, name: wrist_angle,     joint: wrist_angle,  model: XL430-W250, drive_mode: 5, secondary_id: 255, operating_mode: position}
  - {id: 6, name: wrist_rotate,    joint: wrist_rotate, model: XL430-W250, drive_mode: 4, secondary_id: 255, operating_mode: position}
  - {id: 7, name: gripper,         joint: gripper,      model: XL430-W250, drive_mode: 4, secondary_id: 255, operating_mode: pwm}

# Joints in chain order. The first servo naming a joint drives it; others follow (shadow).
# Angle from a servo's Present Position: q = direction * (counts - 2048) * 2 pi / 4096 + zero_offset.
# lower/upper [rad], velocity_limit [rad/s], acceleration_limit [rad/s^2], jerk_limit [rad/s^3]
# (the host's planners limit jerk to it; the controller enforces velocity and acceleration).
joints:
  - {name: waist,        lower: -3.14159, upper: 3.14159, velocity_limit: 3.14, acceleration_limit: 8.0, jerk_limit: 40.0,  direction: 1, zero_offset: 0.0}
  - {name: shoulder,     lower: -1.88496, upper: 1.97222, velocity_limit: 3.14, acceleration_limit: 6.0, jerk_limit: 30.0,  direction: 1, zero_offset: 0.0}  # -108..113 deg
  - {name: elbow,        lower: -1.88496, upper: 1.62316, velocity_limit: 3.14, acceleration_limit: 6.0, jerk_limit: 30.0,  direction: 1, zero_offset: 0.0}  # -108..93 deg
  - {name: wrist_angle,  lower: -1.74533, upper: 2.14675, velocity_limit: 3.14, acceleration_limit: 10.0, jerk_limit: 50.0, direction: 1, zero_offset: 0.0}  # -100..123 deg
  - {name: wrist_rotate, lower: -3.14159, upper: 3.14159, velocity_limit: 3.14, acceleration_limit: 10.0, jerk_limit: 50.0, direction: 1, zero_offset: 0.0}
  # Gripper horn angle; the linkage maps it to the finger opening (see gripper below).
  - {name: gripper,      lower: -0.95,    upper: 0.90,    velocity_limit: 3.14, acceleration_limit: 20.0, jerk_limit: 100.0, direction: 1, zero_offset: 0.0}

# Joint-space poses over the five arm joints (waist, shoulder, elbow, wrist_angle, wrist_rotate) [rad].
poses:
  home:  [0.0, 0.0, 0.0, 0.0, 0.0]
  sleep: [0.0, -1.80, 1.55, 0.8, 0.0]

gripper:
  joint: gripper
  horn_radius: 0.014        # [m]
  arm_length: 0.024         # [m]
  finger_min: 0.015         # [m] each finger from the centre, fully closed
  finger_max: 0.037         # [m] fully open
  pad_thickness: 0.004      # [m] the course's thicker pads: 22..66 mm between them, so 25 mm blocks hold
  open_pwm: 300             # [0.113 %] Goal PWM that opens the fingers
  close_pwm: -300           # [0.113 %] Goal PWM that closes them

kinematics:
  # Which parameterisation the host uses for FK/IK: poe or dh. Both are filled from the
  # same geometry (Interbotix rx200 URDF joint origins).
  model: poe
  tool_point: fingertip_centre   # the point between the fingertips
  # Joint origins in the base frame at home (x forward, z up) [m], axes as unit vectors.
  joint_origins:
    - {joint: waist,        position: [0.0,   0.0, 0.06566], axis: [0, 0, 1]}
    - {joint: shoulder,     position: [0.0,   0.0, 0.10457], axis: [0, 1, 0]}
    - {joint: elbow,        position: [0.05,  0.0, 0.30457], axis: [0, 1, 0]}
    - {joint: wrist_angle,  position: [0.25,  0.0, 0.30457], axis: [0, 1, 0]}
    - {joint: wrist_rotate, position: [0.315, 0.0, 0.30457], axis: [1, 0, 0]}
  # Tool point at home in the base frame [m] (product-of-exponentials M).
  home_tool_position: [0.408575, 0.0, 0.30457]

# The arm's links as boxes [m], for the twin's camera and the host's arm mask. Along a link
# the box runs between its joints (joint_origins above), past each end by overhang; half_y
# is across the arm, half_z in the arm's plane (at home). The fingers' inner faces sit at
# the finger offset (gripper above).
link_solids:
  base:      {half_x: 0.050, half_y: 0.050, top_below_shoulder: 0.039}
  shoulder:  {half_x: 0.028, half_y: 0.042, top_above_axis: 0.020}
  upper_arm: {overhang: 0.015, half_y: 0.020, half_z: 0.016}
  forearm:   {overhang: 0.012, half_y: 0.017, half_z: 0.016}
  wrist:     {behind_axis: 0.020, past_axis: 0.065, half_y: 0.017, half_z: 0.019}
  gripper:   {half_y: 0.030, half_z: 0.022}
  finger:    {length: 0.044, thickness: 0.010, height: 0.024}

# world = Rz(+90 deg) * base, origin at the arm's base: +x right, +y over the board, +z up.
world_from_base:
  translation: [0.0, 0.0, 0.0]   # [m]
  rpy: [0.0, 0.0, 1.5707963267948966]  # [rad] roll, pitch, yaw

# armlab-controller on the companion computer.
controller:
  rate: 200                   # [Hz] control loop (the vendor driver reads at 100 Hz)
  watchdog_timeout: 0.5       # [s] commanding client silent this long while moving: stop
  path_tolerance: 0.15        # [rad] |commanded - measured| during a trajectory before abort
  goal_tolerance: 0.02        # [rad] |goal - measured| at the end
  goal_time_tolerance: 1.0    # [s] allowed after the end to get within goal_tolerance
  emergency_stop: hold        # hold | torque_off
  read_timeout: 0.0015        # [s] wait for a bus reply beyond its wire time (U2D2 latency timer 1 ms)
  fast_read_failures_to_fallback: 10  # consecutive Fast Sync Read failures before Sync Read (retried every 10 s)
  read_failures_to_fault: 25  # consecutive cycles in which a servo did not answer before the fault state
  read_silence_to_fault: 0.1  # [s] ... and for at least this long (25 cycles are 12.5 ms at 2 kHz)
  gripper_effort: 0.35        # [0..1] default share of full PWM for open/close
