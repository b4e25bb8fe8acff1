# Two cameras on the base, 120 mm apart, the right one turned 2 deg towards the left one's axis,
# and a chessboard moved by hand before them: the arrangement of `avs calibrate` for a stereo rig
# (intrinsics of both, right_from_left). datasets/stereo-rig-sim is rendered from it.
name: stereo-rig
description: Two static cameras (120 mm baseline); the target is moved by hand between frames.
units: {length: mm, angle: deg}
joints: []
links: []
cameras:
  - name: left
    link: base             # the reference camera: base_from_left = identity
    focal_length: 4
    mount: {rotation: {rpy: [0, 0, 0]}, translation: [0, 0, 0]}
  - name: right
    link: base
    focal_length: 4
    mount: {rotation: {rpy: [0, -2, 0]}, translation: [120, 0, 0]}
targets:
  - name: board
    link: moving
