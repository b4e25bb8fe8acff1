# Tolerance plans for tests/data/skew-head.yaml (design-speed's before/after comparisons).
units: {length: mm, angle: deg}
cost: {angle_reference_length_mm: 1, angular_cost_factor: 1.5}
features:
  dtheta: {cost_model: average, manufacturing: false}
  dd:     {cost_model: average, manufacturing: false}
  dr:     {cost_model: average, manufacturing: true}
  dalpha: {cost_model: average, manufacturing: true}
parts:
  - {name: base, links: ["1", "off"]}
  - {name: arm, links: ["2", "3", "4"]}
plans:
  - name: a
    description: coarse
    tolerances:
      base: {dtheta: 0.1, dalpha: 0.05, dd: 0.1, dr: 0.02}
      arm:  {dtheta: 0.03, dalpha: 0.1, dd: 0.05, dr: 0.1}
    features:
      base:
        dalpha: {free: true}
      arm:
        dalpha: {free: true, tie: arm-angle}
        dr:     {free: true}
  - name: b
    description: fine, no dr on the base
    tolerances:
      base: {dtheta: 0.02, dalpha: 0.02, dd: 0.01, dr: 0}
      arm:  {dtheta: 0.01, dalpha: 0.02, dd: 0.01, dr: 0.02}
