# One arm-aware dexterous grasp, expressed in the arm's base frame.

# Pose of the hand's base (palm) frame in the arm's base frame.
geometry_msgs/Pose wrist_pose
# Hand joint names and target angles (rad) of the closed grasp.
sensor_msgs/JointState hand
# Arm configuration q* (rad) chosen from the IK solution set that reaches wrist_pose.
sensor_msgs/JointState arm

# Grasp evaluator's predicted probability of execution success, 0..1.
float32 score
# Smallest signed distance (m) between the robot's collision spheres (the guidance's model) and the scene;
# < 0 means the spheres penetrate. The spheres over-cover the links, so a feasible grasp can have it < 0.
float32 min_clearance
# Residual of FK(q*) against wrist_pose: position (m) and rotation (rad).
float32 reach_error_m
float32 reach_error_rad
# 0.5 * ||q* - q_reference||^2 (rad^2), the joint-proximity cost.
float32 joint_distance
# True when q* is within joint limits, reaches within tolerance and the robot is clear of the scene and of
# itself on its collision meshes (grasp_server parameter collision_check; "spheres": by the spheres instead).
bool feasible
# Index of the IK branch q* came from (fixed order per arm).
uint32 ik_branch
