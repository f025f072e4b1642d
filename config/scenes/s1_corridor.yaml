# S1 narrow corridor (paper Appendix A-A; the geometry here is ours). Arm base frame, z up,
# arm base at the origin. The object stands on a table block (top z = 0) at the far end of a
# corridor along +x: two walls 0.26 m apart (inner faces y = +-0.13), 0.5 m high, and a
# ceiling at z = 0.42; the arm has to reach in along the corridor.
name: s1_corridor
frame: base
support: table
placement:                     # object position on the support's top, per object (seeded)
  x: [0.52, 0.62]
  y: [-0.03, 0.03]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: table, type: box, size: [0.7, 0.9, 0.4], pose: {xyz: [0.65, 0.0, -0.2]}}
  - {id: wall_left, type: box, size: [0.6, 0.04, 0.5], pose: {xyz: [0.65, 0.15, 0.25]}}
  - {id: wall_right, type: box, size: [0.6, 0.04, 0.5], pose: {xyz: [0.65, -0.15, 0.25]}}
  - {id: ceiling, type: box, size: [0.6, 0.34, 0.04], pose: {xyz: [0.65, 0.0, 0.44]}}
