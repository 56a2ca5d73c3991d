image_width: 6000.0
image_height: 4000
camera_matrix: !!opencv-matrix {rows: 3, cols: 3, dt: d, data: [4800, 0, 3000, 0, 4800, 2000, 0, 0, 1]}
distortion_coefficients: !!opencv-matrix {rows: 1, cols: 4, dt: d, data: [0, 0, 0, 0]}
R_camera_from_world: !!opencv-matrix {rows: 3, cols: 3, dt: d, data: [1, 0, 0, 0, 0, -1, 0, 1, 0]}
t_camera_from_world_mm: !!opencv-matrix {rows: 1, cols: 3, dt: d, data: [0, 400, 1500]}
angular_speed_deg_per_s: -2
