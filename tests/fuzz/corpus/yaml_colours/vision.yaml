# The block detector's colour model (armlab/host/vision/colour_model.hpp): each block colour's
# hue centre and tolerance [deg], in OpenCV's HSV of the colour frame after the white balance
# on the board's mat, and the least saturation and value (0..255) of a paint pixel, below which
# a pixel is the board, a tag, the table or a shadow. A pixel takes the colour whose centre is
# nearest among those within their tolerance.
#
# These are the twin's paints under its default light (~5000 K). For a real camera under real
# light, learn them from a frame whose blocks' colours are known:
#   armlab-host calibrate-colours --folder FRAMES --out config/vision.yaml
# (README.md, armlab-host; --region COLOUR:x,y,w,h marks a block's pixels by hand).
colours:
  red: {hue: 356, tolerance: 40}
  orange: {hue: 24, tolerance: 40}
  yellow: {hue: 54, tolerance: 40}
  green: {hue: 136, tolerance: 40}
  blue: {hue: 214, tolerance: 40}
  violet: {hue: 280, tolerance: 40}
min_saturation: 90
min_value: 40
