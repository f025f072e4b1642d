# Variant of config/scenes/s1_corridor.yaml for the Panda's S1 calibration (bench/scene_variants.sh
# s1-panda-pilot, docs/results.md "Panda S1 calibration"): the same corridor (inner faces y = +-0.16,
# walls x 0.35..0.95, 0.8 m high), the stand and the objects at x = 0.52 instead of 0.60. Not a benchmark scene.
name: s1_panda_x52
frame: base
support: stand
placement:                     # object position on the support's top, per object (seeded)
  x: [0.5, 0.54]
  y: [-0.02, 0.02]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: table, type: box, size: [0.7, 0.9, 0.4], pose: {xyz: [0.65, 0.0, -0.2]}}
  - {id: stand, type: box, size: [0.12, 0.12, 0.2], pose: {xyz: [0.52, 0.0, 0.1]}}
  - {id: wall_left, type: box, size: [0.6, 0.04, 0.8], pose: {xyz: [0.65, 0.18, 0.4]}}
  - {id: wall_right, type: box, size: [0.6, 0.04, 0.8], pose: {xyz: [0.65, -0.18, 0.4]}}
