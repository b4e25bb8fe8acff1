units: {length: mm, angle: deg}
frames:
  - {id: f000, joints: {pan: -41.9, slide: 1.5}}
  - {id: f001, joints: {pan: 57.8, slide: -2}}
