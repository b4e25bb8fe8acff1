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
  - name: table1-structure
    description: per part one angle (dtheta = dalpha) and one length (dd = dr), lengths may go rough to 0.5 in
    tolerances:
      pan:      {dtheta: 0.8, dalpha: 0.8, dd: 0.005, dr: 0.005}
      tilt:     {dtheta: 0.8, dalpha: 0.8, dd: 0.005, dr: 0.005}
      vergence: {dtheta: 0.8, dalpha: 0.8, dd: 0.005, dr: 0.005}
    features:
      pan:
        dtheta: {free: true, tie: pan-angle}
        dalpha: {free: true, tie: pan-angle}
        dd:     {free: true, tie: pan-length, rough: 0.5}
        dr:     {free: true, tie: pan-length, rough: 0.5}
      tilt:
        dtheta: {free: true, tie: tilt-angle}
        dalpha: {free: true, tie: tilt-angle}
        dd:     {free: true, tie: tilt-length, rough: 0.5}
        dr:     {free: true, tie: tilt-length, rough: 0.5}
      vergence:
        dtheta: {free: true, tie: vergence-angle}
        dalpha: {free: true, tie: vergence-angle}
        dd:     {free: true, tie: vergence-length, rough: 0.5}
        dr:     {free: true, tie: vergence-length, rough: 0.5}
  - name: priced-only
    description: dalpha and dr free (dr may go rough to 0.5 in); dtheta and dd at plan 1's values
    tolerances:
      pan:      {dtheta: 0.8, dalpha: 0.8, dd: 0.005, dr: 0.005}
      tilt:     {dtheta: 0.8, dalpha: 0.8, dd: 0.005, dr: 0.005}
      vergence: {dtheta: 0.8, dalpha: 0.8, dd: 0.005, dr: 0.005}
    features:
      pan:      {dalpha: {free: true}, dr: {free: true, rough: 0.5}}
      tilt:     {dalpha: {free: true}, dr: {free: true, rough: 0.5}}
      vergence: {dalpha: {free: true}, dr: {free: true, rough: 0.5}}
