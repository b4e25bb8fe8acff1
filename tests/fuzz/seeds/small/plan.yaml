units: {length: in, angle: deg}
cost: {angle_reference_length_mm: 1, angular_cost_factor: 1.5}
features:
  dtheta: {cost_model: average, manufacturing: false}
  dd:     {cost_model: average, manufacturing: false}
  dr:     {cost_model: average, manufacturing: true}
  dalpha: {cost_model: average, manufacturing: true}
parts:
  - {name: pan,      links: ["1"]}
  - {name: tilt,     links: ["2L", "2R"]}
  - {name: vergence, links: ["3L", "3R"]}
plans:
  - name: "1"
    description: all angles 0.8 deg, all lengths 0.005 in
    tolerances:
      pan:      {dtheta: 0.8, dalpha: 0.8, dd: 0.005, dr: 0.005}
      tilt:     {dtheta: 0.8, dalpha: 0.8, dd: 0.005, dr: 0.005}
      vergence: {dtheta: 0.8, dalpha: 0.8, dd: 0.005, dr: 0.005}
  - name: "2"
    description: vergence angles tightened to 0.5 deg
    tolerances:
      pan:      {dtheta: 0.8, dalpha: 0.8, dd: 0.005, dr: 0.005}
      tilt:     {dtheta: 0.8, dalpha: 0.8, dd: 0.005, dr: 0.005}
      vergence: {dtheta: 0.5, dalpha: 0.5, dd: 0.005, dr: 0.005}
