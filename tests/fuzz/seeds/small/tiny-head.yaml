name: T
units: {length: mm, angle: deg}
joints:
  - {name: pan, type: revolute, min: -90, max: 90}
  - {name: slide, type: prismatic, min: -4, max: 4}
links:
  - {name: "1", parent: base, joint: pan, theta: 0, d: 0, r: 0, alpha: 90}
  - {name: "2", parent: "1", joint: slide, theta: 0, d: -140, r: 0, alpha: -90}
cameras:
  - {name: left, link: "2", focal_length: 15, mount: {rotation: {matrix: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]}, translation: [0, 0, 0]}}
  - {name: right, link: "1", focal_length: 15, mount: {rotation: {rpy: [0, 90, 0]}, translation: [0, 140, 0]}}
