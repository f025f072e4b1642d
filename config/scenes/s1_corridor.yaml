# S1 narrow corridor (paper Appendix A-A; the geometry here is ours). Arm base frame, z up,
# arm base at the origin. The object stands on a small stand (0.12 x 0.12 m top at
# z = 0.2 m, on a table block whose top is z = 0) at the far end of a corridor along +x:
# two walls 0.32 m apart (inner faces y = +-0.16 m), 0.8 m high. The stand (rather than the
# table top itself) carries the object because the grasp dataset's grasps put the wrist
# within a few cm of the support surface, where any arm flange would hit a table.
name: s1_corridor
frame: base
support: stand
placement:                     # object position on the support's top, per object (seeded)
  x: [0.58, 0.62]
  y: [-0.02, 0.02]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: table, type: box, size: [0.7, 0.9, 0.4], pose: {xyz: [0.65, 0.0, -0.2]}}
  - {id: stand, type: box, size: [0.12, 0.12, 0.2], pose: {xyz: [0.6, 0.0, 0.1]}}
  - {id: wall_left, type: box, size: [0.6, 0.04, 0.8], pose: {xyz: [0.65, 0.18, 0.4]}}
  - {id: wall_right, type: box, size: [0.6, 0.04, 0.8], pose: {xyz: [0.65, -0.18, 0.4]}}
