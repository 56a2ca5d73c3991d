%YAML:1.0
---
image_width: 1500
image_height: 1000
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.2107623318385649e+03, 0., 754., 0., 1.2107623318385649e+03,
       4.9650000000000000e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -5.9999999999999998e-02, 4.0000000000000001e-02,
       5.0000000000000001e-04, -2.9999999999999997e-04, 0. ]
