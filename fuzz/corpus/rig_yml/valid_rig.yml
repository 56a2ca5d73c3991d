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
R_camera_from_world: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ -1.6018430995740263e-03, 9.9974120249174492e-01,
       2.2692777243965376e-02, 7.0394807090050512e-02,
       2.2749242632665506e-02, -9.9725976710904907e-01,
       -9.9751792226177016e-01, 0., -7.0413029806713184e-02 ]
t_camera_from_world_mm: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -1.0892533077103382e+01, 4.7868468821234359e+02,
       1.7380282857290372e+03 ]
angular_speed_deg_per_s: 2.
