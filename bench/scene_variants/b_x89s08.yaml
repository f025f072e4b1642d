# Variant of config/scenes/b_boundary.yaml for the B calibration pilot (bench/scene_variants.sh,
# docs/results.md "Scene variants"): objects at x 0.88-0.91, support stand (0.08 m square, 0.1 m tall). Not a benchmark scene.
name: b_x89s08
frame: base
support: stand
placement:
  x: [0.88, 0.91]
  y: [-0.02, 0.02]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: table, type: box, size: [1.0, 1.2, 0.4], pose: {xyz: [0.75, 0.0, -0.2]}}
  - {id: stand, type: box, size: [0.08, 0.08, 0.1], pose: {xyz: [0.895, 0.0, 0.05]}}
