name: TRICLOPS
description: Four-axis active stereo head (pan, tilt, two vergence), reconstructed from the paper.
units: {length: in, angle: deg}
joints:
  - {name: pan,          type: revolute, min: -97.3, max: 96.3}
  - {name: tilt,         type: revolute, min: -65.3, max: 27.5}
  - {name: verge_left,   type: revolute, min: -44,   max: 44}
  - {name: verge_right,  type: revolute, min: -44,   max: 44}
links:
  - {name: "1",  parent: base, joint: pan,         theta: 0, d: 0,    r: 0, alpha: 90}
  - {name: "2L", parent: "1",  joint: tilt,        theta: 0, d: -5.5, r: 0, alpha: -90}
  - {name: "2R", parent: "1",  joint: tilt,        theta: 0, d: 5.5,  r: 0, alpha: -90}
  - {name: "3L", parent: "2L", joint: verge_left,  theta: 0, d: 0,    r: 0, alpha: 0}
  - {name: "3R", parent: "2R", joint: verge_right, theta: 0, d: 0,    r: 0, alpha: 0}
cameras:
  - name: left
    link: "3L"
    focal_length: 0.59
    mount:
      rotation: {matrix: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]}
      translation: [0, 0, 0]
  - name: right
    link: "3R"
    focal_length: 0.59
    mount:
      rotation: {matrix: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]}
      translation: [0, 0, 0]
study:
  image_points: [[-0.2, 0.2]]
  axes:
    - {name: tilt, joints: {tilt: 1}, step: 0.5}
    - {name: vergence, joints: {verge_left: -1, verge_right: 1}, min: -44, max: 44, step: 0.5}
  fixed: {pan: 0}
as_built:
  source: "fuzz seed (hand-written)"
  link_errors:
    "1":
      dtheta: {value: 0.01, sigma: 0.001, determined: true}
      dd: {value: -0.002, sigma: 0.0005, determined: true}
      dr: {value: 0.003, sigma: 0.0005, determined: false}
      dalpha: {value: 0.02, sigma: 0.002, determined: true}
    "2L":
      dtheta: {value: 0.01, sigma: 0.001, determined: true}
      dd: {value: -0.002, 
























































































































sigma: 0.0005, determined: true}
      dr: {value: 0.003, sigma: 0.0005, determined: true}
      dalpha: {value: 0.02, sigma: 0.002, determined: true}
    "2R":
      dtheta: {value: 0.01, sigma: 0.001, determined: true}
      dd: {value: -0.002, sigma: 0.0005, determined: true}
      dr: {value: 0.003, sigma: 0.0005, determined: true}
      dalpha: {value: 0.02, sigma: 0.002, determined: true}
    "3L":
      dtheta: {value: 0.01, sigma: 0.001, determined: true}
      dd: {value: -0.002, sigma: 0.0005, determined: true}
      dr: {value: 0.003, sigma: 0.0005, determined: true}
      dalpha: {value: 0.02, sigma: 0.002, determined: true}
    "3R":
      dtheta: {value: 0.01, sigma: 0.001, determined: true}
      dd: {value: -0.002, sigma: 0.0005, determined: true}
      dr: {value: 0.003, sigma: 0.0005, determined: true}
      dalpha: {value: 0.02, sigma: 0.002, determined: true}
  mounts:
    left:
      rotation: {rpy: [0.1, 90, -90]}
      translation: [0.01, 0, 0]
  targets:
    - name: "board"
      link: "2L"
      pose:
        rotation: {rpy: [0, 90, 0]}
        translation: [5, 0, 0.5]
      sigma: {tx: 0.01, rz: 0.001}
    - name: "boar"
      link: "base"
      pose:
        rotation: {matrix: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]}
        translation: [40, 0, 2]
      sigma: {}
