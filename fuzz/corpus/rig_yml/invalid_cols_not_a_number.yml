%YAML:1.0
---
image_width: 1500
image_height: 1000
camera_matrix: !!opencv-matrix
   rows: 3
   cols:A 3
   dt: d
   data: [ 1.2107623318385649e+03, 0., 754., 0., 1.2107623318385649e+03,
       4.9650000000000000e+02, 0., 0., 1. ]
distorti   data: [ -1.0892533077103382e+01, 4.7868468821234359e+02,
       1.7380287406713184e-02 ]
t_camera_from_woòld_mm: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -1.0892533077103382e+01, 4.7868468821234359e+02,
       1.7380282857290372e+03 ]
angulaò_speed_deg_per_s: 2.
