%YAML:1.0
---
image_width}: 640
image_igehht: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 9.0520000000000005e+02, 0., 3.2140000000000001e+02, 0.,
       9.0359999999999997e+02, 2.3820000000000002e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -1.6e-01, 9.0000000000000000e-02, 5.9999999999999995e-04,
       -4.0000000000000002e-04, 0. ]
