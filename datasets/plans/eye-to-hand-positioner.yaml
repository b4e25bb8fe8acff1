# Tolerance plan for datasets/heads/eye-to-hand-positioner.yaml (mm, deg): what the simulation of
# datasets/eye-to-hand-sim draws its as-built link errors within.
units: {length: mm, angle: deg}
cost: {angle_reference_length_mm: 1, angular_cost_factor: 1.5}

features:
  dtheta: {cost_model: average, manufacturing: false}
  dd:     {cost_model: average, manufacturing: false}
  dr:     {cost_model: average, manufacturing: true}
  dalpha: {cost_model: average, manufacturing: true}

parts:
  - {name: pan,  links: [pan]}
  - {name: tilt, links: [tilt]}

plans:
  - name: build
    description: all angles 0.3 deg, all lengths 0.5 mm
    tolerances:
      pan:  {dtheta: 0.3, dalpha: 0.3, dd: 0.5, dr: 0.5}
      tilt: {dtheta: 0.3, dalpha: 0.3, dd: 0.5, dr: 0.5}
