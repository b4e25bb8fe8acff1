description: TRICLOPS as built (errors within Table 1 plan 1), 6x8 tag36h11 board about 1 m ahead
units: {length: mm, angle: deg}
head: ../heads/triclops.yaml
target: ../targets/triclops-6x8.yaml
as_built:
  plan_file: ../plans/triclops-table1.yaml
  plan: "1"
  mount_rotation: 0.3
  mount_translation: 0.5
base_from_target:
  rotation: {matrix: [[-0.258819045103, -0.134430892542, 0.956525502547],
                      [-0.965926, 0.0360206, -0.2563],
                      [0.0, -0.990268, -0.139173]]}
  translation: [1022.45, 159.71392, 108.54021]
cameras:
  - name: left
    image_size: [640, 480]
    intrinsics: {fx: 905.2, fy: 903.6, cx: 321.4, cy: 238.2, k1: -0.16, k2: 0.09, p1: 0.0006, p2: -0.0004, k3: 0}
  - name: right
    image_size: [640, 480]
    intrinsics: {fx: 898.6, fy: 897.9, cx: 317.1, cy: 243.6, k1: -0.14, k2: 0.07, p1: -0.0003, p2: 0.0005, k3: 0}
frames: 45
selection: {candidates: 200000, min_tags: 20, min_tag_px: 20, max_tilt: 60}
encoder_noise_sigma: 0.01
render: {supersample: 4, blur_sigma_px: 0.7, noise_sigma: 0.3, lighting: 0.25, black: 25, white: 230, background: 90}
image: {format: png}
