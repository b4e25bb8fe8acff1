format: avs-dataset-1
description: "TRICLOPS as built (errors within Table 1 plan 1), 6x8 tag36h11 board about 1 m ahead"
head: "head.yaml"
target: "target.yaml"
units: {length: mm, angle: deg}
cameras:
  - name: "left"
    image_size: [640, 480]
    intrinsics: {fx: 905.2, fy: 903.6, cx: 321.4, cy: 238.2, k1: -0.16, k2: 0.09, p1: 6e-04, p2: -4e-04, k3: 0}
  - name: "right"
    image_size: [640, 480]
    intrinsics: {fx: 898.6, fy: 897.9, cx: 317.1, cy: 243.6, k1: -0.14, k2: 0.07, p1: -3e-04, p2: 5e-04, k3: 0}
frames:
  - id: "f000"
    joints: {pan: -41.9352, tilt: -7.91728, verge_left: 32.7441, verge_right: 41.9951}
    images: {"left": "images/f000-left.png", "right": "images/f000-right.png"}
  - id: "f001"
    joints: {pan: 57.8104, tilt: -5.16158, verge_left: -43.5112, verge_right: -42.1994}
    images: {"left": "images/f001-left.png", "right": "images/f001-right.png"}
ground_truth:
  link_errors:
    "1": {dtheta: 0.226391, dd: 0.0188419, dr: 0.109761, dalpha: -0.733114}
    "2L": {dtheta: -0.341127, dd: -0.0959016, dr: -0.0819249, dalpha: 0.571334}
    "2R": {dtheta: 0.700519, dd: -0.0766583, dr: 0.0467733, dalpha: -0.115049}
    "3L": {dtheta: 0.0101649, dd: 0.00971696, dr: -0.0321514, dalpha: -0.221907}
    "3R": {dtheta: 0.194789, dd: 0.112267, dr: -0.0230593, dalpha: -0.627372}
  mounts:
    "left":
      rotation: {matrix: [[-0.00220423, 0.00505605, 0.999985], [-0.999991, 0.00354023, -0.00222214], [-0.00355141, -0.999981, 0.0050482]]}
      translation: [0.198609, 0.143647, 0.18534]
    "right":
      rotation: {matrix: [[-0.00225309, -0.00386743, 0.99999], [-0.999997, 0.00108272, -0.00224891], [-0.00107401, -0.999992, -0.00386986]]}
      translation: [0.010903, -0.222649, 0.423051]
  base_from_target:
    rotation: {matrix: [[-0.258819, -0.134431, 0.956526], [-0.965926, 0.0360206, -0.2563], [1.86351e-13, -0.990268, -0.139173]]}
    translation: [1022.45, 159.71392, 108.54021]
  pixel_noise_sigma: 0.3
  encoder_noise_sigma: 0.01
  frames:
    - id: "f000"
      true_joints: {pan: -41.9386, tilt: -7.91111, verge_left: 32.73, verge_right: 42.0023}
      corners:
        "left":
          - [0, 0, 108.109, 77.202]
          - [0, 1, 146.712, 73.4992]
        "right":
          - [0, 0, 101.745, 107.422]
          - [0, 1, 130.742, 104.762]
    - id: "f001"
      true_joints: {pan: 57.7998, tilt: -5.16703, verge_left: -43.5116, verge_right: -42.1867}
      corners:
        "left":
          - [0, 0, 485.637, 136.325]
          - [0, 1, 516.621, 137.692]
        "right":
          - [0, 0, 342.702, 134.162]
          - [0, 1, 377.199, 135.271]
