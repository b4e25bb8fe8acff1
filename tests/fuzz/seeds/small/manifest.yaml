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
      rotation: {matrix: [[-0.002204226787511027, 0.005056051625386764, 0.9999847887474242], [-0.9999912644099873, 0.0035402250718634927, -0.002222140894564753], [-0.003551406479687552, -0.9999809513927763, 0.005048203998855461]]}
      translation: [0.198609, 0.143647, 0.18534]
    "right":
      rotation: {matrix: [[-0.002253086624618891, -0.003867429858555326, 0.9999899832433079], [-0.999996885043071, 0.001082721781114452, -0.0022489147826385072], [-0.0010740134155740827, -0.9999919353173974, -0.0038698572776411037]]}
      translation: [0.010903, -0.222649, 0.423051]
  base_from_target:
    rotation: {matrix: [[-0.25881904510261333, -0.1344308925419609, 0.9565255025468706], [-0.9659258262890444, 0.036020649094236024, -0.2563002359473331], [1.8635093468333253e-13, -0.9902680687415923, -0.13917310095991375]]}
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
