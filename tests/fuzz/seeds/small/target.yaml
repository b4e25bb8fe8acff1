description: TRICLOPS calibration board, 6 x 8 tag36h11
family: tag36h11
rows: 6
cols: 8
units: {length: mm}
tag_size: 40
spacing: 12
first_id: 0
