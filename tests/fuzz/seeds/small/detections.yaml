format: avs-detections-5
pixel_convention: opencv (pixel centres at integer coordinates; libapriltag's corners minus 0.5)
targets:
  - "apriltag rows=6 cols=8 family=tag36h11 tag_size_mm=40 spacing_mm=12 first_id=0"
settings: {quad_decimate: 1, quad_sigma: 0, refine_edges: true, decode_sharpening: 0.25, max_hamming: 2, refine_corners: true}
images:
  - path: "images/f000-left.png"
    frame: "f000"
    camera: "left"
    size: 110553
    image_size: [640, 480]
    fnv1a: "0x1eb9e38235af7ec7"
    tags: |
      0 0 0 172.716 108.078 77.171 146.708 73.5036 144.928 33.9403 106.524 38.0092
      0 1 0 167.205 158.414 72.3956 197.822 68.7765 195.902 28.9684 156.578 32.7795
      0 2 0 156.551 209.715 67.6865 249.972 64.0838 247.781 24.0143 207.796 27.7055
    points: []
    dropped: []
    missed: []
  - path: "images/f000-right.png"
    frame: "f000"
    camera: "right"
    size: 101690
    image_size: [640, 480]
    fnv1a: "0x3c1615fd1c1f2a38"
    tags: |
      0 0 0 173.825 101.626 107.411 130.786 104.762 130.466 72.484 101.458 75.5323
      0 1 0 170.129 139.363 103.978 169.508 101.251 169.176 68.5136 139.36 71.6815
      0 2 0 166.696 178.58 100.457 209.618 97.7131 208.966 64.5387 178.257 67.6471
    points: []
    dropped: [[47, "decision margin 3.1 below 20"]]
    missed: []
