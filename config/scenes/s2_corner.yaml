# S2 room corner (paper Appendix A-A; geometry ours). The object stands on a table block
# (top z = 0) close to the corner of two walls: a back wall (inner face x = 0.76) and a side
# wall (inner face y = 0.26), both 0.8 m high.
name: s2_corner
frame: base
support: table
placement:
  x: [0.62, 0.68]
  y: [0.13, 0.18]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: table, type: box, size: [0.6, 0.9, 0.4], pose: {xyz: [0.55, 0.0, -0.2]}}
  - {id: back_wall, type: box, size: [0.04, 1.0, 0.8], pose: {xyz: [0.78, 0.0, 0.4]}}
  - {id: side_wall, type: box, size: [0.6, 0.04, 0.8], pose: {xyz: [0.5, 0.28, 0.4]}}
