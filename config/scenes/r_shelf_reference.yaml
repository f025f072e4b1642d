# R shelf with a reference configuration (paper Fig. 4 (c); geometry ours). The object stands
# on a shelf board (top face z = 0.2) under a second board (z = 0.52), with side panels at
# y = +-0.3 and a back panel at x = 0.86. `reference_configuration` is the arm configuration
# of a hypothetical previous grasp in front of the shelf (q_cur for joint proximity).
name: r_shelf_reference
frame: base
support: shelf_board
placement:
  x: [0.56, 0.66]
  y: [-0.10, 0.10]
  yaw: [0.0, 6.283185307179586]
reference_configuration:
  ur5: [0.0, -1.2, 1.9, -0.7, 1.5708, 0.0]
  panda: [0.0, 0.3, 0.0, -1.9, 0.0, 2.2, 0.7854]
obstacles:
  - {id: shelf_body, type: box, size: [0.44, 0.64, 0.19], pose: {xyz: [0.66, 0.0, 0.095]}}
  - {id: shelf_board, type: box, size: [0.44, 0.64, 0.02], pose: {xyz: [0.66, 0.0, 0.19]}}
  - {id: upper_board, type: box, size: [0.44, 0.64, 0.03], pose: {xyz: [0.66, 0.0, 0.535]}}
  - {id: panel_left, type: box, size: [0.44, 0.02, 0.6], pose: {xyz: [0.66, 0.31, 0.3]}}
  - {id: panel_right, type: box, size: [0.44, 0.02, 0.6], pose: {xyz: [0.66, -0.31, 0.3]}}
  - {id: panel_back, type: box, size: [0.02, 0.64, 0.6], pose: {xyz: [0.87, 0.0, 0.3]}}
