# B workspace boundary (paper Fig. 4 (b); geometry ours). A plain tabletop (top z = 0); the
# object stands near the edge of the arm's reach, so only grasps from the front (the robot's
# side) are reachable and grasps from behind are not.
name: b_boundary
frame: base
support: table
placement:
  x: [0.74, 0.82]
  y: [-0.10, 0.10]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: table, type: box, size: [1.0, 1.2, 0.4], pose: {xyz: [0.75, 0.0, -0.2]}}
