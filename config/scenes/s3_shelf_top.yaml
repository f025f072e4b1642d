# S3 shelf top (paper Appendix A-A; geometry ours). The object stands at the front edge of
# the top of a shelf cabinet (top face z = 0.4 m, front face x = 0.6 m), between side panels
# (inner faces y = +-0.15 m) and a back panel (x = 0.8 m) that rise 0.35 m above the top.
name: s3_shelf_top
frame: base
support: shelf_top
placement:
  x: [0.62, 0.65]
  y: [-0.03, 0.03]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: shelf_top, type: box, size: [0.22, 0.34, 0.4], pose: {xyz: [0.71, 0.0, 0.2]}}
  - {id: panel_left, type: box, size: [0.22, 0.02, 0.35], pose: {xyz: [0.71, 0.16, 0.575]}}
  - {id: panel_right, type: box, size: [0.22, 0.02, 0.35], pose: {xyz: [0.71, -0.16, 0.575]}}
  - {id: panel_back, type: box, size: [0.02, 0.34, 0.35], pose: {xyz: [0.81, 0.0, 0.575]}}
  - {id: floor, type: box, size: [1.2, 1.2, 0.4], pose: {xyz: [0.6, 0.0, -0.45]}}
