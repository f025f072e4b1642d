# fake_hardware parameters for the S1 narrow-corridor demo (make demo).
fake_hardware:
  ros__parameters:
    arm: ur5
    scene: s1_corridor
    object: "primitive:box:0.05,0.06,0.12"
    object_xy: [0.6, 0.0]
    object_yaw: 0.0
    cloud_rate: 1.0
    joint_state_rate: 50.0
    # The UR5 home pose intersects the corridor's wall: start with the hand at the corridor
    # entrance instead (collision free in MuJoCo, found by IK at 15 cm back from a grasp).
    start_configuration: [-0.579, -2.338, 2.334, -1.18, -2.282, 2.149]
