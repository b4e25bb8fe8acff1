# A plain pan-tilt head with two parallel cameras 120 mm apart (no vergence): the rig the paper's
# image-point study cannot triangulate (the same (u, v) in both cameras gives parallel rays), so
# its study uses task-space points: distances along the cyclopean ray. See docs/head-files.md.
name: parallel-pan-tilt
description: Pan-tilt head, two parallel cameras, 120 mm baseline along the tilt axis.
units: {length: mm, angle: deg}

joints:
  - {name: pan,  type: revolute, min: -90, max: 90}
  - {name: tilt, type: revolute, min: -45, max: 45}

links:
  - {name: pan,   parent: base, joint: pan,  theta: 0, d: 0,   r: 0, alpha: 90}
  - {name: left,  parent: pan,  joint: tilt, theta: 0, d: -60, r: 0, alpha: -90}
  - {name: right, parent: pan,  joint: tilt, theta: 0, d: 60,  r: 0, alpha: -90}

cameras:
  - name: left
    link: left
    focal_length: 8
    mount:
      # Columns are the camera's x, y, z axes in the link frame: the optical axis z_c = x of the link.
      rotation: {matrix: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]}
      translation: [0, 0, 0]
  - name: right
    link: right
    focal_length: 8
    mount:
      rotation: {matrix: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]}
      translation: [0, 0, 0]

study:
  gaze_distances: [300, 600, 1200, 2400]
  field_of_view: [30, 22.5]
  metric: absolute
  axes:
    - {name: pan,  joints: {pan: 1},  min: -30, max: 30, step: 10}
    - {name: tilt, joints: {tilt: 1}, min: -30, max: 30, step: 10}
