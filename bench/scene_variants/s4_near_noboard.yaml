# Variant of config/scenes/s4_partition.yaml for the S4 calibration pilot (bench/scene_variants.sh
# s4-pilot, docs/results.md "S4 calibration"): objects and stand 0.08 m nearer, no board. Not a benchmark scene.
name: s4_near_noboard
frame: base
support: stand
placement:
  x: [0.48, 0.52]
  y: [-0.02, 0.02]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: table, type: box, size: [0.7, 0.9, 0.4], pose: {xyz: [0.6, 0.0, -0.2]}}
  - {id: stand, type: box, size: [0.12, 0.12, 0.15], pose: {xyz: [0.5, 0.0, 0.075]}}
