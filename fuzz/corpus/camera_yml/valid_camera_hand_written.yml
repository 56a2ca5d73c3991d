# hand-written, no %YAML directive, four distortion coefficients
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
  rows: 3
  cols: 3
  dt: f
  data: [ 500, 0, 320, 0, 500.5, 240, 0, 0, 1 ]
distortion_coefficients: !!opencv-matrix
  rows: 4
  cols: 1
  dt: d
  data: [ 0.1, -0.01, 0, 0 ]
rms_reprojection_error_px: 0.25
