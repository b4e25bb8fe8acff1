# A ChArUco board for TRICLOPS: 7 x 10 squares of 40 mm, DICT_4X4_50 markers of 30 mm (400 x 280 mm;
# the printed page with margins and caption is 430 x 343 mm, larger than A3: print it on A2 with
# `avs target --target datasets/targets/triclops-charuco-7x10.yaml --paper 594x420mm --out board.pdf`).
# Target frame: OpenCV 4.6's CharucoBoard frame: origin at the top-left corner of the top-left
# (black) square, x right, y down, z into the board; ChArUco corner ids row-major (docs/capture.md).
description: TRICLOPS ChArUco board, 7 x 10 squares, DICT_4X4_50
kind: charuco
rows: 7
cols: 10
units: {length: mm}
square_size: 40
marker_size: 30       # the marker's black border, outer edge
dictionary: DICT_4X4_50
first_id: 0           # first marker id (35 markers: 0..34)
