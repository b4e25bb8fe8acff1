# How datasets/camera-sim was made. Regenerate it exactly (same bytes) with
#   avs simulate --sim_config=datasets/camera-sim/simulation.yaml --seed=1 --out=datasets/camera-sim
# (docs/capture.md). Lengths in mm, angles in deg.
description: one static camera, a 7 x 10 chessboard moved by hand (16 poses)
units: {length: mm, angle: deg}
head: ../heads/camera.yaml          # no joints, no links; the board is `link: moving`
target: ../targets/chessboard-7x10.yaml
# OpenCV pinhole + radial-tangential distortion, px: the intrinsics avs calibrate estimates.
cameras:
  - name: cam
    image_size: [640, 480]
    intrinsics: {fx: 620.5, fy: 618.2, cx: 322.4, cy: 238.7, k1: -0.21, k2: 0.09, p1: 0.0007, p2: -0.0005, k3: 0}
# The board moved by hand: per candidate, its centre on the ray through a pixel within the
# central 40 % of the image, 380 to 650 mm deep, tilted up to 40 deg and turned up to 20 deg.
moving_target: {camera: cam, distance: [380, 650], max_tilt: 40, max_roll: 20, centre_within: 0.4}
frames: 16
# A chessboard is detected only whole: every one of its 54 inner corners in view (min_tags).
selection: {candidates: 20000, min_tags: 54, min_tag_px: 15, max_tilt: 70}
render: {supersample: 4, blur_sigma_px: 0.7, noise_sigma: 0.3, lighting: 0.25, black: 25, white: 230, background: 90}
image: {format: png}
