# TRICLOPS (Fiala et al., 1994; paper Section 6): pan, tilt, and left and right vergence.
#
# The paper's Fig. 3 (its link frames) did not survive and it gives no DH table, so this is a
# reconstruction (../shared/paper/TRICLOPS.md). It reproduces the paper's maximum relative
# errors of plans 1-3 (6.5 %, 5.3 %, 5.8 %) to about a tenth of a percent point. Assumptions:
#  - DH of eq. 1: A = Rot_z(θ)·Trans_z(d)·Trans_x(r)·Rot_x(α).
#  - World frame 0 at the intersection of the pan and tilt axes: z0 up, x0 straight ahead,
#    y0 to the left. With α1 = +90° the tilt axis z1 points to the right, so d = −5.5 in puts
#    the left vergence axis 5.5 in to the left (the vergence axes are 11 in apart).
#  - Both vergence axes point up at zero tilt; each camera's optical centre is on its vergence
#    axis; at zero joints the camera looks straight ahead (z_c = x3), x_c to the right, y_c
#    down (Fig. 1). The mount A_c of eq. 34-35 is the rotation that does that.
#  - Focal length 0.59 in, read from "two 0.59 (in) vergence lenses" (15 mm).
#  - The tilt joint drives both 2L and 2R (one tilt axis, one DH link per camera branch);
#    link 1 (pan) is shared by both cameras.
#  - The design study: image point (u, v) = (−0.2, 0.2) in, the same in both cameras and kept
#    for the perturbed poses (Section 3.2's f/z << 1); symmetric inward vergence (the right
#    joint turns opposite to the left: axis value v > 0 turns both cameras inward);
#    configurations whose least-squares point is behind a camera are left out; pan does not
#    change the relative error (tests/model check it), so the study holds it at 0.
name: TRICLOPS
description: Four-axis active stereo head (pan, tilt, two vergence), reconstructed from the paper.
units: {length: in, angle: deg}

joints:
  - {name: pan,          type: revolute, min: -96.3, max: 96.3}
  - {name: tilt,         type: revolute, min: -65.3, max: 27.5}
  - {name: verge_left,   type: revolute, min: -44,   max: 44}
  - {name: verge_right,  type: revolute, min: -44,   max: 44}

# theta is the offset added to a revolute joint's value (d for a prismatic joint).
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
      # Columns are the camera's x, y, z axes in frame 3: x_c = −y3, y_c = −z3, z_c = x3.
      rotation: {matrix: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]}
      translation: [0, 0, 0]
  - name: right
    link: "3R"
    focal_length: 0.59
    mount:
      rotation: {matrix: [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]}
      translation: [0, 0, 0]

# The default design study of `avs design` (flags override the steps and the image point).
study:
  image_points: [[-0.2, 0.2]]
  axes:
    - {name: tilt, joints: {tilt: 1}, step: 0.5}
    - {name: vergence, joints: {verge_left: -1, verge_right: 1}, min: -44, max: 44, step: 0.5}
  fixed: {pan: 0}
