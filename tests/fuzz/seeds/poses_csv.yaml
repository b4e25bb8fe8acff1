units: {length: in, angle: rad}
devices:
  tracker: {link: base}
tools:
  nest: {link: 2R, pose: {rotation: {matrix: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}, translation: [0, 1, 2]}}
  ball: {link: base, pose: {rotation: {rpy: [0, 0, 0]}, translation: [50, 0, 0]}}
frames_csv: rows.csv

--- rows.csv ---
# tracker export
id,tool,pan[deg],tilt[deg],verge_left[deg],verge_right[deg],px[mm],py[mm],pz[mm],qw,qx,qy,qz,sigma_position[mm],sigma_angle[mrad]
a,nest,10,-5,2,-2,2412.3,-20.5,103.2,1,0,0,0,0.02,0.1
b,ball,0,0,0,0,1270,0,0,0.7071068,0,0,0.7071068,0.03,0.2
c,nest,1,2,3,4,2400,0,100,1,0,0,0,0.02,0.1
