# The demo's scene (scripts/demo): three 25 mm cubes on the board. World frame, metres and
# radians; z (default 0) is the block's bottom.
blocks:
  - {id: 1, shape: cube, colour: red,   size: 0.025, x: -0.150, y: 0.200, yaw: 0.0}
  - {id: 2, shape: cube, colour: green, size: 0.025, x:  0.000, y: 0.275, yaw: 0.5236}
  - {id: 3, shape: cube, colour: blue,  size: 0.025, x:  0.200, y: 0.250, yaw: -0.3491}
