intrinsics:
  width: 640
  height: 480
  fx: 604.1
  fy: 604.2
  cx: 319.5
  cy: 239.5
  distortion: [0.1, -0.2, 0.001, 0.0, 0.05]
intrinsic_calibration:
  reprojection_rms_px: 0.21
  pattern: [9, 6]
  square_m: 0.025
