# Six obstacles of mixed types around a UR5 / Panda at the origin (arm base frame, z up),
# used by the tests and bench/bench_constraints.py. Not one of the paper's scenes.
name: bench_six_obstacles
frame: base
support: table
obstacles:
  - id: table                 # object support: top face at z = 0
    type: box
    size: [0.8, 1.2, 0.04]
    pose: {xyz: [0.55, 0.0, -0.02], rpy: [0.0, 0.0, 0.0]}
  - id: floor
    type: plane
    pose: {xyz: [0.0, 0.0, -0.75]}
  - id: back_post
    type: cylinder
    radius: 0.04
    length: 1.2
    pose: {xyz: [-0.35, 0.35, 0.3]}
  - id: side_rail
    type: capsule
    radius: 0.025
    length: 0.6
    pose: {xyz: [0.45, -0.45, 0.35], rpy: [1.5707963267948966, 0.0, 0.0]}
  - id: lamp
    type: sphere
    radius: 0.08
    pose: {xyz: [0.35, 0.35, 0.75]}
  - id: shelf_board
    type: box
    size: [0.3, 0.5, 0.02]
    pose: {xyz: [0.65, 0.1, 0.55], rpy: [0.0, 0.2, 0.0]}
