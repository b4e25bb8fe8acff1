# How datasets/eye-to-hand-poses-sim was made. Regenerate it exactly (same bytes) with
#   avs simulate --sim_config=datasets/eye-to-hand-poses-sim/simulation.yaml --seed=1 --out=datasets/eye-to-hand-poses-sim
# (docs/capture.md, docs/pose-measurements.md). Lengths in mm, angles in deg.
# The capture of datasets/eye-to-hand-sim (the same head, board, errors and seed: the same 20
# images, byte for byte) plus a laser tracker measuring a 6-DOF probe on the tilt link in every
# frame, written as poses.yaml.
description: a two-axis positioner carrying a 7 x 10 chessboard before one static camera, and a laser tracker measuring a probe on the tilt link (20 frames)
units: {length: mm, angle: deg}
head: ../heads/eye-to-hand-positioner.yaml   # the camera on link: base, the board on link: tilt
target: ../targets/chessboard-7x10.yaml
as_built:
  # Each link error drawn uniformly within plan "build" (0.3 deg, 0.5 mm).
  plan_file: ../plans/eye-to-hand-positioner.yaml
  plan: build
  # The static camera's pose: the head file's, offset by up to 1 deg and 3 mm per axis.
  mount_rotation: 1
  mount_translation: 3
  # The board's mount on the tilt link: the head file's, offset by up to 1 deg and 2 mm per axis.
  target_mount_rotation: 1
  target_mount_translation: 2
cameras:
  - name: cam
    image_size: [640, 480]
    intrinsics: {fx: 905.2, fy: 903.6, cx: 321.4, cy: 238.2, k1: -0.16, k2: 0.09, p1: 0.0006, p2: -0.0004, k3: 0}
frames: 20
# Joint configurations drawn uniformly over the joint ranges; one is kept when the camera sees
# the whole board (all 54 inner corners); thinned to 20 by farthest-point sampling.
selection: {candidates: 20000, min_tags: 54, min_tag_px: 15, max_tilt: 70}
encoder_noise_sigma: 0.01
render: {supersample: 4, blur_sigma_px: 0.7, noise_sigma: 0.3, lighting: 0.25, black: 25, white: 230, background: 90}
image: {format: png}
pose_measurements:
  # A laser tracker on a tripod about 2.4 m from the positioner, its pose unknown
  # (estimated: it absorbs the pan link's dtheta and dd, as the static camera's pose does).
  device:
    name: tracker
    base_from_device: {rotation: {rpy: [0, 0, 160]}, translation: [2200, -600, 900]}
  # A 6-DOF probe on the tilt link whose offset on the link was measured (on a CMM): known, so
  # the tilt link's four errors, which the board's mount absorbs in the images, are measured.
  tool:
    name: probe
    link: tilt
    link_from_tool: {rotation: {rpy: [0, 90, 0]}, translation: [60, -40, 25]}
    known: true
  # A tracker's 6-DOF probe: 0.02 mm per axis, 0.005 deg per axis.
  sigma: {position: 0.02, angle: 0.005}
