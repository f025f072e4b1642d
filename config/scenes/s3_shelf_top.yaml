# S3 shelf top (paper Appendix A-A; geometry ours). The object stands on the top board of
# a shelf (top face z = 0.45) inside the shelf's top compartment: side panels at y = +-0.2,
# a back panel at x = 0.84, and the compartment's ceiling at z = 0.68.
name: s3_shelf_top
frame: base
support: shelf_board
placement:
  x: [0.58, 0.68]
  y: [-0.05, 0.05]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: shelf_body, type: box, size: [0.4, 0.44, 0.43], pose: {xyz: [0.66, 0.0, 0.215]}}
  - {id: shelf_board, type: box, size: [0.4, 0.44, 0.02], pose: {xyz: [0.66, 0.0, 0.44]}}
  - {id: panel_left, type: box, size: [0.4, 0.02, 0.25], pose: {xyz: [0.66, 0.21, 0.565]}}
  - {id: panel_right, type: box, size: [0.4, 0.02, 0.25], pose: {xyz: [0.66, -0.21, 0.565]}}
  - {id: panel_back, type: box, size: [0.02, 0.44, 0.25], pose: {xyz: [0.85, 0.0, 0.565]}}
  - {id: shelf_ceiling, type: box, size: [0.4, 0.44, 0.02], pose: {xyz: [0.66, 0.0, 0.69]}}
