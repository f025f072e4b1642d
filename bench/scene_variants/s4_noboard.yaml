# Variant of config/scenes/s4_partition.yaml for the S4 calibration pilot (bench/scene_variants.sh
# s4-pilot, docs/results.md "S4 calibration"): no partition board (objects at x 0.56-0.60 on the 0.15 m stand). Not a benchmark scene.
name: s4_noboard
frame: base
support: stand
placement:
  x: [0.56, 0.6]
  y: [-0.02, 0.02]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: table, type: box, size: [0.7, 0.9, 0.4], pose: {xyz: [0.6, 0.0, -0.2]}}
  - {id: stand, type: box, size: [0.12, 0.12, 0.15], pose: {xyz: [0.58, 0.0, 0.075]}}
