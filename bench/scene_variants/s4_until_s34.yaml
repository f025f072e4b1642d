# S4 as benchmarked until the thirty-fourth session (docs/results.md "S4 calibration"): the Panda's
# RS reached 3.2 % FR here, below the issue's 10-35 % band. Not a benchmark scene any more.
# S4 partition board (paper Appendix A-A, designed for Franka's redundancy; geometry ours).
# The object stands on a small stand (0.12 x 0.12 m top at z = 0.15 m) behind a vertical
# partition board between it and the robot (x = 0.40 m, 0.28 m high, 0.8 m wide): the arm
# folds over the board and comes down behind it.
name: s4_until_s34
frame: base
support: stand
placement:
  x: [0.56, 0.60]
  y: [-0.02, 0.02]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: table, type: box, size: [0.7, 0.9, 0.4], pose: {xyz: [0.6, 0.0, -0.2]}}
  - {id: stand, type: box, size: [0.12, 0.12, 0.15], pose: {xyz: [0.58, 0.0, 0.075]}}
  - {id: partition, type: box, size: [0.02, 0.8, 0.28], pose: {xyz: [0.40, 0.0, 0.14]}}
