# Ground truth of the simulation that wrote poses.yaml (tests/calib/pose_solve_test.cc), mm and rad.
encoder_sigma: 0.00035
link_errors:
  "dtheta[az]": 0.0022191062616349825
  "dd[az]": -0.3935630665090684
  "dr[az]": 0.4848308311096327
  "dalpha[az]": -0.0001920776694214729
  "dtheta[el]": 0.0017036898877400301
  "dd[el]": -0.32553925471037615
  "dr[el]": 0.1254897065654995
  "dalpha[el]": -0.00041191814882601406
