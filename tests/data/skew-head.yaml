# A skewed stereo head for before/after comparisons (design-speed): non-intersecting axes, α off
# ±90°, a fixed offset link, a prismatic slide, cameras on different links.
name: skew-head
description: skewed pan/tilt/slide/vergence head
units: {length: mm, angle: deg}
joints:
  - {name: pan,   type: revolute, min: -60, max: 60}
  - {name: tilt,  type: revolute, min: -40, max: 30}
  - {name: slide, type: prismatic, min: -20, max: 20}
  - {name: verge, type: revolute, min: -20, max: 20}
links:
  - {name: "1",   parent: base, joint: pan,   theta: 3.1, d: 12.4, r: 1.7, alpha: 87.3}
  - {name: "off", parent: "1",  joint: none,  theta: 11.2, d: 4.2, r: 22.5, alpha: 37.9}
  - {name: "2",   parent: "off", joint: tilt, theta: -4.4, d: 3.3, r: 2.1, alpha: -93.1}
  - {name: "3",   parent: "2",  joint: slide, theta: 1.9, d: 0.5, r: 60.2, alpha: 2.7}
  - {name: "4",   parent: "3",  joint: verge, theta: 0.8, d: 1.2, r: 3.4, alpha: -1.6}
cameras:
  - name: left
    link: "2"
    focal_length: 6
    mount:
      rotation: {matrix: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]}
      translation: [0, -60, 0]
  - name: right
    link: "4"
    focal_length: 6
    mount:
      rotation: {matrix: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]}
      translation: [0, 0, 0]
study:
  gaze_distances: [400, 900]
  axes:
    - {name: tilt, joints: {tilt: 1}, min: -30, max: 20, step: 2}
    - {name: verge, joints: {verge: 1}, min: -10, max: 10, step: 1}
  fixed: {pan: 5, slide: 3}
