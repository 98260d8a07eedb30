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

# The physics twin (armlab::hil_physics, MuJoCo): the links' inertials, the joints' friction,
# the servos' motors, the blocks' material. Facts: ../shared/RX200_DYNAMICS.md (Interbotix
# rx200 URDF inertials; ROBOTIS e-manual motor figures at 12 V).
dynamics:
  timestep: 0.001           # [s] MuJoCo step
  # MuJoCo's soft contact for every geom: solref's time constant [s] (at least 2 timesteps)
  # and solimp's impedance [d0, dwidth, width m]. Under MuJoCo's defaults (0.02 s; 0.9 0.95
  # 0.001) a 20-cube tower sinks 11 mm and tips over; at 2 ms and 0.004 s its tilt still
  # grows (doubling about every 10 s, over within a minute); at 1 ms and 0.002 s it stands.
  contact_time_constant: 0.002
  # Friction cones: pyramidal | elliptic; impratio (elliptic only: friction-to-normal
  # impedance); noslip_iterations (0 = off; each costs about a solver pass).
  cone: pyramidal
  impratio: 1
  noslip_iterations: 0
  contact_impedance: [0.95, 0.99, 0.0005]
  # Each link's inertial as the URDF gives it: mass [kg], centre of mass [m] in the link's
  # frame (the joint_origins frame of the joint that moves it, axes as the base at home),
  # inertia [kg m^2] about the centre of mass in the inertial frame turned by inertial_rpy
  # from the link frame; products [ixy, ixz, iyz]. `origin` [m]: where a part fixed to a
  # moving link (horn, bar, fingers) has its frame, in that link's frame.
  inertial_rpy: [0.0, 0.0, 1.5707963267948966]  # [rad] the URDF's rpy of every inertial
  links:
    base_link:         {mass: 0.766135, com: [-0.0354389, -0.00335861, 0.0253408], inertia: [3.353e-3, 1.357e-3, 4.111e-3], products: [-1.246e-4, 1.106e-5, 2.103e-4]}
    shoulder_link:     {mass: 0.257774, com: [-8.53644e-5, 1.73690e-5, 0.0132005], inertia: [2.663e-4, 4.428e-4, 4.711e-4], products: [9e-10, 5.11e-8, 4.416e-7]}
    upper_arm_link:    {mass: 0.297782, com: [0.0119513, -1.16923e-4, 0.13943], inertia: [1.710e-3, 1.631e-3, 1.478e-4], products: [-9.773e-7, 2.0936e-6, 2.132e-4]}
    forearm_link:      {mass: 0.258863, com: [0.114745, -9.38376e-5, 0.0], inertia: [1.055e-3, 6.421e-5, 1.076e-3], products: [-1.8286e-6, 0.0, 0.0]}
    wrist_link:        {mass: 0.084957, com: [0.04236, -1.0411e-5, 0.010577], inertia: [3.082e-5, 2.822e-5, 3.152e-5], products: [1.91e-8, 2.3e-9, 2.5481e-6]}
    gripper_link:      {mass: 0.072885, com: [0.02163, 0.0, 0.01141], inertia: [2.537e-5, 1.836e-5, 1.674e-5], products: [0.0, 0.0, 4.34e-7]}
    # The horn turns with the gripper joint; the bar and the fingers' carrier are fixed to the
    # gripper link (URDF: ee_arm 0.043 past the wrist_rotate joint, horn 0.0055 past it,
    # fingers 0.023 past the bar).
    gripper_prop_link: {mass: 0.00434, com: [8.46e-4, -1.933e-6, 4.2e-5], inertia: [5.923e-7, 1.1156e-6, 5.743e-7], products: [0.0, 3.195e-7, -4e-10], origin: [0.0485, 0.0, 0.0]}
    gripper_bar_link:  {mass: 0.034199, com: [0.009687, 5.66e-7, 0.004962], inertia: [7.4125e-6, 2.843e-5, 2.86e-5], products: [-8e-10, -6e-10, -1.3889e-6], origin: [0.043, 0.0, 0.0]}
    # Each finger (the left's products; the right's ixy has the other sign).
    finger_link:       {mass: 0.016246, com: [0.013816, 0.0, 0.0], inertia: [4.731e-6, 1.5506e-6, 3.7467e-6], products: [-4.56e-7, 0.0, 0.0], origin: [0.066, 0.0, 0.0]}
  # Joint dynamics in MuJoCo terms: armature [kg m^2] (the motor's rotor inertia seen
  # through the gear), friction [N m] (dry, MuJoCo frictionloss), damping [N m s/rad].
  # URDF defaults; starting values to randomise, not measurements. Fingers in [kg], [N],
  # [N s/m].
  joints:
    - {joint: waist,        armature: 0.005, friction: 0.1, damping: 0.1}
    - {joint: shoulder,     armature: 0.02,  friction: 0.1, damping: 0.1}
    - {joint: elbow,        armature: 0.01,  friction: 0.1, damping: 0.1}
    - {joint: wrist_angle,  armature: 0.005, friction: 0.1, damping: 0.1}
    - {joint: wrist_rotate, armature: 0.002, friction: 0.1, damping: 0.1}
    - {joint: gripper,      armature: 0.002, friction: 0.02, damping: 0.01}  # above 0.01 of full PWM (0.015 N m)
  fingers: {armature: 0.01, friction: 0.1, damping: 0.1}
  # The servos' DC motors at the output shaft (e-manual, 12 V): gear ratio, stall torque
  # [N m], stall current [A], no-load speed [rad/s]. overload_time [s]: how long the output
  # must stay saturated (at PWM Limit) before Overload Error (the e-manual names the rule,
  # "persistent load that exceeds maximum output", not the time: this is ours).
  motors:
    - {model: XM430-W350, gear_ratio: 353.5, stall_torque: 4.1, stall_current: 2.3, no_load_speed: 4.8171, overload_time: 1.5}  # 46 rpm
    - {model: XL430-W250, gear_ratio: 258.5, stall_torque: 1.5, stall_current: 1.4, no_load_speed: 6.3879, overload_time: 1.5}  # 61 rpm
  # Blocks are wood: density [kg/m^3]; friction coefficients (MuJoCo takes the larger of
  # two touching geoms'): sliding, torsional [m], rolling [m].
  blocks: {density: 650, friction: 0.5, torsional: 0.005, rolling: 0.0001}
  board_friction: 0.5       # the mat
  pad_friction: 1.0         # the course's rubber finger pads
