# A two-axis positioner (pan about the base z axis, tilt about a nearly horizontal axis, both
# slightly skew) carrying a chessboard before one static camera 850 mm away: the eye-to-hand
# arrangement of `avs identify` (docs/arrangements.md). datasets/eye-to-hand-sim is rendered
# from it.
name: eye-to-hand-positioner
description: Pan-tilt positioner carrying a chessboard; one static camera looks at it.
units: {length: mm, angle: deg}
joints:
  - {name: pan,  type: revolute, min: -35, max: 35}
  - {name: tilt, type: revolute, min: -25, max: 25}
links:
  - {name: pan,  parent: base, joint: pan,  theta: 0, d: 300, r: 3,  alpha: 89}
  - {name: tilt, parent: pan,  joint: tilt, theta: 0, d: 2,   r: 40, alpha: 1}
cameras:
  - name: cam
    link: base             # static: the mount is base_from_camera, 850 mm along x looking back
    focal_length: 8
    # Columns: the camera's x (base y), y (down, base -z) and optical axis z (base -x).
    mount: {rotation: {matrix: [[0, 0, -1], [1, 0, 0], [0, -1, 0]]}, translation: [1000, 0, 300]}
targets:
  - name: board
    link: tilt             # carried by the tilt link (eye-to-hand)
    # The board (datasets/targets/chessboard-7x10.yaml) facing the camera, its inner corners'
    # centre about 150 mm in front of the tilt axis at (150, 0, 300) in the base at zero joints.
    mount: {rotation: {matrix: [[0, 0, -1], [0, -1, 0], [-1, 0, 0]]}, translation: [107, 87.465, 123]}
