# One arm-aware dexterous grasp, expressed in the arm's base frame.

# Pose of the hand's base (palm) frame in the arm's base frame.
geometry_msgs/Pose wrist_pose
# Hand joint names and target angles (rad) of the closed grasp.
sensor_msgs/JointState hand
# Arm configuration q* (rad) chosen from the IK solution set that reaches wrist_pose.
sensor_msgs/JointState arm

# Grasp evaluator's predicted probability of execution success, 0..1.
float32 score
# Smallest signed distance (m) between the robot's collision spheres and the scene; < 0 means penetration.
float32 min_clearance
# Residual of FK(q*) against wrist_pose: position (m) and rotation (rad).
float32 reach_error_m
float32 reach_error_rad
# 0.5 * ||q* - q_reference||^2 (rad^2), the joint-proximity cost.
float32 joint_distance
# True when q* is within joint limits, reaches within tolerance and is collision free.
bool feasible
# Index of the IK branch q* came from (fixed order per arm).
uint32 ik_branch
