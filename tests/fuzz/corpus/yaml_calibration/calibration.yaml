calibration:
  intrinsics:
    width: 640
    height: 480
    fx: 604.1
    fy: 604.2
    cx: 319.5
    cy: 239.5
    distortion: [0.1, -0.2, 0.001, 0.0, 0.05]
  world_from_camera: [1, 0, 0, 0.1, 0, -1, 0, 0.2, 0, 0, -1, 1.0, 0, 0, 0, 1]
  reprojection_rms_px: 0.4
  tags_used: [0, 1, 2, 3]
