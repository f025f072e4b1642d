# R shelf with a reference configuration (paper Fig. 4 (c); geometry ours). The object stands
# at the front edge of a shelf board (top face z = 0.25 m, front face x = 0.55 m) under a
# second board (bottom face z = 0.62 m), between side panels (y = +-0.3 m) and a back panel
# (x = 0.86 m). `reference_configuration` is the arm configuration of a hypothetical previous
# grasp in front of the shelf (q_cur for joint proximity).
name: r_shelf_reference
frame: base
support: shelf_board
placement:
  x: [0.57, 0.60]
  y: [-0.10, 0.10]
  yaw: [0.0, 6.283185307179586]
reference_configuration:
  ur5: [0.0, -1.2, 1.9, -0.7, 1.5708, 0.0]
  panda: [0.0, 0.3, 0.0, -1.9, 0.0, 2.2, 0.7854]
obstacles:
  - {id: shelf_board, type: box, size: [0.3, 0.6, 0.25], pose: {xyz: [0.7, 0.0, 0.125]}}
  - {id: upper_board, type: box, size: [0.3, 0.6, 0.03], pose: {xyz: [0.7, 0.0, 0.635]}}
  - {id: panel_left, type: box, size: [0.3, 0.02, 0.7], pose: {xyz: [0.7, 0.31, 0.35]}}
  - {id: panel_right, type: box, size: [0.3, 0.02, 0.7], pose: {xyz: [0.7, -0.31, 0.35]}}
  - {id: panel_back, type: box, size: [0.02, 0.64, 0.7], pose: {xyz: [0.86, 0.0, 0.35]}}
  - {id: floor, type: box, size: [1.2, 1.2, 0.4], pose: {xyz: [0.6, 0.0, -0.45]}}
