# The calibration board of datasets/triclops-sim: 6 x 8 tag36h11 tags, 40 mm squares, 12 mm gaps
# (404 x 300 mm of tags; print with `avs target --target datasets/targets/triclops-6x8.yaml
# --out board.pdf`, A3 landscape). Target frame: origin at the top-left corner of tag 0's
# detection square, x right, y down, z into the board (docs/capture.md).
description: TRICLOPS calibration board, 6 x 8 tag36h11
family: tag36h11
rows: 6
cols: 8
units: {length: mm}
tag_size: 40    # edge of the detection square (the outer edge of the black border)
spacing: 12     # gap between neighbouring squares, edge to edge (pitch 52 mm)
first_id: 0
