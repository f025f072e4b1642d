# Variant of config/scenes/s2_corner.yaml for the scene-geometry pilot
# (bench/scene_variants.sh, docs/results.md "Scene variants"): side wall inner face y=0.30
# (was 0.24). Not a benchmark scene.
name: s2_side30
frame: base
support: stand
placement:
  x: [0.60, 0.64]
  y: [0.10, 0.14]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: table, type: box, size: [0.6, 0.9, 0.4], pose: {xyz: [0.5, 0.0, -0.2]}}
  - {id: stand, type: box, size: [0.12, 0.12, 0.2], pose: {xyz: [0.62, 0.12, 0.1]}}
  - {id: back_wall, type: box, size: [0.04, 1.0, 0.9], pose: {xyz: [0.76, 0.0, 0.45]}}
  - {id: side_wall, type: box, size: [0.6, 0.04, 0.9], pose: {xyz: [0.5, 0.32, 0.45]}}
