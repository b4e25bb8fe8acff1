# Tolerance plans for datasets/heads/parallel-pan-tilt.yaml (length unit mm, angle unit deg),
# priced as datasets/plans/triclops-table1.yaml (Table 2's average model, angles x 1 mm x 1.5).
units: {length: mm, angle: deg}
cost: {angle_reference_length_mm: 1, angular_cost_factor: 1.5}

features:
  dtheta: {cost_model: average, manufacturing: false}
  dd:     {cost_model: average, manufacturing: false}
  dr:     {cost_model: average, manufacturing: true}
  dalpha: {cost_model: average, manufacturing: true}

parts:
  - {name: pan,     links: [pan]}
  - {name: cameras, links: [left, right]}

plans:
  - name: general
    description: all angles 0.1 deg, all lengths 0.1 mm
    tolerances:
      pan:     {dtheta: 0.1, dalpha: 0.1, dd: 0.1, dr: 0.1}
      cameras: {dtheta: 0.1, dalpha: 0.1, dd: 0.1, dr: 0.1}
  - name: fine
    description: all angles 0.02 deg, all lengths 0.02 mm
    tolerances:
      pan:     {dtheta: 0.02, dalpha: 0.02, dd: 0.02, dr: 0.02}
      cameras: {dtheta: 0.02, dalpha: 0.02, dd: 0.02, dr: 0.02}
