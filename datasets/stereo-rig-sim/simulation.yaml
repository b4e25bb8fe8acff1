# How datasets/stereo-rig-sim was made. Regenerate it exactly (same bytes) with
#   avs simulate --sim_config=datasets/stereo-rig-sim/simulation.yaml --seed=1 --out=datasets/stereo-rig-sim
# (docs/capture.md). Lengths in mm, angles in deg.
description: two static cameras 120 mm apart, a 7 x 10 chessboard moved by hand (15 poses)
units: {length: mm, angle: deg}
head: ../heads/stereo-rig.yaml      # no joints, no links; the board is `link: moving`
target: ../targets/chessboard-7x10.yaml
# The as-built rig: each camera's pose is the head file's, offset by up to 1 deg and 3 mm per
# axis (uniform). The left camera is the reference of avs calibrate, so what is measured is
# right_from_left.
as_built: {mount_rotation: 1, mount_translation: 3}
cameras:
  - name: left
    image_size: [640, 480]
    intrinsics: {fx: 620.5, fy: 618.2, cx: 322.4, cy: 238.7, k1: -0.21, k2: 0.09, p1: 0.0007, p2: -0.0005, k3: 0}
  - name: right
    image_size: [640, 480]
    intrinsics: {fx: 615.1, fy: 616.9, cx: 316.2, cy: 243.5, k1: -0.19, k2: 0.07, p1: -0.0004, p2: 0.0006, k3: 0}
# The board drawn in the left camera's view, 500 to 850 mm deep; both cameras must see it whole.
moving_target: {camera: left, distance: [500, 850], max_tilt: 40, max_roll: 20, centre_within: 0.3}
frames: 15
selection: {candidates: 40000, min_tags: 54, min_tag_px: 15, max_tilt: 70}
render: {supersample: 4, blur_sigma_px: 0.7, noise_sigma: 0.3, lighting: 0.25, black: 25, white: 230, background: 90}
image: {format: png}
