# A two-axis positioner (azimuth, elevation) for the pose-measurement example of issue 13
# (docs/pose-measurements.md): skewed, non-intersecting axes (alpha 88 deg, a 6 mm offset), a tool
# arm on the elevation link, and a static camera 1.2 m ahead looking back at the positioner (the
# sensor of an eye-to-hand capture; the pose example does not use it).
name: positioner
description: Two-axis positioner with skewed axes and a static camera (issue 13 pose example).
units: {length: mm, angle: deg}
joints:
  - {name: azimuth,   type: revolute, min: -90, max: 90}
  - {name: elevation, type: revolute, min: -50, max: 50}
links:
  - {name: az, parent: base, joint: azimuth,   theta: 0, d: 250, r: 6,   alpha: 88}
  - {name: el, parent: az,   joint: elevation, theta: 2, d: 15,  r: 180, alpha: 1.5}
cameras:
  - name: cam
    link: base
    focal_length: 12
    # Columns are the camera's x, y, z axes in the base frame: z_c = −x0 (looking back), y_c down.
    mount: {rotation: {matrix: [[0, 0, -1], [1, 0, 0], [0, -1, 0]]}, translation: [1200, 0, 300]}
