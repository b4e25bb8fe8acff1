units: {length: mm, angle: deg}
devices:
  tracker: {link: base, pose: {rotation: {rpy: [0, 0, 180]}, translation: [2500, 0, 800]}}
  camera: {link: base}
tools:
  nest: {link: 3L, pose: {rotation: {axis_angle: [0, 0, 1, 0]}, translation: [0, 0, 50]}}
sigma: {position: 0.02, angle: 0.005}
frames:
  - id: f000
    joints: {pan: 10, tilt: -5, verge_left: 2, verge_right: -2}
    device: tracker
    position: [2412.3, -20.5, 103.2]
    quaternion: {w: 0.99985, x: 0.01, y: 0, z: 0.014}
  - id: f001
    joints: {pan: 0, tilt: 0, verge_left: 0, verge_right: 0}
    device: camera
    tool: nest
    position: [2400, 0, 100]
    rotation_vector: [0, 0, 179]
    sigma: {position: 0.05, angle: 0.01}
