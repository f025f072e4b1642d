# Variant of config/scenes/s4_partition.yaml for the S4 calibration pilot (bench/scene_variants.sh
# s4-pilot, docs/results.md "S4 calibration"): a 0.25 m stand, the board 0.38 m high (its top 0.13 m above the stand's, as in S4). Not a benchmark scene.
name: s4_tall
frame: base
support: stand
placement:
  x: [0.56, 0.6]
  y: [-0.02, 0.02]
  yaw: [0.0, 6.283185307179586]
obstacles:
  - {id: table, type: box, size: [0.7, 0.9, 0.4], pose: {xyz: [0.6, 0.0, -0.2]}}
  - {id: stand, type: box, size: [0.12, 0.12, 0.25], pose: {xyz: [0.58, 0.0, 0.125]}}
  - {id: partition, type: box, size: [0.02, 0.8, 0.38], pose: {xyz: [0.4, 0.0, 0.19]}}
