cam0:
  cam_overlaps: [1]
  camera_model: pinhole
  distortion_coeffs: [-0.16, 0.09, 0.0006, -0.0004]
  distortion_model: radtan
  intrinsics: [905.2, 903.6, 321.4, 238.2]
  resolution: [640, 480]
  rostopic: /cam0/image_raw
cam1:
  T_cn_cnm1:
  - [0.99995000041666526, -0.0099998333341666645, 0.0, -0.2794]
  - [0.0099998333341666645, 0.99995000041666526, 0.0, 0.0011]
  - [0.0, 0.0, 1.0, 0.0003]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [0]
  camera_model: pinhole
  distortion_coeffs: [-0.14, 0.07, -0.0003, 0.0005]
  distortion_model: radtan
  intrinsics: [898.6, 897.9, 317.1, 243.6]
  resolution: [640, 480]
  rostopic: /cam1/image_raw
