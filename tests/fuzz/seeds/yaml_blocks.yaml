format: avs-dataset-1
frames:
  - id: "f000"
    joints: {pan: -41.9, tilt: -7.9}
ground_truth:
  frames:
    - id: "f000"
      corners:
        "left": |
          0 0 108.109 77.202
          0 1 146.712 73.4992

          1 3 1.5	2.5
        "right": []
images:
  - path: "images/f000-left.png"
    tags: |
      0 0 0 172.716 108.049 77.1959
        0 1 0 167.205 158.454 72.4098
    points: |
      1 17 301.25 88.5

    dropped:
      - [300, "not on the target"]
anchor: &a
  t: |
    1 2
copy: *a
