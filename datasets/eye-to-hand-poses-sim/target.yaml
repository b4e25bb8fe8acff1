# An OpenCV chessboard: 7 x 10 squares of 25 mm (6 x 9 = 54 inner corners; 250 x 175 mm; the printed
# page with margins and caption is 280 x 238 mm: A3, or A4 with square_size 21).
# rows + cols must be odd so the board's orientation shows in an image. Target frame: origin at the
# top-left corner of the top-left (black) square, x right, y down, z into the board; inner corner
# ids row-major from the top left (docs/capture.md).
description: chessboard, 7 x 10 squares of 25 mm
kind: chessboard
rows: 7
cols: 10
units: {length: mm}
square_size: 25
