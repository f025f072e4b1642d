# S4 partition board (paper Appendix A-A, designed for Franka's redundancy; geometry ours).
# The object stands on a small stand (0.12 x 0.12 m top at z = 0.15 m) behind a vertical
# partition board between it and the robot (x = 0.28 m, 0.24 m high, 0.8 m wide): the arm
# folds over the board and comes down behind it.
# Calibrated for the Panda in the thirty-fifth session (docs/results.md "S4 calibration"): of the
# variants with a board, the one where RS's FR on the first 40 objects (17.25 %) came nearest the
# paper's Franka S4 (19.9 %), inside the issue's 10-35 % band. Until then the object stood at
# x = 0.58 behind a 0.28 m board at x = 0.40 (bench/scene_variants/s4_until_s34.yaml), where RS
# reached 3.2 %.
name: s4_partition
frame: base
support: stand
placement:
  x: [0.44, 0.48]
  y: [-0.02, 0.02]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: table, type: box, size: [0.7, 0.9, 0.4], pose: {xyz: [0.6, 0.0, -0.2]}}
  - {id: stand, type: box, size: [0.12, 0.12, 0.15], pose: {xyz: [0.46, 0.0, 0.075]}}
  - {id: partition, type: box, size: [0.02, 0.8, 0.24], pose: {xyz: [0.28, 0.0, 0.12]}}
