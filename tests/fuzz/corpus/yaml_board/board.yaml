# The armlab board, in the world frame (origin at the arm's base, +x right, +y away from
# the arm over the board, +z up; metres). See ARCHITECTURE.md.
board:
  x: [-0.500, 0.500]        # [m] extent left..right
  y: [-0.175, 0.475]        # [m] extent near..far
  grid: 0.050               # [m] grid line spacing, lines through the origin
  grid_line_width: 0.002    # [m]
  surface_bgr: [70, 72, 74] # dark grey mat
  grid_bgr: [150, 150, 150]
  # The arm's base plate: blocks cannot lie there; the twin draws it.
  base_plate: {x: [-0.060, 0.060], y: [-0.060, 0.060]}
tags:
  family: tagStandard41h12
  # size: edge of the square whose corners libapriltag reports. tagStandard41h12 has a
  # reversed border (libapriltag's tagStandard41h12.c: width_at_border 5, total_width 9,
  # reversed_border true): from the outside in, a ring of data bits, a black ring, a white
  # ring, 3 x 3 data bits. The reported square is the white ring's outer edge (the black
  # ring's inner edge): 5 of the 9 cells. The printed tag is 9/5 of it (72 mm here), and the
  # twin's camera adds one cell of white paper around that.
  size: 0.040               # [m]
  list:
    - {id: 1, x: -0.250, y: -0.025}
    - {id: 2, x:  0.250, y: -0.025}
    - {id: 3, x:  0.250, y:  0.275}
    - {id: 4, x: -0.250, y:  0.275}
