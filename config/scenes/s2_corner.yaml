# S2 room corner (paper Appendix A-A; geometry ours). The object stands on a small stand
# (0.12 x 0.12 m top at z = 0.2 m) close to the corner of two walls 0.9 m high: a back wall
# with its inner face at x = 0.74 m and a side wall with its inner face at y = 0.24 m.
name: s2_corner
frame: base
support: stand
placement:
  x: [0.60, 0.64]
  y: [0.10, 0.14]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: table, type: box, size: [0.6, 0.9, 0.4], pose: {xyz: [0.5, 0.0, -0.2]}}
  - {id: stand, type: box, size: [0.12, 0.12, 0.2], pose: {xyz: [0.62, 0.12, 0.1]}}
  - {id: back_wall, type: box, size: [0.04, 1.0, 0.9], pose: {xyz: [0.76, 0.0, 0.45]}}
  - {id: side_wall, type: box, size: [0.6, 0.04, 0.9], pose: {xyz: [0.5, 0.26, 0.45]}}
