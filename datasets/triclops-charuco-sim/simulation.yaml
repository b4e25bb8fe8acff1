# How datasets/triclops-charuco-sim was made (the ChArUco example of docs/capture.md). Regenerate it
# exactly (same bytes) with
#   avs simulate --sim_config=datasets/triclops-charuco-sim/simulation.yaml --seed=1 --out=datasets/triclops-charuco-sim
# Lengths in mm, angles in deg. The same head, errors and board pose as datasets/triclops-sim.
description: TRICLOPS as built (errors within Table 1 plan 1), 7x10 ChArUco board (DICT_4X4_50) about 1 m ahead
units: {length: mm, angle: deg}
head: ../heads/triclops.yaml
target: ../targets/triclops-charuco-7x10.yaml
as_built:
  # Each link error drawn uniformly within plan 1's tolerances (0.8 deg, 0.005 in).
  plan_file: ../plans/triclops-table1.yaml
  plan: "1"
  # Camera mounts: nominal, then offset by up to these per axis (uniform).
  mount_rotation: 0.3
  mount_translation: 0.5
# The board: its centre about 0.95 m ahead, turned 15 deg about its vertical axis and 8 deg
# about its horizontal one.
base_from_target:
  rotation: {matrix: [[-0.258819045103, -0.134430892542, 0.956525502547],
                      [-0.965925826289, 0.036020649094, -0.256300235947],
                      [0.0, -0.990268068742, -0.13917310096]]}
  translation: [1022.446081, 159.71392, 108.54021]
# OpenCV pinhole + radial-tangential distortion, px.
cameras:
  - name: left
    image_size: [640, 480]
    intrinsics: {fx: 905.2, fy: 903.6, cx: 321.4, cy: 238.2, k1: -0.16, k2: 0.09, p1: 0.0006, p2: -0.0004, k3: 0}
  - name: right
    image_size: [640, 480]
    intrinsics: {fx: 898.6, fy: 897.9, cx: 317.1, cy: 243.6, k1: -0.14, k2: 0.07, p1: -0.0003, p2: 0.0005, k3: 0}
frames: 16
# Joint configurations are drawn uniformly over the joint ranges; one is kept when each camera
# sees at least min_tags tags whole, each edge at least min_tag_px long, tilted at most max_tilt.
# The kept ones are thinned to `frames` by farthest-point sampling (extremes first).
selection: {candidates: 100000, min_tags: 40, min_tag_px: 20, max_tilt: 60}
encoder_noise_sigma: 0.01
render: {supersample: 4, blur_sigma_px: 0.7, noise_sigma: 0.3, lighting: 0.25, black: 25, white: 230, background: 90}
image: {format: png}
