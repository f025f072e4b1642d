# B workspace boundary (paper Fig. 4 (b); geometry ours). A tabletop (top z = 0) with the
# object on a small stand (0.12 x 0.12 m top at z = 0.1 m) near the edge of the arm's reach,
# so grasps from the front (the robot's side) are reachable and grasps from behind are not.
name: b_boundary
frame: base
support: stand
placement:
  x: [0.84, 0.87]
  y: [-0.02, 0.02]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: table, type: box, size: [1.0, 1.2, 0.4], pose: {xyz: [0.75, 0.0, -0.2]}}
  - {id: stand, type: box, size: [0.12, 0.12, 0.1], pose: {xyz: [0.855, 0.0, 0.05]}}
