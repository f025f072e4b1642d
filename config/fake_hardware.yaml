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
    # entrance instead, 15 cm back from a feasible grasp of the demo box (collision free in MuJoCo,
    # the robot clear of itself). The straight joint lines of an execution reach the grasps of
    # this IK branch; the earlier start, in another wrist configuration, ran the wrist through the
    # forearm or the arm into the wall on the way (twelfth session).
    start_configuration: [-0.194, -1.772, 2.309, -1.385, -4.451, -1.387]
