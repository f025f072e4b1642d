# Ranked grasps (best first), e.g. published by grasp_server on ~/grasps.
std_msgs/Header header
Grasp[] grasps
