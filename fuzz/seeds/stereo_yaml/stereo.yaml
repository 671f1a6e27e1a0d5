%YAML:1.0
---
image_width: 1360
image_height: 1024
M1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 2600., 0., 684., 0., 2598., 506., 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.1, 0.2, 0.001, -0.002, 0. ]
M2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 2610., 0., 690., 0., 2608., 500., 0., 0., 1. ]
D2: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.1, 0.2, 0.001, -0.002, 0. ]
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 0.99, -0.141067359796659, 0., 0.141067359796659, 0.99, 0., 0., 0., 1. ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -250., 1.5, 3. ]
rms: 0.2
unit: mm
