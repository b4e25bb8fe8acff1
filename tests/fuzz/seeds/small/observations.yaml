head: "head.yaml"
units: {length: mm, angle: rad}
cameras:
  "left": {width: 640, height: 480, fx: 500, fy: 500, cx: 319.5, cy: 239.5, k1: 0, k2: 0, p1: 0, p2: 0, k3: 0}
  "right": {width: 640, height: 480, fx: 500, fy: 500, cx: 319.5, cy: 239.5, k1: 0, k2: 0, p1: 0, p2: 0, k3: 0}
frames:
  - {id: "f000", joints: {"pan": 0, "tilt": 0.1, "verge_left": -0.2, "verge_right": 0.2}}
  - {id: "f001", joints: {"pan": 0.1, "tilt": 0, "verge_left": -0.1, "verge_right": 0.1}}
observations:
  - [0, "left", 0, 0, 0, 30, 0, 100.5, 200.25]
  - [0, "right", 1, 3, 40, 0, 0, 300, 210]
  - [1, "left", 2, 1, 80, 30, 0, 150, 220]
