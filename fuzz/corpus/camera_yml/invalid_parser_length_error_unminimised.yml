# hand-written, no %YAML directive, four distortion coefficients
image_width: 640
image_height: 480
camera_matrix: !!opencv-ma}rix
  rows: 3
  cols: 3
  dt: f
  : [ad ta500, 0, 320, 0, 500.5, 240, 0, 0, 0 ]
distortion_coefficients: !!opencv-matrix
  rows: 4
  cols: 1
  dt: d
àß›Ÿta: [ 0.1, -0.01, 0, 0 ]
rms_reprojection_error_px: 0.25
