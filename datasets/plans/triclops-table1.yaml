# The six tolerance plans of the paper's Table 1 (length unit: in, angle unit: deg), with the
# cost rules of Section 6.2 that reproduce its relative costs 14.7, 14.9, 14.9, 14.5, 10.8, 10.8
# (../shared/paper/ERRATA.md):
#  - Table 2's exponential model, the average of its four rows' parameters (built-in "average");
#  - an angular tolerance priced as (angle in rad) × 1 mm, its cost times 1.5 (footnote 3);
#  - a tolerance at or above δb costs nothing (rough machining);
#  - one angular and one length tolerance per part: dα (orientation) and dr (location). dθ is a
#    control tolerance (Section 5), not a manufacturing one; dd is counted as a location
#    tolerance the paper does not price. In Table 1 dθ = dα and dd = dr, so the choice does not
#    change any total;
#  - three parts (pan, tilt, vergence), each priced once: the two branches share one design
#    (Section 4, step 9), as the paper's totals imply.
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
  - name: "3"
    description: tilt angles tightened to 0.5 deg
    tolerances:
      pan:      {dtheta: 0.8, dalpha: 0.8, dd: 0.005, dr: 0.005}
      tilt:     {dtheta: 0.5, dalpha: 0.5, dd: 0.005, dr: 0.005}
      vergence: {dtheta: 0.8, dalpha: 0.8, dd: 0.005, dr: 0.005}
  - name: "4"
    description: vergence angles 0.5 deg, pan and tilt relaxed to 1.1 deg
    tolerances:
      pan:      {dtheta: 1.1, dalpha: 1.1, dd: 0.005, dr: 0.005}
      tilt:     {dtheta: 1.1, dalpha: 1.1, dd: 0.005, dr: 0.005}
      vergence: {dtheta: 0.5, dalpha: 0.5, dd: 0.005, dr: 0.005}
  - name: "5"
    description: lengths relaxed to 0.05 in
    tolerances:
      pan:      {dtheta: 0.8, dalpha: 0.8, dd: 0.05, dr: 0.05}
      tilt:     {dtheta: 0.8, dalpha: 0.8, dd: 0.05, dr: 0.05}
      vergence: {dtheta: 0.8, dalpha: 0.8, dd: 0.05, dr: 0.05}
  - name: "6"
    description: lengths relaxed to 0.5 in
    tolerances:
      pan:      {dtheta: 0.8, dalpha: 0.8, dd: 0.5, dr: 0.5}
      tilt:     {dtheta: 0.8, dalpha: 0.8, dd: 0.5, dr: 0.5}
      vergence: {dtheta: 0.8, dalpha: 0.8, dd: 0.5, dr: 0.5}
