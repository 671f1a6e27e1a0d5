%YAML:1.0
---
image_width: 1360
image_height: 1024
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 2600., 0., 684., 0., 2598., 506., 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -0.1, 0.2, 0.001, -0.002, 0. ]
distortion_model: plumb_bob
