# S1 narrow corridor for the Panda: the corridor of s1_corridor.yaml (walls 0.32 m apart, inner
# faces y = +-0.16 m, from x = 0.35 to 0.95 m, 0.8 m high), the stand and the objects 0.12 m nearer
# the robot (x = 0.48 instead of 0.60). The benchmark's alias s1 means this file for the Panda.
# Calibrated in the thirty-sixth session (docs/results.md "Panda S1 calibration"): in s1_corridor
# the Panda's RS reached 3.45 % FR on 220 objects, below the issue's 10-35 % band. Of the corridor
# with the stand at x = 0.56 / 0.52 / 0.48 / 0.44, the one where RS's FR came nearest the paper's
# Franka S1 (10.58 %): on the first 40 objects x = 0.52 (10.5 %), but on all 220 x = 0.52 gave
# 8.6 % and x = 0.48 10.9, so the rule, judged on the benchmark's 220 objects, chose x = 0.48.
name: s1_corridor_panda
frame: base
support: stand
placement:                     # object position on the support's top, per object (seeded)
  x: [0.46, 0.50]
  y: [-0.02, 0.02]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: table, type: box, size: [0.7, 0.9, 0.4], pose: {xyz: [0.65, 0.0, -0.2]}}
  - {id: stand, type: box, size: [0.12, 0.12, 0.2], pose: {xyz: [0.48, 0.0, 0.1]}}
  - {id: wall_left, type: box, size: [0.6, 0.04, 0.8], pose: {xyz: [0.65, 0.18, 0.4]}}
  - {id: wall_right, type: box, size: [0.6, 0.04, 0.8], pose: {xyz: [0.65, -0.18, 0.4]}}
