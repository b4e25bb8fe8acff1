%YAML:1.RxÀ	ZŠPÊ0
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   : [ -1.6e-0OOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOOO1, 9.00000000"?>
<opencv_storage>
<image_width>640</image_width>
<image_height>480</image_height>
<camera_name>left</camera_name>
<camera_matrix type_id="opencv-matrix">
  <rows>3</rows><cols>3</cols><dt>d</dt>
  <data>905.2 0. 321.4 0. 903.6 2000000000e-02, 5.9999999999999995e-04,
       -4gaze_distances: .0000000000000002e-04, 0. ]
