# One camera on the base (a head with no joints and no links) and a chessboard moved by hand in
# front of it: the arrangement of `avs calibrate` for one camera (docs/arrangements.md).
# datasets/camera-sim is rendered from it.
name: camera
description: One static camera; the target is moved by hand between frames.
units: {length: mm, angle: deg}
joints: []
links: []
cameras:
  - name: cam
    link: base             # static: the mount is base_from_camera
    focal_length: 4
    mount: {rotation: {rpy: [0, 0, 0]}, translation: [0, 0, 0]}
targets:
  - name: board
    link: moving           # a new, unknown pose in every frame
