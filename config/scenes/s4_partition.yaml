# S4 partition board (paper Appendix A-A, designed for Franka's redundancy; geometry ours).
# The object stands on a table block (top z = 0) behind a vertical partition board between
# it and the robot (x = 0.42, 0.34 m high, 0.8 m wide), with a low ceiling at z = 0.62 above
# the object area: the arm must fold over the board and come down between board and ceiling.
name: s4_partition
frame: base
support: table
placement:
  x: [0.55, 0.63]
  y: [-0.08, 0.08]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: table, type: box, size: [0.7, 0.9, 0.4], pose: {xyz: [0.6, 0.0, -0.2]}}
  - {id: partition, type: box, size: [0.02, 0.8, 0.34], pose: {xyz: [0.42, 0.0, 0.17]}}
  - {id: ceiling, type: box, size: [0.5, 0.8, 0.04], pose: {xyz: [0.66, 0.0, 0.64]}}
